//! The page's downloads besides the map: the conversion report (text in the thesis's
//! style, and JSON) and one .zip of everything. Pure Rust: tested natively.

use quarry_core::analyse::GeometryReport;
use quarry_core::pipeline::{LeakReport, Stats};
use quarry_core::survey::Warning;
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use zip::write::SimpleFileOptions;

/// What a report says about one conversion.
#[derive(Clone, Debug, Serialize)]
pub struct Report<'a> {
    /// The converter, e.g. `quarry-web 0.1.0 (threads)`.
    pub version: String,
    /// Input file names.
    pub files: &'a [String],
    /// The options it ran with, as the page sends them (the URL's vocabulary).
    pub options: &'a serde_json::Value,
    /// Figures.
    pub stats: &'a Stats,
    /// Milliseconds per stage, in the order they ran.
    pub times: Vec<(&'static str, f64)>,
    /// Milliseconds from start to end.
    pub total_ms: f64,
    /// Threads it ran on.
    pub threads: usize,
    /// Recoverable problems.
    pub warnings: &'a [Warning],
    /// The survey surface's geometry report, as `quarry geometryinfo --json` gives it
    /// (with the skeleton and regions once the page computed them).
    pub geometry: GeometryReport,
}

impl Report<'_> {
    /// The report as the thesis's tools print it, one fact a line.
    pub fn text(&self) -> String {
        let s = self.stats;
        let mut t = String::new();
        let _ = writeln!(t, "{} - {}", self.version, self.files.join(", "));
        let _ = writeln!(t, "Read {} points and {} faces", s.points_read, s.faces_read);
        let _ = writeln!(t, "Removed {} repeated points, {} points remain", s.duplicates_removed, s.points);
        let [x, y, z] = s.dimensions;
        let _ = writeln!(t, "Surface of {} faces, {x:.3} x {y:.3} x {z:.3}, area {:.3}", s.faces, s.area);
        if let Some(x) = &s.simplified {
            if x.max_triangles > 0 && x.bspc.is_none() {
                let _ = writeln!(
                    t,
                    "Tolerance auto: {} faces are more than the compile budget of {}; simplified up to {:.4} (the median edge)",
                    x.triangles_before,
                    x.max_triangles,
                    2.0 * x.tolerance
                );
            }
            if let Some(b) = &x.bspc {
                let _ = writeln!(t, "Tolerance auto: {b}");
            }
            let _ = writeln!(
                t,
                "Simplified {} faces to {} within {:.4} (largest deviation measured {:.4})",
                x.triangles_before, x.triangles_after, x.tolerance, x.deviation
            );
        }
        let side = if s.intruded { "intruded" } else { "extruded" };
        let _ = writeln!(t, "Offset is {:.4} ({side})", s.offset);
        let [ox, oy, oz] = s.origin;
        let _ = writeln!(t, "Scale is {} map units per unit, origin ({ox}, {oy}, {oz})", s.scale);
        let _ = writeln!(
            t,
            "{} brushes: {} prisms ({} converged), {} hull brushes{}",
            s.brushes,
            s.prisms,
            s.converged,
            s.brushes.saturating_sub(s.prisms + s.reserve),
            if s.reserve > 0 {
                format!(", {} hidden prisms of bspc's plane reserve", s.reserve)
            } else {
                String::new()
            }
        );
        if let Some(m) = &s.merge {
            let _ = writeln!(t, "{m}");
        }
        if s.torque_pieces > 0 {
            let _ = writeln!(t, "Torque package of {} pieces", s.torque_pieces);
        }
        let _ = writeln!(t, "\nStage times ({} threads)", self.threads);
        for (stage, ms) in &self.times {
            let _ = writeln!(t, "  {stage:<12} {ms:>10.1} ms");
        }
        let _ = writeln!(t, "  {:<12} {:>10.1} ms", "total", self.total_ms);
        let _ = writeln!(t, "\n{} warnings", self.warnings.len());
        for w in self.warnings {
            let mut place = w.source.clone();
            if let Some(line) = w.line {
                let _ = write!(place, ":{line}");
            }
            if let Some(e) = &w.entity {
                let _ = write!(place, " ({e})");
            }
            let _ = writeln!(t, "  {place}: {}", w.message);
        }
        let _ = writeln!(t, "\nSettings: {}", self.options);
        t
    }

    /// The report as JSON (the same facts, for scripts).
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// What the page says of a level that leaks, in its own words: where the flood from the
/// player start got out, the largest hole (in the survey's units), and what to do.
pub fn leak_message(name: &str, stats: &Stats, leak: &LeakReport) -> String {
    let at = |p: [f64; 3]| format!("({:.1} {:.1} {:.1})", p[0], p[1], p[2]);
    let origin = stats.origin;
    let survey = |p: [f64; 3]| at([p[0] + origin[0], p[1] + origin[1], p[2] + origin[2]]);
    let steps = leak.path.len().saturating_sub(1);
    let mut text = match (leak.surface_path.first(), leak.surface_path.last()) {
        (Some(&outside), Some(&start)) => format!(
            "{name} leaks: the flood from the player start at {} reached the outside of the level at {} in {steps} steps (the survey's units).",
            survey(start),
            survey(outside)
        ),
        _ => format!("{name} leaks: the flood from the player start reached the outside of the level."),
    };
    if let Some(o) = leak.openings.first() {
        let s = if leak.opening_count == 1 { "" } else { "s" };
        text.push_str(&format!(
            " The surface has {} hole{s}, the largest {} edges round {}.",
            leak.opening_count,
            o.edges,
            survey(o.centre)
        ));
    }
    text
}

