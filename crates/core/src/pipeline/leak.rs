//! The leak search's part of the pipeline (thesis 2.7): what a leak is reported as
//! (the path, in map units and in the surface's coordinates, and the surface's holes)
//! and the search of a built level.

use crate::bsp::{self, LeakOptions};
use crate::geom::DVec3;
use crate::solid;
use crate::survey::Warning;
use crate::write;
use serde::Serialize;

/// One hole in the surface, for the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OpeningReport {
    /// Edges round it.
    pub edges: usize,
    /// The first faces along it (triangles of the surface as extruded).
    pub faces: Vec<u32>,
    /// Its centre, in the surface's coordinates (file units relative to `stats.origin`).
    pub centre: [f64; 3],
}

/// A level that leaks: the path from the outside of the playable space to the player
/// start, and the holes it may have come through.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LeakReport {
    /// The path in map units, from the outside to the player start (q3map2's `.lin`).
    pub path: Vec<[f64; 3]>,
    /// The same points in the surface's coordinates (file units relative to `stats.origin`).
    pub surface_path: Vec<[f64; 3]>,
    /// Holes in the surface, largest first (at most five).
    pub openings: Vec<OpeningReport>,
    /// How many holes the surface has in all.
    pub opening_count: usize,
}

impl LeakReport {
    /// The path as a q3map2 `.lin` point file.
    pub fn lin(&self) -> Vec<u8> {
        write::lin::write_lin(&self.path.iter().map(|p| DVec3::from_array(*p)).collect::<Vec<_>>())
    }
}

