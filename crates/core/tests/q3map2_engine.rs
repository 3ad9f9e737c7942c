//! The levels Quarry writes, compiled by the real q3map2 and played in a real Quake III
//! engine: `../shared/tools/q3map2/compile.sh` (bsp `-meta`, then `-vis -fast` and
//! `-light -fast`) and `../shared/tools/engine/load.sh` (ioquake3's dedicated server
//! with OpenArena's data, bot navigation built by bspc, a bot added). Their READMEs say
//! what they judge. Each corpus level (../shared/data, default settings) and each case
//! folder (tests/cases) must compile with no leak and no degenerate, mirrored or
//! duplicate plane, q3map2 must count as many world brushes as were written, and the
//! level must load with the bot spawned. Where a tool cannot run here (exit 3) the test
//! says so on stderr and skips; a level that cannot pass today is a named known defect.
//!
//! Two tests: [`small_levels_compile_in_q3map2_and_load_with_the_bot_spawned`] runs in CI
//! (the [`LEAN`] levels: seconds of CPU each, bsp, vis and light), and
//! [`every_level_compiles_in_q3map2_and_loads_with_the_bot_spawned`], behind `#[ignore]`,
//! every corpus level and case folder (minutes; `scripts/q3map2-engine.sh` runs it in a
//! release build). Vis and light run only where affordable (see [`FULL_COMPILE_BRUSHES`]);
//! the figures go to stderr (run with `--nocapture`), and the full-compile timings
//! (`scripts/compare/q3budget.sh`) are in docs/benchmarks.md.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

mod common;

use common::data;
use quarry_core::pipeline::{ConvertOptions, Input, convert};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

const TOOLS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/tools");

/// Levels of at most this many brushes also get `-vis -fast` and `-light -fast`
/// (all of them with `QUARRY_Q3_FULL=1`, for the figures in docs/benchmarks.md).
const FULL_COMPILE_BRUSHES: usize = 1_000;

/// Levels of more brushes are not compiled (a known defect: q3map2's bsp takes minutes).
const MAX_BRUSHES: usize = 5_000;

/// Corpus files that make a level with the default settings (a `.dtm` brings its
/// `.str`). The pit scan (155,300 brushes) and the bunny (56,178) are compiled by
/// scripts/compare/q3compile.sh, not here: q3map2's bsp alone takes minutes to hours.
const CORPUS: &[&str] = &[
    "dxf/kirra_pitshell_3dface_r2000.dxf",
    "mesh/kirra_pitshell_cloudcompare.obj",
    "dxf/kirra_pitshell_contours_r12.dxf",
    "dxf/jscad_sphere_r12_3dface.dxf",
    "dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf",
    "dxf/dxfrs_diamond-bin.dxf",
    "dxf/ezdxf_3dface_r2018.dxf",
    "dxf/ezdxf_Leica_Disto_S910_r12_points.dxf",
    "dxf/ezdxf_cc_dxflib_r12.dxf",
    "dxf/ezdxf_minimal_r10_3dface.dxf",
    "dxf/jscad_pyramid-base_polygonmesh_r2000.dxf",
    "dxf/kirra_holes_3dpolyline_r12_duphandles.dxf",
    "mesh/trimesh_busted.STL",
    "points/pdal_1.2-with-color.las",
    "points/pdal_4_6_crop.las",
    "points/pdal_autzen_bmx_2010_pf7.las",
    "points/pdal_gdal_grid_terrain.xyz",
    "points/pdal_simple.laz",
    "points/pdal_test1_4_pf6.las",
    "surpac/mka_pd_stg4_202406_v1.dtm",
    "surpac/test310binary.str",
    "surpac/test310text.str",
];

/// The levels the CI test compiles and loads: the small corpus levels (under 100 brushes,
/// a second or two of q3map2 CPU each, bsp, vis and light), one of each reader's shapes.
const LEAN: &[&str] = &[
    "jscad_sphere_r12_3dface",
    "ezdxf_uncommon_mesh_polyface_r2018",
    "dxfrs_diamond-bin",
    "ezdxf_cc_dxflib_r12",
    "ezdxf_minimal_r10_3dface",
    "ezdxf_leica_disto_s910_r12_points",
];

