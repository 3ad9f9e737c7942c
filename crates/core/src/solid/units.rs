use super::{MapUnits, SolidError, SolidOptions};
use crate::geom::{Aabb, DVec3, WORLD_HALF};
use crate::mesh::{Mesh, remove_repeated_triangles};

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

/// Pick the map units: the level's centre goes to the map origin, and the scale is
/// [`SolidOptions::DEFAULT_SCALE`] (or the one asked for) unless the sealed level
/// would leave the +-65536 world, in which case the largest scale that fits is used.
///
/// # Errors
/// [`SolidError::TooLarge`] when an explicit scale does not fit, `BadScale` when it
/// is not positive.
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
        None => SolidOptions::DEFAULT_SCALE.min(fit),
    };
    Ok(MapUnits { origin: (origin + center).to_array(), scale })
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
