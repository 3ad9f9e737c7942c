use super::{MapUnits, SolidError, SolidOptions};
use crate::geom::{Aabb, DVec3, WORLD_HALF};
use crate::mesh::{Mesh, remove_repeated_triangles};
use crate::survey::Warning;

/// Room kept between the sealed level and the world's edge, in map units.
const WORLD_MARGIN: f64 = 512.0;

/// The sealed level's extent around a surface: the hull pads (see `hull`) plus
/// headroom above an open pit, in file units for a given scale.
pub(super) fn hull_padding(size: DVec3, depth_file: f64, intrude: bool) -> (DVec3, DVec3) {
    let horizontal = size.x.max(size.y);
    let pad = DVec3::splat(depth_file * 2.0);
    let mut top = pad;
    if intrude {
        top.z += (0.1 * horizontal).max(size.z * 0.5);
    }
    (pad, top)
}

/// A Quake III player's height in map units (its box is 32 x 32 x 56).
pub const PLAYER_HEIGHT: f64 = 56.0;

/// The automatic scale makes the surface's longest side at least this many player
/// heights (448 map units, 14 m at 32 units a metre): a smaller model is scaled up.
pub const MIN_SPAN_PLAYERS: f64 = 8.0;

/// Fitted below `DEFAULT_SCALE / WARN_FACTOR` map units per file unit (a player more
/// than twice as tall as at the default, 3.5 m for a survey in metres), the level is
/// written with a warning.
pub const WARN_FACTOR: f64 = 2.0;

/// Fitted below `DEFAULT_SCALE / REFUSE_FACTOR` (2 map units a metre: a player 28 m
/// tall, 16 times a person), the level is refused unless the scale is given.
pub const REFUSE_FACTOR: f64 = 16.0;

/// Pick the map units: the level's centre goes to the map origin, and the scale is
/// the one asked for or, by default, [`SolidOptions::DEFAULT_SCALE`] (a player 1.75
/// file units tall), raised so the surface's longest side spans at least
/// [`MIN_SPAN_PLAYERS`] player heights (a 0.15 m model is scaled up to be played
/// in), and lowered when the sealed level would leave the +-65536 world to the
/// largest scale that fits.
///
/// # Errors
/// [`SolidError::TooLarge`] when an explicit scale does not fit, `BadScale` when it
/// is not positive, [`SolidError::Unplayable`] when the scale that fits makes a player
/// taller than [`REFUSE_FACTOR`] people.
pub fn choose_units(
    bounds: &Aabb,
    depth_file: f64,
    intrude: bool,
    scale: Option<f64>,
    origin: DVec3,
) -> Result<MapUnits, SolidError> {
    let size = bounds.size();
    let (pad, top) = hull_padding(size, depth_file, intrude);
    let lo = bounds.min - pad;
    let hi = bounds.max + top;
    let center = ((lo + hi) * 0.5).round();
    let half = (hi - center).max(center - lo).max_element().max(1e-9);
    // Hull slabs are a fixed number of map units thick: leave room for them too.
    let room = WORLD_HALF - WORLD_MARGIN;
    let fit = room / half;
    let scale = match scale {
        Some(s) if !(s.is_finite() && s > 0.0) => return Err(SolidError::BadScale(s)),
        Some(s) if s > fit => {
            return Err(SolidError::TooLarge {
                scale: s,
                span: 2.0 * half * s,
                world: 2.0 * WORLD_HALF,
                fit,
            });
        }
        Some(s) => s,
        None => {
            let longest = size.max_element();
            let playable = if longest > 0.0 { MIN_SPAN_PLAYERS * PLAYER_HEIGHT / longest } else { 0.0 };
            let s = SolidOptions::DEFAULT_SCALE.max(playable).min(fit);
            if s < SolidOptions::DEFAULT_SCALE / REFUSE_FACTOR {
                return Err(SolidError::Unplayable {
                    span: longest,
                    fit,
                    player: PLAYER_HEIGHT / fit,
                    crop: longest * fit / SolidOptions::DEFAULT_SCALE,
                });
            }
            s
        }
    };
    Ok(MapUnits { origin: (origin + center).to_array(), scale })
}

