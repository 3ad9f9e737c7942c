use super::*;
use serde::Deserialize;
use serde_json::json;

fn pairs(q: &[(&str, &str)]) -> Vec<(String, String)> {
    q.iter().map(|(k, v)| ((*k).to_string(), (*v).to_string())).collect()
}

fn text<'a>(r: &'a FromQuery, key: &str) -> &'a str {
    r.texts.iter().find(|(k, _)| k == key).map_or("", |(_, t)| t.as_str())
}

/// Every field of `ConvertOptions` is a field of the page, with no entry of its own;
/// every entry of [`WORDS`] names a field.
#[test]
fn every_option_is_a_field_and_every_word_names_one() {
    let leaves: Vec<String> = leaves(&default_options()).into_iter().map(|(k, _)| k).collect();
    assert!(leaves.len() >= 9, "{leaves:?}");
    for key in &leaves {
        assert!(setting(key).is_some(), "ConvertOptions has `{key}` but the page has no field for it");
    }
    assert_eq!(settings().len(), leaves.len(), "one field per setting");
    for w in WORDS {
        assert!(
            leaves.contains(&w.key.to_string()),
            "WORDS has `{}`, which is not a ConvertOptions field",
            w.key
        );
    }
    let order: Vec<&str> = settings().iter().take(WORDS.len()).map(|s| s.key.as_str()).collect();
    let words: Vec<&str> = WORDS.iter().map(|w| w.key).collect();
    assert_eq!(order, words, "the settings with words come first, in their order");
}

/// The kinds come from the core: choices are serde's variants, with the page's labels.
#[test]
fn kinds_come_from_the_core() {
    let side = setting("side").expect("side");
    assert_eq!(
        side.kind,
        Kind::Choice {
            choices: vec![
                ("auto".into(), "auto".into()),
                ("intrude".into(), "intrude (open pit)".into()),
                ("extrude".into(), "extrude (underground)".into())
            ]
        }
    );
    assert!(matches!(&setting("mesh").expect("mesh").kind, Kind::Choice { choices } if choices.len() == 3));
    assert_eq!(setting("offset").expect("offset").kind, Kind::Text, "a length the core parses from text");
    assert_eq!(setting("torque").expect("torque").kind, Kind::Toggle);
    let scale = setting("scale").expect("scale");
    assert_eq!(scale.kind, Kind::Number { integer: false, positive: true });
    assert_eq!(scale.null.as_deref(), Some("auto"));
    assert_eq!(setting("name").expect("name").blank.as_deref(), Some("from the input"));
    assert_eq!(setting("map.sky").expect("sky").group, "Textures");
}

/// Each default, shown as the field shows it, reads back as the core's default; each
/// choice is a word the core knows.
#[test]
fn defaults_and_choices_are_the_cores() {
    for s in settings() {
        let shown = default_text(&s.key);
        if s.blank.is_none() {
            assert_eq!(parse(&s.key, &shown), Ok(default_value(&s.key)), "{}: {shown}", s.key);
            assert_eq!(s.default, shown);
        }
        if let Kind::Choice { choices } = &s.kind {
            for (v, _) in choices {
                assert!(parse(&s.key, v).is_ok(), "{}={v}", s.key);
            }
        }
    }
    assert_eq!(default_text("offset"), "@0.1");
    assert_eq!(default_text("scale"), "auto");
    assert_eq!(default_text("torque"), "1");
    assert_eq!(default_text("map.texture"), "organics/dirt");
}