/// Flood the level from its player start (thesis 2.7): the leak, if any, and the
/// octree's figures (`None` when no search was made). Problems that stop the search
/// are warnings.
pub(super) fn search_leak(
    built: &solid::Built,
    opts: &LeakOptions,
    to_surface: &dyn Fn(DVec3) -> DVec3,
    warnings: &mut Vec<Warning>,
) -> (Option<LeakReport>, Option<[usize; 2]>) {
    if !opts.search {
        return (None, None);
    }
    let search = match bsp::search_level(built, opts) {
        Ok(s) => s,
        Err(e) => {
            warnings.push(Warning::new("bsp", format!("{e}: the leak search was not made")));
            return (None, None);
        }
    };
    let cells = Some([search.cells, search.flooded]);
    let Some(leak) = search.leak else {
        if !built.limits.openings.is_empty() {
            warnings.push(Warning::new(
                "bsp",
                format!(
                    "the surface has {} holes, but the flood from the player start passed none of them (narrower than {} units, twice leak fine)",
                    built.limits.openings.len(),
                    2.0 * opts.fine
                ),
            ));
        }
        return (None, cells);
    };
    let openings = built
        .limits
        .openings
        .iter()
        .take(5)
        .map(|o| OpeningReport {
            edges: o.edges,
            faces: o.faces.iter().take(5).copied().collect(),
            centre: to_surface(o.centre).to_array(),
        })
        .collect();
    let report = LeakReport {
        path: leak.path.iter().map(|p| p.to_array()).collect(),
        surface_path: leak.path.iter().map(|p| to_surface(*p).to_array()).collect(),
        openings,
        opening_count: built.limits.openings.len(),
    };
    (Some(report), cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NoProgress;
    use crate::demo::RoomOptions;
    use crate::pipeline::*;

    fn room(o: &crate::demo::RoomOptions) -> Vec<u8> {
        let m = crate::demo::room(o);
        write::ply::write_mesh(&m.vertices, &m.triangles, "room")
    }

    fn run(name: &str, bytes: Vec<u8>, side: SideChoice) -> Products {
        // Holes left open: they are what the leak search is for.
        let opts = ConvertOptions {
            side,
            mesh: MeshSource::Keep,
            torque: false,
            holes: HoleFilling::Off,
            ..ConvertOptions::default()
        };
        convert(&[Input::new(name, bytes)], &opts, &mut NoProgress).unwrap()
    }

    #[test]
    fn a_sealed_pit_and_a_sealed_room_do_not_leak() {
        // At grid 40 the rim's prisms lean out over the gap between the curtain and
        // the hull: that space is not under the surface.
        for grid in [24, 40] {
            let demo = crate::demo::pit(&crate::demo::PitOptions { grid, ..Default::default() });
            let opts = ConvertOptions { torque: false, ..ConvertOptions::default() };
            let pit = convert(&[Input::new("pit.xyz", demo)], &opts, &mut NoProgress).unwrap();
            assert!(pit.stats.intruded);
            assert_eq!(
                (pit.leak.is_none(), pit.stats.leaked, pit.stats.openings),
                (true, false, 0),
                "grid {grid}"
            );
            let [cells, flooded] = pit.stats.leak_cells.unwrap();
            assert!(flooded > 0 && cells > flooded);
        }
        let closed = run("room.ply", room(&RoomOptions::default()), SideChoice::Extrude);
        assert!(!closed.stats.intruded);
        assert_eq!((closed.leak.is_none(), closed.stats.openings), (true, 0));
        assert!(closed.stats.leak_cells.unwrap()[1] > 0);
        // Turned off: no search, no figures.
        let mut opts = ConvertOptions {
            side: SideChoice::Extrude,
            torque: false,
            holes: HoleFilling::Off,
            ..ConvertOptions::default()
        };
        opts.leak.search = false;
        let bytes = room(&RoomOptions::holed());
        let off = convert(&[Input::new("room.ply", bytes.clone())], &opts, &mut NoProgress).unwrap();
        assert_eq!((off.leak.is_none(), off.stats.leak_cells, off.stats.openings), (true, None, 1));
        // By default an extruded surface's holes are filled: the holed room is sealed,
        // its volume the sealed room's.
        let opts = ConvertOptions { side: SideChoice::Extrude, torque: false, ..ConvertOptions::default() };
        let filled = convert(&[Input::new("room.ply", bytes)], &opts, &mut NoProgress).unwrap();
        assert_eq!((filled.leak.is_none(), filled.stats.openings), (true, 0));
        let h = &filled.stats.repair.holes;
        assert_eq!((h.holes, h.filled, h.triangles, h.vertices, h.largest), (1, 1, 2, 0, 4));
        assert!((filled.surface.signed_volume() - 40.0 * 32.0 * 16.0).abs() < 1e-6);
    }

    #[test]
    fn a_pit_with_a_missing_face_leaks_under_its_surface() {
        let (bytes, hole, origin0) = holed_pit(24);
        let out = run("pit.ply", bytes, SideChoice::Intrude);
        assert_eq!(out.stats.openings, 1);
        assert_leaks_through(&out, hole, origin0);
    }

    /// The level leaks and its path leaves the surface through the hole: its
    /// surface-coordinate points pass within a few metres of the missing face's centre.
    fn assert_leaks_through(out: &Products, hole: DVec3, origin0: DVec3) {
        let leak = out
            .leak
            .as_ref()
            .unwrap_or_else(|| panic!("no leak: {:?} {:?}", out.warnings, out.stats.leak_cells));
        let origin = DVec3::from_array(out.stats.origin) - origin0;
        let near = leak
            .surface_path
            .iter()
            .map(|p| (DVec3::from_array(*p) + origin - hole).length())
            .fold(f64::MAX, f64::min);
        assert!(near < 10.0, "the path passes {near} m from the hole");
    }

    /// The demo pit's surface without its middle face (surface coordinates), and the
    /// missing face's centre.
    fn holed_pit(grid: usize) -> (Vec<u8>, DVec3, DVec3) {
        let demo = crate::demo::pit(&crate::demo::PitOptions { grid, ..Default::default() });
        let opts = ConvertOptions { torque: false, ..ConvertOptions::default() };
        let surveys = read_all(&[Input::new("pit.xyz", demo)], &mut NoProgress).unwrap();
        let Surfaced { cloud, mut mesh, .. } =
            surface(&surveys, &opts, &mut NoProgress, &mut Vec::new()).unwrap();
        let mid = mesh.bounds().center();
        let centre = |t: &[u32; 3]| t.iter().map(|&v| mesh.vertices[v as usize]).sum::<DVec3>() / 3.0;
        let dist = |t: &[u32; 3]| (centre(t) - mid).truncate().length();
        let k = (0..mesh.triangles.len())
            .min_by(|&a, &b| dist(&mesh.triangles[a]).total_cmp(&dist(&mesh.triangles[b])))
            .unwrap();
        let hole = centre(&mesh.triangles[k]);
        mesh.triangles.remove(k);
        let points: Vec<DVec3> = mesh.vertices.iter().map(|&v| v + cloud.origin).collect();
        (write::ply::write_mesh(&points, &mesh.triangles, "holed pit"), hole, cloud.origin)
    }

    #[test]
    fn an_extruded_pit_is_sealed_as_q3map2_says_and_leaks_over_its_prisms_through_a_hole() {
        // `--extrude` on an open pit (the case demo-pit-40-extrude-scaled): the prisms
        // stand on the surface, the player is under it and falls to the hull's floor;
        // the surface's outer rim is no hole (q3map2 finds the level sealed, and the
        // player cannot climb the slot round the rim), the space over the prisms is
        // the outside.
        for grid in [24, 40] {
            let demo = crate::demo::pit(&crate::demo::PitOptions { grid, ..Default::default() });
            let opts = ConvertOptions {
                side: SideChoice::Extrude,
                torque: false,
                offset: crate::solid::Offset::Absolute(1.5),
                scale: Some(10.0),
                max_edge: crate::reconstruct::MaxEdge::None,
                ..ConvertOptions::default()
            };
            let pit = convert(&[Input::new("pit.xyz", demo)], &opts, &mut NoProgress).unwrap();
            assert!(!pit.stats.intruded);
            assert_eq!(
                (pit.leak.as_ref().map(|l| l.path.len()), pit.stats.leaked, pit.stats.openings),
                (None, false, 0),
                "grid {grid}"
            );
            let [cells, flooded] = pit.stats.leak_cells.unwrap();
            assert!(flooded > 0 && cells > flooded);
        }
        // Without its middle face it leaks, through the hole.
        let (bytes, hole, origin0) = holed_pit(24);
        let out = run("pit.ply", bytes, SideChoice::Extrude);
        assert!(!out.stats.intruded);
        assert_eq!(out.stats.openings, 1);
        assert_leaks_through(&out, hole, origin0);
    }

    #[test]
    fn a_holed_room_leaks_through_its_hole_to_the_void() {
        // One 2 m square missing from the +x wall (x = 40), at y 16..18, z 8..10.
        let out = run("room.ply", room(&RoomOptions::holed()), SideChoice::Extrude);
        assert_eq!(out.stats.openings, 1);
        let leak = out.leak.as_ref().expect("the hole leaks");
        assert!(out.stats.leaked);
        assert_eq!((leak.opening_count, leak.openings[0].edges), (1, 4));
        // From the void (next to the hull) to the player start.
        let start = bsp::player_start(&out.level).unwrap();
        assert_eq!(*leak.path.last().unwrap(), start.to_array());
        let tree = bsp::BrushTree::new(&out.level.brushes);
        let first = DVec3::from_array(leak.path[0]);
        let inside = out.level.bounds.expanded(-solid::HULL_THICKNESS);
        let to_wall = (first - inside.min).min(inside.max - first).min_element();
        assert!(to_wall < LeakOptions::DEFAULT_CELL, "{first} is {to_wall} from the hull");
        // Every step is free space, and the path crosses the wall's plane inside the hole.
        for w in leak.path.windows(2) {
            let (a, b) = (DVec3::from_array(w[0]), DVec3::from_array(w[1]));
            assert!(tree.solid_at(a).is_none() && tree.trace(a, b, DVec3::ZERO).is_none(), "{a} -> {b}");
        }
        let s = &leak.surface_path;
        let origin = DVec3::from_array(out.stats.origin);
        let cross =
            s.windows(2).find(|w| (w[0][0] + origin.x - 40.0) * (w[1][0] + origin.x - 40.0) <= 0.0).unwrap();
        for p in cross {
            let p = DVec3::from_array(*p) + origin;
            assert!((16.0..=18.0).contains(&p.y) && (8.0..=10.0).contains(&p.z), "{p}");
        }
        // The .lin: one "x y z" line a point, q3map2's %f.
        let lin = String::from_utf8(leak.lin()).unwrap();
        assert_eq!(lin.lines().count(), leak.path.len());
        let last: Vec<f64> = lin.lines().last().unwrap().split(' ').map(|x| x.parse().unwrap()).collect();
        assert_eq!(last, start.to_array().to_vec());
        assert!(
            lin.lines().all(|l| l.split(' ').all(|x| x.split_once('.').is_some_and(|(_, f)| f.len() == 6)))
        );
    }
}
