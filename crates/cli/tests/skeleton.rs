//! `tss2rmat` and `maphints` end to end on the demo tunnel network: the skeleton as
//! .rmat / OBJ / PLY, the ventilation CSV, and hint brushes that q3map2 compiles.

use quarry_core::write::quake3::parse_map;

mod common;

use common::*;

#[test]
fn the_tunnels_skeleton_and_hints_compile() {
    let dir = scratch("skeleton");
    let (xyz, tss, map) = (dir.join("t.xyz"), dir.join("t.tss"), dir.join("t.map"));
    ok(&["demo", "--shape", "tunnels", "--points", "20000", "-o", s(&xyz)]);
    ok(&["points2tss", "--method", "closed", "-o", s(&tss), s(&xyz)]);
    // Points in: reconstructed, and said so.
    let (rmat, obj, ply, csv) = (dir.join("t.rmat"), dir.join("t.obj"), dir.join("t.ply"), dir.join("t.csv"));
    let log = ok(&["tss2rmat", "--output", s(&rmat), s(&xyz)]);
    assert!(log.contains("were reconstructed as `points2tss --method closed` would"), "{log}");
    let log = ok(&["tss2rmat", "--output", s(&rmat), "--network", s(&csv), s(&tss)]);
    eprintln!("{log}");
    // The generator's graph has 19 nodes and 20 segments: so has the skeleton (the
    // Delaunay tetrahedra cut into slabs; 33 portals).
    let count = |word: &str| -> usize {
        let text = std::fs::read_to_string(&rmat).expect("rmat");
        let line = text.lines().find(|l| l.starts_with(word)).expect("count line");
        line[word.len()..].trim().parse().expect("count")
    };
    let (nodes, segments) = (count("nodes "), count("segments "));
    assert!(log.contains(&format!("tss2rmat - Reduced medial axis: {nodes} nodes")), "{log}");
    assert_eq!((nodes, segments), (19, 20));
    ok(&["tss2rmat", "-o", s(&obj), s(&tss)]);
    let o = std::fs::read_to_string(&obj).expect("obj");
    assert_eq!(
        (
            o.lines().filter(|l| l.starts_with("v ")).count(),
            o.lines().filter(|l| l.starts_with("l ")).count()
        ),
        (nodes, segments)
    );
    ok(&["tss2rmat", "-o", s(&ply), s(&tss)]);
    let p = std::fs::read_to_string(&ply).expect("ply");
    assert!(
        p.contains(&format!("element vertex {nodes}\n")) && p.contains(&format!("element edge {segments}\n")),
        "{p}"
    );
    let net = std::fs::read_to_string(&csv).expect("csv");
    assert!(
        net.starts_with("node,x,y,z,kind,volume\n")
            && net.contains("\nbranch,from,to,length,area,perimeter,volume\n")
    );
    assert_eq!(net.lines().count(), 1 + nodes + 1 + 1 + segments, "{net}");

    // The level, its hints (the skeleton from the file and computed give the same map).
    ok(&["convert", "--method", "closed", "-o", s(&map), s(&xyz)]);
    let (h1, h2) = (dir.join("h1.map"), dir.join("h2.map"));
    let log = ok(&["maphints", "--output", s(&h1), "--rmat", s(&rmat), s(&map), s(&tss)]);
    eprintln!("{log}");
    assert!(log.contains("maphints - Added "), "{log}");
    ok(&["maphints", "-o", s(&h2), s(&map), s(&tss)]);
    let (a, b) = (std::fs::read_to_string(&h1).expect("h1"), std::fs::read_to_string(&h2).expect("h2"));
    assert!(a == b, "the .rmat skeleton and the computed one gave different hints");
    let before = parse_map(&std::fs::read_to_string(&map).expect("map")).expect("parse");
    let after = parse_map(&a).expect("parse hints");
    let hints = after
        .worldspawn()
        .expect("world")
        .brushes
        .iter()
        .filter(|b| b.sides.iter().any(|s| s.texture == "common/hint"))
        .count();
    assert_eq!(after.brush_count(), before.brush_count() + hints);
    // One hint brush per portal. Measured: 23 portals of the 34 (junction or corner,
    // segment) pairs of the 19-node skeleton; the other 11 get no closed section
    // (`thresholds::section`), a known gap (30 and more on the older tetrahedra).
    assert!(log.contains(&format!("Added {hints} hint brushes at {hints} portals")), "{log}");
    // The generator's 34 junction-segment pairs: a portal at nearly each (30 here).
    assert!((28..=34).contains(&hints), "{hints} hint brushes");
    if let Some((code, text)) = q3map2_run(&h1) {
        assert_eq!(code, Some(0), "q3map2 rejected the hinted level:\n{text}");
    }
    // Wrong inputs say what to give.
    let log = fails(&["maphints", "-o", s(&h2), s(&map)]);
    assert!(log.contains("give the surface the level was made from"), "{log}");
    let log = fails(&["maphints", "-o", s(&h2), s(&tss), s(&tss)]);
    assert!(log.contains("does not give its units") || log.contains("cannot read"), "{log}");
}