#[test]
fn parse_uses_the_cores_parsers_and_the_pages_words() {
    assert_eq!(parse("offset", "@0.2"), Ok(Value::String("@0.2".into())));
    let why = parse("offset", "abc").unwrap_err();
    assert!(why.contains("'abc' is not a length"), "{why}");
    assert_eq!(parse("max_edge", "none"), Ok(Value::String("none".into())));
    assert_eq!(parse("side", "sideways"), Err("it is not one of auto, intrude, extrude".into()));
    assert_eq!(parse("scale", "auto"), Ok(Value::Null));
    assert_eq!(parse("scale", "AUTO"), Ok(Value::Null));
    assert_eq!(parse("scale", "2000"), Ok(json!(2000.0)));
    assert_eq!(parse("scale", "-2"), Err("it is neither a positive number nor auto".into()));
    assert_eq!(parse("torque", "off"), Ok(Value::Bool(false)));
    assert_eq!(parse("torque", "maybe"), Err("it is neither on (1) nor off (0)".into()));
    assert_eq!(parse("name", ""), Ok(Value::Null));
    assert_eq!(parse("offset", " "), Ok(Value::String("@0.1".into())), "empty is the default");
    assert!(parse("colour", "red").is_err());
    assert_eq!(text_of("scale", &json!(2000.0)), "2000");
    assert_eq!(text_of("scale", &json!(0.5)), "0.5");
    assert_eq!(text_of("scale", &Value::Null), "auto");
    // The readers' settings (merged from wip/inputs): a list typed as on the CLI.
    assert_eq!(setting("read.columns").map(|s| s.kind.clone()), Some(Kind::Json));
    assert_eq!(parse("read.columns", "2,3,4"), Ok(json!([2, 3, 4])));
    assert_eq!(parse("read.columns", "auto"), Ok(Value::Null));
    assert_eq!(parse("read.format", "las"), Ok(json!("las")));
    assert_eq!(parse("memory_limit", "auto"), Ok(Value::Null));
    // The overlap handlers (merged from wip/overlap with no page code): a choice, none first.
    let overlap = setting("overlap").expect("overlap");
    let Kind::Choice { choices } = &overlap.kind else { panic!("overlap: {:?}", overlap.kind) };
    let values: Vec<&str> = choices.iter().map(|(v, _)| v.as_str()).collect();
    assert_eq!(values, ["none", "deform", "dynamicoffset", "merge", "any"]);
    assert_eq!(overlap.default, "any");
    assert_eq!(parse("overlap", "deform"), Ok(json!("deform")));
    assert_eq!(setting("leak.search").map(|s| s.kind.clone()), Some(Kind::Toggle));
    assert_eq!(
        setting("leak.max_cells").map(|s| s.kind.clone()),
        Some(Kind::Number { integer: true, positive: false })
    );
}

#[test]
fn options_nest_and_name_every_bad_field() {
    let texts = pairs(&[("offset", "@0.2"), ("map.texture", "rock/grey"), ("scale", "16"), ("name", "")]);
    let o = options(&texts).expect("valid");
    assert_eq!(o, json!({"offset": "@0.2", "map": {"texture": "rock/grey"}, "scale": 16.0}));
    let parsed: ConvertOptions = serde_json::from_value(o).expect("the core takes it");
    assert_eq!(parsed.map.texture, "rock/grey");
    assert_eq!(parsed.map.sky, ConvertOptions::default().map.sky, "the rest of map keeps its default");
    let bad = options(&pairs(&[("offset", "x"), ("side", "up"), ("scale", "2")])).unwrap_err();
    assert_eq!(bad.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>(), ["offset", "side"]);
    // Every field's text as the page sends it (all of them, at their defaults) is taken.
    let all: Vec<(String, String)> = settings().iter().map(|s| (s.key.clone(), s.default.clone())).collect();
    let o = options(&all).expect("the defaults");
    let parsed: ConvertOptions = serde_json::from_value(o).expect("the core takes every default");
    assert_eq!(parsed, ConvertOptions::default());
}

/// A stand-in for options the other stages are adding: an optional enum, an integer,
/// an optional integer, a float, a list, an enum with no page words, a nested struct.
#[derive(Serialize, Deserialize, Default, PartialEq, Debug)]
#[serde(default)]
struct Stand {
    shape: Method,
    overlap: Option<Handler>,
    block_size: u32,
    max_bytes: Option<u64>,
    weld: f64,
    classes: Vec<u8>,
    label: Option<String>,
    repair: Repair,
}