/// The warning of a level fitted into the world at a scale that makes a player more
/// than [`WARN_FACTOR`] times as tall as at the default (`None` otherwise, and for a
/// scale that was asked for).
pub(super) fn playability(units: &MapUnits, asked: Option<f64>, span: f64) -> Option<Warning> {
    let s = units.scale;
    if asked.is_some() || s >= SolidOptions::DEFAULT_SCALE / WARN_FACTOR {
        return None;
    }
    Some(Warning::new(
        "solid",
        format!(
            "the surface is {span:.0} file units across: fitting it into the +-65,536 world takes {s:.4} map units \
             per file unit, where a player ({PLAYER_HEIGHT} map units) is {:.1} file units tall; crop the survey \
             to at most {:.0} file units across (what fits at {} map units a file unit), split it into pieces, \
             or give the scale explicitly",
            PLAYER_HEIGHT / s,
            span * s / SolidOptions::DEFAULT_SCALE,
            SolidOptions::DEFAULT_SCALE
        ),
    ))
}

/// Collapse every edge shorter than `min_edge` (union of its end points, merged to
/// the lower index), then drop the triangles that became degenerate. Returns the
/// number of edges collapsed.
pub(super) fn collapse_short_edges(mesh: &mut Mesh, min_edge: f64) -> usize {
    let n = mesh.vertices.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    let limit = min_edge * min_edge;
    let mut collapsed = 0;
    for t in 0..mesh.triangles.len() {
        let tri = mesh.triangles[t];
        for e in 0..3 {
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            if mesh.vertices[a as usize].distance_squared(mesh.vertices[b as usize]) < limit {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                if ra != rb {
                    let (lo, hi) = (ra.min(rb), ra.max(rb));
                    parent[hi as usize] = lo;
                    collapsed += 1;
                }
            }
        }
    }
    if collapsed == 0 {
        return 0;
    }
    for tri in &mut mesh.triangles {
        for v in tri.iter_mut() {
            *v = find(&mut parent, *v);
        }
    }
    mesh.triangles.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    // Two triangles that now share all three corners: keep the first.
    remove_repeated_triangles(&mut mesh.triangles);
    collapsed
}