/// Levels that cannot pass today, with the reason. When one is fixed, take it off this
/// list: the test fails until the list is exact. From the full run of 2026-12-16
/// 15:58-16:27 UTC (1,705 s at load average 15-20 on 2 cores, so the wall-clock limits
/// decided several: bspc's 300 s, a q3map2 stage's 120 s, the engine's seconds; see
/// docs/benchmarks.md). The small levels that failed then only by the engine's 5 s are in
/// [`LEAN`] now (10 s) and pass; the list below is what that run gave for the rest and
/// is not proven exact on a quiet machine.
const KNOWN_DEFECTS: &[(&str, &str)] = &[
    ("case-demo-pit-40", "bspc builds no .aas within its limit (the pit shell's takes 145 s of CPU)"),
    ("case-demo-pit-40-extrude-scaled", "bspc builds no .aas within its limit"),
    (
        "kirra_pitshell_3dface_r2000",
        "bspc builds no .aas within its limit: 145 s of CPU, 17,174 areas when let run",
    ),
    ("kirra_pitshell_cloudcompare", "bspc builds no .aas within its limit"),
    ("kirra_pitshell_contours_r12", "bspc builds no .aas within its limit"),
    (
        "jscad_pyramid-base_polygonmesh_r2000",
        "the engine did not finish loading in 5 s at load 20 (not re-run at 10 s)",
    ),
    ("kirra_holes_3dpolyline_r12_duphandles", "bspc builds no .aas within its limit"),
    ("trimesh_busted", "bspc builds no .aas within its limit"),
    (
        "pdal_1.2-with-color",
        "light over the stage limit (68,000 sky area lights before solid/compile.rs counted them)",
    ),
    ("pdal_4_6_crop", "31,062 brushes: over the test's budget of 5,000 (q3map2's bsp over 120 s)"),
    ("pdal_autzen_bmx_2010_pf7", "bspc builds no .aas within its limit"),
    (
        "pdal_gdal_grid_terrain",
        "light over the stage limit (11,252 sky area lights before solid/compile.rs counted them)",
    ),
    (
        "pdal_simple",
        "light over the stage limit (68,324 sky area lights before solid/compile.rs counted them)",
    ),
    ("pdal_test1_4_pf6", "bspc builds no .aas within its limit"),
    (
        "mka_pd_stg4_202406_v1",
        "light over the stage limit (15,236 sky area lights before solid/compile.rs counted them)",
    ),
    (
        "test310binary",
        "bot not added although the .aas was built (143 areas); test310text, the same level, spawned it",
    ),
];

/// Levels whose bot navigation bspc builds with warnings, and how many (load.sh's
/// `aas_warnings`); every other level must build it with none.
/// jscad_sphere: "AAS_SplitFace: tiny back face" and similar from the sphere's slivers.
const BSPC_WARNINGS: &[(&str, usize)] =
    &[("jscad_sphere_r12_3dface", 8), ("test310text", 16), ("test310binary", 16)];

/// The sky shader the levels name, as OpenArena's `scripts/oasky.shader` defines it
/// (the lines q3map2 reads). compile.sh's minimal game folder has only
/// `skies/toxicsky`, which OpenArena lacks; the test compiles with a copy of that
/// folder that also has this one, so the sky is a sky (and lights the level) as in
/// the game.
const SKY_SHADER: &str = "// skies/xtoxicsky_dm9 as OpenArena 0.8.8 defines it (pak0.pk3 scripts/oasky.shader)\n\
textures/skies/xtoxicsky_dm9\n{\n\tsurfaceparm noimpact\n\tsurfaceparm nolightmap\n\tsurfaceparm nomarks\n\
\tsurfaceparm sky\n\tq3map_surfacelight 100\n\tq3map_globaltexture\n\tq3map_sun 1 1 1 32 45 45\n\tskyParms full 512 -\n}\n";

/// One level to compile.
struct Job {
    name: String,
    inputs: Vec<Input>,
    opts: ConvertOptions,
}

/// What came of it.
#[derive(Debug, Default)]
struct Outcome {
    brushes: usize,
    compile: BTreeMap<String, String>,
    compile_rc: i32,
    /// CPU seconds of the whole compile (every stage, every thread).
    compile_cpu: Option<f64>,
    load: BTreeMap<String, String>,
    load_rc: i32,
    /// Why it fails, if it does.
    failure: Option<String>,
}