#[derive(Serialize, Deserialize, Default, PartialEq, Debug, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum Method {
    #[default]
    Auto,
    Terrain,
    Closed,
}

#[derive(Serialize, Deserialize, PartialEq, Debug)]
#[serde(rename_all = "lowercase")]
enum Handler {
    Shrink,
    Drop,
}

#[derive(Serialize, Deserialize, PartialEq, Debug)]
#[serde(default)]
struct Repair {
    holes: bool,
    max_hole_edges: usize,
}

impl Default for Repair {
    fn default() -> Self {
        Repair { holes: true, max_hole_edges: 12 }
    }
}

#[test]
fn a_new_option_of_any_kind_is_a_field_with_no_page_code() {
    let form = Form::of::<Stand>();
    let keys: Vec<&str> = form.settings().iter().map(|s| s.key.as_str()).collect();
    assert_eq!(
        keys,
        [
            "block_size",
            "classes",
            "label",
            "max_bytes",
            "overlap",
            "repair.holes",
            "repair.max_hole_edges",
            "shape",
            "weld"
        ],
        "settings without words in serde_json's (sorted) order"
    );
    let s = |k: &str| form.setting(k).expect(k).clone();
    let words = |v: &[&str]| v.iter().map(|w| ((*w).to_string(), (*w).to_string())).collect::<Vec<_>>();
    assert_eq!(s("shape").kind, Kind::Choice { choices: words(&["auto", "terrain", "closed"]) });
    assert_eq!(s("shape").label, "Shape");
    assert_eq!(s("shape").group, "More");
    assert_eq!(s("overlap").kind, Kind::Choice { choices: words(&["none", "shrink", "drop"]) });
    assert_eq!(s("overlap").default, "none");
    assert_eq!(s("block_size").kind, Kind::Number { integer: true, positive: false });
    assert_eq!(s("max_bytes").kind, Kind::Number { integer: true, positive: false });
    assert_eq!(s("max_bytes").hint, "a whole number or none");
    assert_eq!(s("weld").kind, Kind::Number { integer: false, positive: false });
    assert_eq!(s("classes").kind, Kind::Json);
    assert_eq!(s("label").kind, Kind::Text);
    assert_eq!(s("repair.holes").kind, Kind::Toggle);
    assert_eq!(s("repair.holes").group, "Repair");
    assert_eq!(s("repair.max_hole_edges").label, "Max hole edges");

    // Values typed in, read back by the core.
    let texts = pairs(&[
        ("shape", "closed"),
        ("overlap", "shrink"),
        ("block_size", "1024"),
        ("max_bytes", "none"),
        ("weld", "0.001"),
        ("classes", "[2, 9]"),
        ("label", ""),
        ("repair.holes", "0"),
        ("repair.max_hole_edges", "40"),
    ]);
    let o = form.options(&texts).expect("valid");
    let got: Stand = serde_json::from_value(o).expect("the core takes it");
    assert_eq!(
        got,
        Stand {
            shape: Method::Closed,
            overlap: Some(Handler::Shrink),
            block_size: 1024,
            max_bytes: None,
            weld: 0.001,
            classes: vec![2, 9],
            label: None,
            repair: Repair { holes: false, max_hole_edges: 40 },
        }
    );
    assert_eq!(form.parse("overlap", "none"), Ok(Value::Null));
    assert_eq!(form.parse("shape", "open"), Err("it is not one of auto, terrain, closed".into()));
    assert_eq!(form.parse("block_size", "1.5"), Err("it is not a whole number".into()));
    assert_eq!(form.parse("block_size", "-1"), Err("it is not a whole number of 0 or more".into()));
    assert_eq!(form.parse("max_bytes", "lots"), Err("it is neither a whole number nor none".into()));
    assert!(form.parse("classes", "[2,").unwrap_err().starts_with("it is not JSON"));
    assert!(form.parse("classes", "[-1]").is_err(), "the core's u8 refuses -1");
    assert_eq!(form.parse("classes", "2, 9"), Ok(json!([2, 9])), "a list without its brackets");
    // Each default reads back as the default.
    for st in form.settings() {
        assert_eq!(form.parse(&st.key, &st.default), Ok(form.default_value(&st.key)), "{}", st.key);
    }
    // A link: the new fields are named and fall back like the others.
    let r = form.from_query(&pairs(&[("shape", "sideways"), ("repair.max_hole_edges", "8")]), &[]);
    assert_eq!(text(&r, "shape"), "auto");
    assert_eq!(text(&r, "repair.max_hole_edges"), "8");
    assert_eq!(
        r.notices,
        [
            "The link's shape=sideways is not a valid Shape (it is not one of auto, terrain, closed); Shape is back to its default, auto."
        ]
    );
}