/// Drop the slivers: triangles narrower than `min_width` (their smallest altitude),
/// whose brushes q3map2 would weld flat. Returns how many were dropped. The gap they
/// leave is thinner than `min_width` and the hull still seals the level.
pub(super) fn drop_slivers(mesh: &mut Mesh, min_width: f64) -> usize {
    let before = mesh.triangles.len();
    let vertices = &mesh.vertices;
    mesh.triangles.retain(|t| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
        let twice_area = (b - a).cross(c - a).length();
        twice_area >= min_width * longest
    });
    before - mesh.triangles.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utm_pit_is_centred_and_fits() {
        let b = Aabb { min: DVec3::new(-181.0, -76.0, -71.0), max: DVec3::new(182.0, 77.0, 71.0) };
        let origin = DVec3::new(477971.0, 6771696.0, 226.0);
        let u = choose_units(&b, 0.13, true, None, origin).unwrap();
        assert_eq!(u.scale, SolidOptions::DEFAULT_SCALE);
        let big = Aabb { min: DVec3::splat(-3000.0), max: DVec3::splat(3000.0) };
        let u = choose_units(&big, 1.0, false, None, origin).unwrap();
        // Half-span 3000 + 2 (pad) -> (65536 - 512) / 3002.
        assert!((u.scale - 65024.0 / 3002.0).abs() < 1e-9, "{}", u.scale);
        assert!(matches!(
            choose_units(&big, 1.0, false, Some(32.0), origin),
            Err(SolidError::TooLarge { .. })
        ));
        assert!(matches!(choose_units(&big, 1.0, false, Some(-1.0), origin), Err(SolidError::BadScale(_))));
    }

    /// A 0.15 m model is scaled up until its longest side spans 8 player heights; a
    /// 10,000 km survey that only fits at 0.0065 map units a metre is refused with the
    /// figures (or written at an explicit scale); in between, a warning.
    #[test]
    fn small_models_are_scaled_up_and_huge_ones_refused() {
        let bunny = Aabb { min: DVec3::new(-0.075, -0.06, 0.0), max: DVec3::new(0.075, 0.06, 0.15) };
        let u = choose_units(&bunny, 0.0002, false, None, DVec3::ZERO).unwrap();
        assert!((u.scale - 448.0 / 0.15).abs() < 1e-9, "{}", u.scale);
        assert!(playability(&u, None, 0.15).is_none());
        // An explicit scale is kept.
        assert_eq!(choose_units(&bunny, 0.0002, false, Some(32.0), DVec3::ZERO).unwrap().scale, 32.0);

        let survey = Aabb { min: DVec3::new(-5e6, -5e6, 0.0), max: DVec3::new(5e6, 5e6, 100.0) };
        let Err(SolidError::Unplayable { span, fit, player, crop }) =
            choose_units(&survey, 1.0, true, None, DVec3::ZERO)
        else {
            panic!("a 10,000 km survey at auto scale");
        };
        assert_eq!(span, 1e7);
        // Half-span 5e6 + 2 (pad) -> (65536 - 512) / 5000002.
        assert!((fit - 65024.0 / 5_000_002.0).abs() < 1e-12, "{fit}");
        assert!((player - 56.0 / fit).abs() < 1e-6 && player > 4300.0, "{player}");
        assert!((crop - 1e7 * fit / 32.0).abs() < 1e-6, "{crop}");
        let e = SolidError::Unplayable { span, fit, player, crop };
        assert_eq!(
            e.to_string(),
            "the surface is 10000000 file units across: fitting it into the +-65,536 world takes 0.013 map units \
             per file unit, where a player (56 map units) would be 4306 file units tall; nothing was written: crop \
             the survey to at most 4064 file units across (what fits at 32 map units a file unit), split it into \
             pieces, or give the scale explicitly (0.013 or less) to write it anyway"
        );
        let u = choose_units(&survey, 1.0, true, Some(0.01), DVec3::ZERO).unwrap();
        assert_eq!(u.scale, 0.01);
        assert!(playability(&u, Some(0.01), 1e7).is_none(), "asked for");

        // 20 km: fits at 6.5, a player 8.6 m tall: written with a warning.
        let wide = Aabb { min: DVec3::new(-1e4, -1e4, 0.0), max: DVec3::new(1e4, 1e4, 100.0) };
        let u = choose_units(&wide, 1.0, false, None, DVec3::ZERO).unwrap();
        assert!((u.scale - 65024.0 / 10_002.0).abs() < 1e-9, "{}", u.scale);
        let w = playability(&u, None, 2e4).expect("a warning");
        assert!(w.message.starts_with("the surface is 20000 file units across: fitting it into the +-65,536 world takes 6.5011 map units per file unit, where a player (56 map units) is 8.6 file units tall; crop the survey to at most 4063 file units"), "{}", w.message);
    }

    #[test]
    fn slivers_are_dropped() {
        let v = vec![DVec3::ZERO, DVec3::X * 100.0, DVec3::new(50.0, 0.05, 0.0), DVec3::new(50.0, 30.0, 0.0)];
        let mut m = Mesh::new(v, vec![[0, 1, 2], [0, 1, 3]]);
        assert_eq!(drop_slivers(&mut m, 0.25), 1);
        assert_eq!(m.triangles, vec![[0, 1, 3]]);
    }

    #[test]
    fn short_edges_collapse() {
        let v = vec![DVec3::ZERO, DVec3::X * 10.0, DVec3::Y * 10.0, DVec3::new(0.05, 0.0, 0.0)];
        let mut m = Mesh::new(v, vec![[0, 1, 2], [0, 3, 2], [3, 1, 2]]);
        assert_eq!(collapse_short_edges(&mut m, 0.25), 1);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }
}
