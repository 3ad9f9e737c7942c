//! The closed-surface path end to end: the generated tunnel network given as points
//! only goes through `pipeline::convert` with the method left to auto, comes back
//! closed with the generator's volume, is extruded (inside open), sealed and written,
//! every brush passes the sanity check and the player starts inside a drift.

#![allow(clippy::unwrap_used)] // test: a failure should stop the test

use quarry_core::demo::{PitOptions, TunnelOptions, pit, tunnel_points};
use quarry_core::pipeline::{ConvertError, ConvertOptions, Input, convert};
use quarry_core::reconstruct::{Method, ReconstructError};
use quarry_core::solid::sanity_check;
use quarry_core::{DVec3, NoProgress};

fn origin_of(keys: &[(String, String)]) -> DVec3 {
    let v: Vec<f64> =
        keys.iter().find(|k| k.0 == "origin").unwrap().1.split(' ').map(|x| x.parse().unwrap()).collect();
    DVec3::new(v[0], v[1], v[2])
}

#[test]
fn the_tunnel_network_becomes_a_level_with_the_player_inside() {
    let t = tunnel_points(&TunnelOptions::with_points(6_813));
    let input = Input::new("tunnels.xyz", t.to_xyz());
    // One prism a face (`tolerance: none`): the figures below are the thesis's.
    let mut opts = ConvertOptions::default();
    opts.tolerance = quarry_core::reconstruct::Tolerance::None;
    let out = convert(&[input], &opts, &mut NoProgress).unwrap();
    let s = &out.stats;
    let choice = s.method.unwrap();
    assert_eq!(choice.method, Method::Closed, "{choice}");
    assert!(choice.layering.unwrap().fraction() > 0.2, "{choice}");
    let c = s.closed.as_ref().unwrap();
    assert_eq!((c.surfaces, c.genus), (1, 2), "{c:?}");
    assert!((c.volume / t.volume - 1.0).abs() < 0.01, "volume {} vs {}", c.volume, t.volume);
    assert!((out.surface.signed_volume() - c.volume).abs() < 1e-6);
    // Extruded: the inside stays open, the brushes go outside.
    assert!(!s.intruded);
    assert_eq!(s.prisms, s.faces);
    assert_eq!(s.brushes, s.prisms + 6);
    let problems = sanity_check(&out.level);
    assert!(problems.is_empty(), "{} problems, e.g. {}", problems.len(), problems[0]);
    assert!(out.torque_zip.as_ref().is_some_and(|z| z.len() > 1000) && s.torque_pieces > 0);
    let map = String::from_utf8(out.map.clone()).unwrap();
    assert_eq!(map.matches("\"info_player_start\"").count(), 1);

    // The player start and every light are inside the tunnels; the player stands on
    // the floor (a floor within a metre below its origin) with headroom above (a
    // Quake III player's box reaches 32 units up, 24 down).
    let units = out.level.units;
    let local = |map: DVec3| map / units.scale + DVec3::from_array(units.origin) - t.origin;
    for e in &out.level.entities {
        let p = local(origin_of(&e.keys));
        assert!(t.contains(p), "{} at {p} (local metres) is outside the tunnels", e.classname);
    }
    let start = out.level.entities.iter().find(|e| e.classname == "info_player_start").unwrap();
    let p = local(origin_of(&start.keys));
    let metre = 1.0;
    assert!(!t.contains(p - DVec3::Z * (metre + 0.05)), "no floor under the player at {p}");
    for dz in [-24.0, 0.0, 32.0, 56.0] {
        for (dx, dy) in [(0.0, 0.0), (16.0, 16.0), (-16.0, 16.0), (16.0, -16.0), (-16.0, -16.0)] {
            let q = p + DVec3::new(dx, dy, dz) / units.scale;
            assert!(t.contains(q), "the player's box leaves the tunnels at {q}");
        }
    }
}

#[test]
fn the_method_can_be_forced_and_says_why_it_cannot_close_a_sheet() {
    // A pit is a height field: auto meshes it as terrain (and intrudes it).
    let input = Input::new("pit.xyz", pit(&PitOptions { grid: 24, ..PitOptions::default() }));
    let out = convert(std::slice::from_ref(&input), &ConvertOptions::default(), &mut NoProgress).unwrap();
    assert_eq!(out.stats.method.unwrap().method, Method::Terrain);
    assert!(out.stats.closed.is_none() && out.stats.intruded);
    // The same pit forced closed: a closed slab around the pit (its hull), extruded.
    let mut opts = ConvertOptions::default();
    opts.method = Method::Closed;
    let closed = convert(std::slice::from_ref(&input), &opts, &mut NoProgress).unwrap();
    assert_eq!(closed.stats.method.unwrap().layering, None);
    assert_eq!(closed.stats.closed.as_ref().unwrap().surfaces, 1);
    assert!(!closed.stats.intruded);
    assert!(sanity_check(&closed.level).is_empty());
    // A flat sheet given to the closed method: a clear error naming the other method.
    let sheet: String = (0..400).map(|i| format!("{} {} 5\n", i % 20, i / 20)).collect();
    let flat = Input::new("sheet.xyz", sheet.into_bytes());
    let e = convert(&[flat], &opts, &mut NoProgress).unwrap_err();
    assert!(matches!(e, ConvertError::Reconstruct(ReconstructError::Flat { points: 400, .. })), "{e:?}");
    assert!(e.to_string().contains("`method` setting to terrain"), "{e}");
    // The option travels in the page's URL vocabulary.
    let text = toml::to_string(&opts).unwrap();
    assert!(text.contains("method = \"closed\""), "{text}");
    let back: ConvertOptions = toml::from_str(&text).unwrap();
    assert_eq!(back.method, Method::Closed);
}