/// `key=value` pairs of a tool's one-line report (a quoted value may hold spaces).
fn figures(line: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut rest = line.trim();
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].rsplit(' ').next().unwrap().to_string();
        let tail = &rest[eq + 1..];
        let (value, next) = if let Some(q) = tail.strip_prefix('"') {
            let end = q.find('"').unwrap_or(q.len());
            (q[..end].to_string(), q.get(end + 1..).unwrap_or(""))
        } else {
            let end = tail.find(' ').unwrap_or(tail.len());
            (tail[..end].to_string(), &tail[end..])
        };
        out.insert(key, value);
        rest = next;
    }
    out
}

/// A copy of compile.sh's folder (the script and the game folder; q3map2 linked) whose
/// sky shaders include [`SKY_SHADER`].
fn compile_tools(scratch: &Path) -> Option<PathBuf> {
    let src = Path::new(TOOLS).join("q3map2");
    if !src.join("compile.sh").is_file() {
        eprintln!("skipped: no q3map2 here ({} is absent)", src.display());
        return None;
    }
    let dir = scratch.join("q3map2");
    let scripts = dir.join("baseq3/scripts");
    std::fs::create_dir_all(&scripts).unwrap();
    std::fs::copy(src.join("compile.sh"), dir.join("compile.sh")).unwrap();
    let _ = std::fs::remove_file(dir.join("q3map2"));
    std::os::unix::fs::symlink(src.join("q3map2"), dir.join("q3map2")).unwrap();
    for f in std::fs::read_dir(src.join("baseq3/scripts")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, scripts.join(f.file_name().unwrap())).unwrap();
    }
    std::fs::write(scripts.join("quarry_sky.shader"), SKY_SHADER).unwrap();
    let list = std::fs::read_to_string(scripts.join("shaderlist.txt")).unwrap();
    std::fs::write(scripts.join("shaderlist.txt"), format!("{}\nquarry_sky\n", list.trim_end())).unwrap();
    Some(dir)
}

fn run_tool(cmd: &mut Command) -> (i32, String) {
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let line = text.lines().last().unwrap_or("").to_string();
    (out.status.code().unwrap_or(-1), line)
}