/// The geometry report of a conversion's survey surface, as `quarry geometryinfo` words
/// it: the statistics block, the surface's closure, and what repair changed when it did.
pub fn geometry(files: &[String], stats: &Stats) -> GeometryReport {
    GeometryReport {
        input: files.join(", "),
        reconstructed: stats.method.as_ref().map(|m| m.method.to_string()),
        measures: stats.geometry.clone(),
        repair: stats.repair.changed().then(|| stats.repair.clone()),
        skeleton: None,
    }
}

/// A geometry report's sections for the page's table: `[{title, rows: [[name,
/// value]]}]`.
#[derive(Clone, Debug, Serialize)]
pub struct Table {
    /// The section's heading.
    pub title: String,
    /// Its rows, (name, value).
    pub rows: Vec<(String, String)>,
}

/// The page's tables of a geometry report.
pub fn tables(report: &GeometryReport) -> Vec<Table> {
    report.sections().into_iter().map(|s| Table { title: s.title, rows: s.rows }).collect()
}

/// One .zip of `(name, bytes)` entries, in the order given; the same bytes for the
/// same entries (no clock in it).
///
/// # Errors
/// When the archive cannot be written (a name given twice).
pub fn zip_of(entries: &[(String, &[u8])]) -> Result<Vec<u8>, String> {
    let options = SimpleFileOptions::DEFAULT
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::DEFAULT)
        .unix_permissions(0o644);
    let mut zw = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, bytes) in entries {
        zw.start_file(name.as_str(), options).map_err(|e| format!("{name}: {e}"))?;
        zw.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zw.finish().map(std::io::Cursor::into_inner).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read as _;

    #[allow(clippy::needless_update, reason = "Stats gains fields as stages are added")]
    fn stats() -> Stats {
        Stats {
            points_read: 1600,
            faces_read: 0,
            duplicates_removed: 2,
            points: 1598,
            faces: 3042,
            brushes: 3048,
            prisms: 3042,
            converged: 5,
            dimensions: [40.0, 40.0, 10.5],
            area: 1750.25,
            offset: 0.1,
            scale: 32.0,
            origin: [100.0, 200.0, -3.0],
            intruded: true,
            torque_pieces: 0,
            simplified: Some(quarry_core::pipeline::SimplifyStats {
                triangles_before: 9000,
                triangles_after: 3042,
                tolerance: 0.02,
                deviation: 0.0193,
                border_collapses: 12,
                max_triangles: 0,
                bspc: None,
            }),
            merge: Some(quarry_core::solid::MergeReport {
                tolerance: 0.02,
                before: 3042,
                after: 1012,
                deviation: 0.0187,
                ..Default::default()
            }),
            ..Stats::default()
        }
    }

    #[test]
    fn text_and_json_say_the_same_facts() {
        let files = vec!["pit.xyz".to_string()];
        let options = serde_json::json!({"offset": "@0.1"});
        let s = stats();
        let warnings = vec![Warning {
            source: "pit.xyz".into(),
            line: Some(7),
            entity: None,
            message: "a line with 2 numbers was skipped".into(),
        }];
        let r = Report {
            version: "quarry-web 0.1.0".into(),
            files: &files,
            options: &options,
            stats: &s,
            times: vec![("read", 1.25), ("solid", 10.0)],
            total_ms: 12.5,
            threads: 2,
            warnings: &warnings,
            geometry: geometry(&files, &s),
        };
        let text = r.text();
        for line in [
            "quarry-web 0.1.0 - pit.xyz",
            "Read 1600 points and 0 faces",
            "Removed 2 repeated points, 1598 points remain",
            "Simplified 9000 faces to 3042 within 0.0200 (largest deviation measured 0.0193)",
            "Offset is 0.1000 (intruded)",
            "Scale is 32 map units per unit, origin (100, 200, -3)",
            "3048 brushes: 3042 prisms (5 converged), 6 hull brushes",
            "Merged 3,042 prisms into 1,012 brushes within 0.02 (largest deviation 0.0187)",
            "  read                1.2 ms",
            "  total              12.5 ms",
            "  pit.xyz:7: a line with 2 numbers was skipped",
            "Settings: {\"offset\":\"@0.1\"}",
        ] {
            assert!(text.contains(line), "{line:?} in\n{text}");
        }
        assert!(!text.contains("Torque package"), "no Torque line when none was made");
        let json: serde_json::Value = serde_json::from_str(&r.json()).expect("JSON");
        assert_eq!(json["stats"]["brushes"], 3048);
        assert_eq!(json["times"][1], serde_json::json!(["solid", 10.0]));
        assert_eq!(json["warnings"][0]["line"], 7);
        assert_eq!(json["options"]["offset"], "@0.1");
        assert_eq!(json["geometry"]["input"], "pit.xyz", "geometryinfo's report in it");
    }

    fn row<'a>(tables: &'a [Table], name: &str) -> &'a str {
        tables.iter().flat_map(|t| &t.rows).find(|r| r.0 == name).map_or("", |r| r.1.as_str())
    }

    #[test]
    fn the_geometry_table_measures_the_survey_surface() {
        use quarry_core::pipeline::{ConvertOptions, Input, convert};
        // A closed 10 m cube of its own faces: area 600, volume 1000.
        let mut obj = String::new();
        for z in [0, 10] {
            for (x, y) in [(0, 0), (10, 0), (10, 10), (0, 10)] {
                obj.push_str(&format!("v {x} {y} {z}\n"));
            }
        }
        for f in [
            "1 3 2", "1 4 3", "5 6 7", "5 7 8", "1 2 6", "1 6 5", "2 3 7", "2 7 6", "3 4 8", "3 8 7",
            "4 1 5", "4 5 8",
        ] {
            obj.push_str(&format!("f {f}\n"));
        }
        let files = vec!["cube.obj".to_string()];
        let cube = Input::new("cube.obj", obj.into_bytes());
        let out =
            convert(&[cube], &ConvertOptions::default(), &mut quarry_core::NoProgress).expect("converts");
        let t = tables(&geometry(&files, &out.stats));
        assert_eq!(t[0].title, "Statistics of cube.obj");
        assert_eq!(row(&t, "Faces"), "12");
        assert_eq!(row(&t, "Points"), "8");
        assert_eq!(row(&t, "Surface Area"), "600.0");
        assert_eq!(row(&t, "Volume"), "1000.0");
        assert_eq!(row(&t, "Closed"), "yes");
        assert_eq!(row(&t, "Dimensions"), "(10.0, 10.0, 10.0)");
        assert_eq!(row(&t, "Lowest corner"), "(0, 0, 0)", "in the survey's frame, not the map's");
        assert_eq!(row(&t, "Reconstructed"), "", "its own faces were kept");

        // Points of an open pit: reconstructed, open, no volume.
        let pit = quarry_core::demo::pit(&quarry_core::demo::PitOptions { grid: 12, ..Default::default() });
        let out =
            convert(&[Input::new("pit.xyz", pit)], &ConvertOptions::default(), &mut quarry_core::NoProgress)
                .expect("converts");
        let t = tables(&geometry(&["pit.xyz".to_string()], &out.stats));
        assert_eq!(
            row(&t, "Faces"),
            out.stats.faces.to_string(),
            "the survey surface's, before simplification"
        );
        assert_eq!(row(&t, "Volume"), "N/A");
        assert_eq!(row(&t, "Closed"), "no");
        assert!(row(&t, "Reconstructed").contains("terrain"), "{t:?}");
        assert!(geometry(&["pit.xyz".to_string()], &out.stats).text().contains("Statistics of pit.xyz"));
    }

    #[test]
    fn a_leak_is_told_in_the_survey_s_units() {
        use quarry_core::pipeline::OpeningReport;
        let s = Stats { origin: [100.0, 200.0, 0.0], ..Stats::default() };
        let leak = LeakReport {
            path: vec![[0.0; 3]; 4],
            surface_path: vec![[40.0, 17.0, 9.0], [30.0, 17.0, 9.0], [20.0, 15.0, 2.0], [10.0, 15.0, 2.0]],
            openings: vec![OpeningReport { edges: 4, faces: vec![7, 8], centre: [40.0, 17.0, 9.0] }],
            opening_count: 1,
        };
        assert_eq!(
            leak_message("room.obj", &s, &leak),
            "room.obj leaks: the flood from the player start at (110.0 215.0 2.0) reached the outside of the level at \
             (140.0 217.0 9.0) in 3 steps (the survey's units). The surface has 1 hole, the largest 4 edges round (140.0 217.0 9.0)."
        );
    }

    #[test]
    fn the_zip_holds_every_entry_and_is_the_same_each_time() {
        let entries = vec![("a.map".to_string(), &b"{ }"[..]), ("b/c.txt".to_string(), &b"hello"[..])];
        let zip = zip_of(&entries).expect("zip");
        assert_eq!(zip_of(&entries).expect("zip"), zip, "deterministic");
        let mut archive = zip::ZipArchive::new(std::io::Cursor::new(zip)).expect("reads back");
        assert_eq!(archive.len(), 2);
        let mut text = String::new();
        archive.by_name("b/c.txt").expect("entry").read_to_string(&mut text).expect("read");
        assert_eq!(text, "hello");
        let twice = vec![("a".to_string(), &b""[..]), ("a".to_string(), &b""[..])];
        assert!(zip_of(&twice).is_err());
    }
}