#[test]
fn a_link_names_what_it_could_not_take_and_keeps_the_rest() {
    let q = pairs(&[
        ("demo", "pit"),
        ("offset", "abc"),
        ("side", "sideways"),
        ("torque", "maybe"),
        ("max_edge", "@4"),
        ("colour", "red"),
        ("scale", ""),
        ("map.sky", "skies/hell"),
    ]);
    let r = from_query(&q, &["demo"]);
    assert_eq!(text(&r, "offset"), "@0.1", "bad: the default, never blank");
    assert_eq!(text(&r, "side"), "auto");
    assert_eq!(text(&r, "torque"), "1");
    assert_eq!(text(&r, "scale"), "auto");
    assert_eq!(text(&r, "max_edge"), "@4", "good values are kept");
    assert_eq!(text(&r, "map.sky"), "skies/hell");
    let all = r.notices.join("\n");
    assert_eq!(r.notices.len(), 5, "{all}");
    assert!(all.contains("The link's offset=abc is not a valid Offset ('abc' is not a length"), "{all}");
    assert!(all.contains("Offset is back to its default, @0.1."), "{all}");
    assert!(all.contains("side=sideways is not a valid Side (it is not one of auto, intrude, extrude); Side is back to its default, auto."), "{all}");
    assert!(all.contains("torque=maybe is not a valid Torque package (it is neither on (1) nor off (0)); Torque package is back to its default, on."), "{all}");
    assert!(all.contains("The link's colour=red is not a setting of this page"), "{all}");
    assert!(all.contains("scale= is not a valid Scale (it is empty)"), "{all}");
    assert!(!all.contains("demo"), "the page's own keys are not settings: {all}");
}

#[test]
fn presets_are_valid_and_recognised() {
    for p in PRESETS {
        for (key, value) in p.values {
            assert!(parse(key, value).is_ok(), "preset {}: {key}={value}", p.id);
        }
        let r = from_query(&pairs(&[("preset", p.id), ("name", "x")]), &[]);
        assert!(r.notices.is_empty(), "{:?}", r.notices);
        assert_eq!(r.preset.as_deref(), Some(p.id));
        assert_eq!(matching_preset(&r.texts), Some(p.id), "the fields match {}", p.id);
        // A setting changed by hand: no longer the preset.
        let mut changed = r.texts.clone();
        if let Some(t) = changed.iter_mut().find(|(k, _)| k == "map.texture") {
            t.1 = "rock/grey".into();
        }
        assert_eq!(matching_preset(&changed), None);
    }
    let defaults = from_query(&[], &[]);
    assert_eq!(matching_preset(&defaults.texts), None, "the defaults are no preset");
    let r = from_query(&pairs(&[("preset", "moon"), ("side", "extrude")]), &[]);
    assert_eq!(r.notices.len(), 1);
    assert!(
        r.notices[0].contains("preset=moon is not a preset (it is not one of pit, underground, terrain)")
    );
    assert_eq!(text(&r, "side"), "extrude", "settings after a bad preset still apply");
    let over = from_query(&pairs(&[("preset", "pit"), ("offset", "@0.3")]), &[]);
    assert_eq!(text(&over, "offset"), "@0.3", "a link's setting overrides its preset's");
}