/// Like [`run_tool`] for a script, with the CPU seconds (user + system) of everything it
/// ran, from bash's `times`: the figure that holds on a shared machine.
fn run_script(script: &Path, args: &[&std::ffi::OsStr], env: &[(&str, &str)]) -> (i32, String, Option<f64>) {
    let mut c = Command::new("bash");
    c.arg("-c").arg(r#""$0" "$@"; rc=$?; times >&2; exit $rc"#).arg(script).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let line = text.lines().last().unwrap_or("").to_string();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    // `times`: the shell's user and system time, then its children's ("0m1.250s 0m0.031s").
    let secs = |t: &str| {
        let (m, s) = t.strip_suffix('s')?.split_once('m')?;
        Some(m.parse::<f64>().ok()? * 60.0 + s.parse::<f64>().ok()?)
    };
    let cpu = err.lines().last().and_then(|l| {
        let mut it = l.split_whitespace();
        Some(secs(it.next()?)? + secs(it.next()?)?)
    });
    (out.status.code().unwrap_or(-1), line, cpu)
}

fn compile_and_load(job: &Job, dir: &Path, tools: &Path, engine: Option<&Path>) -> Outcome {
    let mut o = Outcome::default();
    let products = match convert(&job.inputs, &job.opts, &mut quarry_core::NoProgress) {
        Ok(p) => p,
        Err(e) => {
            o.failure = Some(format!("makes no level: {e}"));
            return o;
        }
    };
    let text = std::str::from_utf8(&products.map).unwrap();
    o.brushes = quarry_core::write::quake3::parse_map(text).unwrap().brush_count();
    let map = dir.join(format!("{}.map", job.name));
    std::fs::write(&map, &products.map).unwrap();
    if o.brushes > MAX_BRUSHES && std::env::var_os("QUARRY_Q3_FULL").is_none() {
        o.failure =
            Some(format!("{} brushes: not compiled, over the test's budget of {MAX_BRUSHES}", o.brushes));
        return o;
    }
    let mut args = vec![map.as_os_str()];
    if o.brushes <= FULL_COMPILE_BRUSHES || std::env::var_os("QUARRY_Q3_FULL").is_some() {
        args.extend([std::ffi::OsStr::new("--vis"), std::ffi::OsStr::new("--light")]);
    }
    // A stage's limit in wall seconds (compile.sh's Q3_TIMEOUT; scripts/q3map2-engine.sh
    // raises it, since a loaded machine stretches wall time many-fold).
    let limit = std::env::var("Q3_TIMEOUT").unwrap_or_else(|_| "120".into());
    let (rc, line, cpu) = run_script(&tools.join("compile.sh"), &args, &[("Q3_TIMEOUT", &limit)]);
    o.compile_cpu = cpu;
    o.compile_rc = rc;
    o.compile = figures(&line);
    if rc != 0 {
        o.failure = Some(format!("q3map2 (exit {rc}): {line}"));
        return o;
    }
    let world: usize = o.compile.get("world_brushes").and_then(|v| v.parse().ok()).unwrap_or(0);
    if world != o.brushes {
        o.failure = Some(format!("q3map2 counts {world} world brushes, {} were written", o.brushes));
        return o;
    }
    let Some(engine) = engine else { return o };
    let (rc, line) = run_tool(Command::new(engine.join("load.sh")).arg(map.with_extension("bsp")).arg("10"));
    o.load_rc = rc;
    o.load = figures(&line);
    if rc == 3 {
        return o;
    }
    if rc != 0 {
        o.failure = Some(format!("engine (exit {rc}): {line}"));
    } else if o.load.get("aas").map(String::as_str) != Some("built") {
        o.failure = Some(format!("bspc built no bot navigation (.aas): {line}"));
    } else if o.load.get("bot").map(String::as_str) != Some("spawned") {
        o.failure = Some(format!("the bot did not spawn: {line}"));
    } else if o.load.get("oa_missing_shaders").map(String::as_str) != Some("0") {
        o.failure = Some(format!("OpenArena lacks a shader the level uses: {line}"));
    } else {
        let want = BSPC_WARNINGS.iter().find(|(n, _)| *n == job.name).map_or(0, |(_, w)| *w);
        let got: usize = o.load.get("aas_warnings").and_then(|v| v.parse().ok()).unwrap_or(0);
        if got != want {
            o.failure =
                Some(format!("bspc printed {got} warnings building the .aas, {want} expected: {line}"));
        }
    }
    o
}

/// The case folders' inputs and options, as tests/cases.rs reads them.
fn case_jobs() -> Vec<Job> {
    #[derive(serde::Deserialize)]
    struct Case {
        input: String,
        #[serde(default)]
        options: toml::Table,
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/cases");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("case.toml").is_file())
        .collect();
    dirs.sort();
    dirs.iter()
        .map(|d| {
            let case: Case = toml::from_str(&std::fs::read_to_string(d.join("case.toml")).unwrap()).unwrap();
            let name = d.file_name().unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(d.join(&case.input)).unwrap();
            Job {
                name: format!("case-{name}"),
                inputs: vec![Input::new(case.input.clone(), bytes)],
                opts: case.options.try_into().unwrap(),
            }
        })
        .collect()
}

fn corpus_jobs() -> Option<Vec<Job>> {
    let mut jobs = Vec::new();
    for rel in CORPUS {
        let bytes = data(rel)?;
        let file = rel.rsplit('/').next().unwrap().to_string();
        let mut inputs = vec![Input::new(file.clone(), bytes)];
        if rel.ends_with(".dtm") {
            let strings = rel.replace(".dtm", ".str");
            inputs.push(Input::new(strings.rsplit('/').next().unwrap().to_string(), data(&strings)?));
        }
        let name = file.rsplit_once('.').map_or(file.as_str(), |(s, _)| s).to_lowercase();
        jobs.push(Job { name, inputs, opts: ConvertOptions::default() });
    }
    Some(jobs)
}

#[test]
fn small_levels_compile_in_q3map2_and_load_with_the_bot_spawned() {
    compile_levels(Some(LEAN));
}

#[test]
#[ignore = "minutes on 2 cores: scripts/q3map2-engine.sh (cargo test --release -p quarry-core --test q3map2_engine -- --ignored --nocapture)"]
fn every_level_compiles_in_q3map2_and_loads_with_the_bot_spawned() {
    compile_levels(None);
}

/// Compiles and loads the levels (`only` those named, else all) and checks the outcomes
/// against [`KNOWN_DEFECTS`] and [`BSPC_WARNINGS`].
fn compile_levels(only: Option<&[&str]>) {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join(if only.is_some() {
        "q3map2_lean"
    } else {
        "q3map2_engine"
    });
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).unwrap();
    let Some(tools) = compile_tools(&scratch) else { return };
    // Can q3map2 run here at all? (exit 3: no.)
    let (rc, line) = run_tool(&mut Command::new(tools.join("compile.sh")));
    if rc == 3 && line.contains("cannot run") {
        eprintln!("skipped: {line}");
        return;
    }
    let engine_dir = Path::new(TOOLS).join("engine");
    let mut engine = engine_dir.join("load.sh").is_file().then_some(engine_dir.as_path());
    if engine.is_none() {
        eprintln!("the engine is absent ({}): levels are compiled, not loaded", engine_dir.display());
    }
    let mut jobs = if only.is_some() { Vec::new() } else { case_jobs() };
    match corpus_jobs() {
        Some(j) => jobs.extend(j),
        None if only.is_some() => {
            eprintln!("skipped: ../shared/data is absent");
            return;
        }
        None => eprintln!("../shared/data is absent: only the case folders are compiled"),
    }
    if let Some(names) = only {
        jobs.retain(|j| names.contains(&j.name.as_str()));
        assert_eq!(jobs.len(), names.len(), "a LEAN level is not in CORPUS");
    }
    let levels = scratch.join("levels");
    std::fs::create_dir_all(&levels).unwrap();

    // q3map2's bsp is one thread and the engine mostly waits: three at a time.
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..3 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let o = compile_and_load(job, &levels, &tools, engine);
                    outcomes.lock().unwrap().push((i, o));
                }
            });
        }
    });
    let mut outcomes = outcomes.into_inner().unwrap();
    outcomes.sort_by_key(|(i, _)| *i);

    if outcomes.iter().any(|(_, o)| o.load_rc == 3) {
        let why = outcomes.iter().find(|(_, o)| o.load_rc == 3).unwrap().1.load.get("reason").cloned();
        eprintln!("skipped the engine: it cannot run here ({})", why.unwrap_or_default());
        engine = None;
    }
    let get = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_else(|| "-".into());
    eprintln!(
        "{:<36} {:>7} {:>8} {:>7} {:>7} {:>7} {:>7} {:>6} {:>8} {:>6}",
        "level", "brushes", "clusters", "bsp_s", "vis_s", "light_s", "cpu_s", "leaked", "bot", "bspc_w"
    );
    let mut failed = Vec::new();
    for (i, o) in &outcomes {
        let name = &jobs[*i].name;
        eprintln!(
            "{:<36} {:>7} {:>8} {:>7} {:>7} {:>7} {:>7} {:>6} {:>8} {:>6}",
            name,
            o.brushes,
            get(&o.compile, "clusters"),
            get(&o.compile, "bsp_s"),
            get(&o.compile, "vis_s"),
            get(&o.compile, "light_s"),
            o.compile_cpu.map_or("-".into(), |c| format!("{c:.2}")),
            get(&o.compile, "leaked"),
            get(&o.load, "bot"),
            get(&o.load, "aas_warnings"),
        );
        if let Some(f) = &o.failure {
            eprintln!("  {name}: {f}");
            failed.push(name.as_str());
        }
    }
    let ran: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
    let mut known: Vec<&str> = KNOWN_DEFECTS.iter().map(|(n, _)| *n).filter(|n| ran.contains(n)).collect();
    for (n, why) in KNOWN_DEFECTS.iter().filter(|(n, _)| known.contains(n)) {
        eprintln!("known defect: {n}: {why}");
    }
    failed.sort_unstable();
    known.sort_unstable();
    assert_eq!(failed, known, "levels that fail to compile or to load (see above)");
    assert!(outcomes.len() >= 2, "no level was compiled");
    if engine.is_some() {
        // Every level that passes was loaded and its bot spawned (checked above).
        let loaded =
            outcomes.iter().filter(|(_, o)| o.load.get("result").map(String::as_str) == Some("loaded"));
        assert_eq!(loaded.count(), outcomes.len() - known.len());
    }
}
