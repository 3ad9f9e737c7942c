use quarry_core::read::{read, ReadOptions};
use std::path::Path;

#[test]
fn explore() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data"));
    for sub in ["dxf", "mesh", "points"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(sub)).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let name = f.file_name().unwrap().to_str().unwrap().to_string();
            let bytes = std::fs::read(&f).unwrap();
            let t = std::time::Instant::now();
            match read(&name, &bytes, &ReadOptions::default()) {
                Ok(s) => {
                    let area: f64 = s.triangles.iter().map(|t| { let v = |i: u32| s.vertices[i as usize]; 0.5 * (v(t[1]) - v(t[0])).cross(v(t[2]) - v(t[0])).length() }).sum();
                    eprintln!("{name}: {:?} v={} t={} area={area:.1} {:?}", t.elapsed(), s.vertices.len(), s.triangles.len(), s.counts);
                    for w in &s.warnings { eprintln!("    W {w}"); }
                }
                Err(e) => eprintln!("{name}: ERR {e}"),
            }
        }
    }
}
