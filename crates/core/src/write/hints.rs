//! Hint brushes at the volumetric thresholds (`quarry maphints`, thesis 4.5 and 4.7),
//! added to an existing Quake III `.map`.
//!
//! Each portal becomes one convex brush: the convex hull of the portal's outline in
//! its plane, widened by [`HintOptions::margin`] so it reaches into the walls, and
//! [`HintOptions::depth`] thick toward the junction. The side on the portal plane is
//! `common/hint` (q3map2 splits the BSP there first), every other side `common/skip`
//! (ignored). The brushes are structural (content flags 0) and go at the end of the
//! worldspawn entity; the rest of the file is kept byte for byte.

use super::num::f64_string;
use super::quake3::parse_map;
use crate::analyse::thresholds::Portal;
use crate::geom::DVec3;
use crate::solid::MapUnits;

/// Options of [`add_hints`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct HintOptions {
    /// How far each hint reaches past the portal's outline (map units).
    pub margin: f64,
    /// Thickness of a hint brush (map units).
    pub depth: f64,
    /// A corner of the outline within this distance of the line through its two
    /// neighbours is dropped (map units): a near-degenerate cross-section keeps the
    /// same sides whatever its last bits, and no side is shorter than this.
    pub straight: f64,
    /// Shader of the portal side.
    pub hint: String,
    /// Shader of the other sides.
    pub skip: String,
}

impl HintOptions {
    /// Default [`HintOptions::margin`].
    pub const DEFAULT_MARGIN: f64 = 8.0;
    /// Default [`HintOptions::depth`].
    pub const DEFAULT_DEPTH: f64 = 8.0;
    /// Default [`HintOptions::straight`]: well over q3map2's 0.1-unit weld, under
    /// the margin.
    pub const DEFAULT_STRAIGHT: f64 = 1.0;
}

impl Default for HintOptions {
    fn default() -> Self {
        HintOptions {
            margin: Self::DEFAULT_MARGIN,
            depth: Self::DEFAULT_DEPTH,
            straight: Self::DEFAULT_STRAIGHT,
            hint: "common/hint".into(),
            skip: "common/skip".into(),
        }
    }
}

/// Why no hints were added.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HintError {
    /// The map text does not parse.
    #[error("the map does not read: {0}")]
    Map(String),
    /// No worldspawn entity to add brushes to.
    #[error("the map has no worldspawn entity to add hint brushes to")]
    NoWorldspawn,
    /// The header that gives the unit transform is missing.
    #[error(
        "the map's first line does not say its units (`// Quarry level: ... units: 1 file unit = S map units, origin X Y Z`): \
         give them (the scale and origin tss2map used)"
    )]
    NoUnits,
}

/// The unit transform in the header line Quarry's writer puts on a `.map`.
pub fn map_units(text: &str) -> Option<MapUnits> {
    let first = text.lines().next()?;
    let rest = first.split("units: 1 file unit = ").nth(1)?;
    let mut f = rest.split_whitespace();
    let scale: f64 = f.next()?.parse().ok()?;
    if f.next()? != "map" || f.next()? != "units," || f.next()? != "origin" {
        return None;
    }
    let mut o = [0.0f64; 3];
    for x in &mut o {
        *x = f.next()?.trim_end_matches(',').parse().ok()?;
    }
    (scale.is_finite() && scale > 0.0 && o.iter().all(|x| x.is_finite()))
        .then_some(MapUnits { origin: o, scale })
}

/// One hint brush per portal, as `.map` brush text (portal coordinates are file
/// coordinates less `offset`).
pub fn hint_brushes(portals: &[Portal], offset: DVec3, units: &MapUnits, opts: &HintOptions) -> Vec<String> {
    let mut out = Vec::new();
    for p in portals {
        let s = &p.section;
        if s.polygon.len() < 3 {
            continue;
        }
        let n = s.normal;
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let origin = units.to_map(s.center + offset);
        let flat: Vec<[f64; 2]> = s
            .polygon
            .iter()
            .map(|&q| {
                let m = units.to_map(q + offset) - origin;
                [m.dot(u), m.dot(v)]
            })
            .collect();
        let hull = drop_straight(convex_hull(&flat), opts.straight);
        if hull.len() < 3 {
            continue;
        }
        let c = hull.iter().fold([0.0, 0.0], |a, q| [a[0] + q[0], a[1] + q[1]]);
        let c = [c[0] / hull.len() as f64, c[1] / hull.len() as f64];
        // Widen the outline; the plane itself passes through `origin`.
        let ring: Vec<DVec3> = hull
            .iter()
            .map(|q| {
                let (dx, dy) = (q[0] - c[0], q[1] - c[1]);
                let l = dx.hypot(dy).max(1e-9);
                let k = (l + opts.margin) / l;
                origin + u * (c[0] + dx * k) + v * (c[1] + dy * k)
            })
            .collect();
        let back: Vec<DVec3> = ring.iter().map(|&q| q - n * opts.depth).collect();
        let mut b = String::from("{\n");
        let side = |b: &mut String, p: [DVec3; 3], tex: &str| {
            for q in p {
                b.push_str(&format!("( {} {} {} ) ", f64_string(q.x), f64_string(q.y), f64_string(q.z)));
            }
            b.push_str(tex);
            b.push_str(" 0 0 0 0.5 0.5 0 0 0\n");
        };
        // Ring counter-clockwise about n: front (normal n): (h0, h2, h1).
        side(&mut b, [ring[0], ring[2], ring[1]], &opts.hint);
        side(&mut b, [back[0], back[1], back[2]], &opts.skip);
        for i in 0..ring.len() {
            let j = (i + 1) % ring.len();
            side(&mut b, [ring[i], ring[j], back[i]], &opts.skip);
        }
        b.push_str("}\n");
        out.push(b);
    }
    out
}

/// Add `brushes` to the end of the worldspawn entity of `map`.
///
/// # Errors
/// The map does not parse or has no worldspawn.
pub fn add_brushes(map: &str, brushes: &[String]) -> Result<String, HintError> {
    let parsed = parse_map(map).map_err(HintError::Map)?;
    let w = parsed
        .entities
        .iter()
        .position(|e| e.classname() == Some("worldspawn"))
        .ok_or(HintError::NoWorldspawn)?;
    // Find the closing brace of entity `w` (depth 1 -> 0), skipping comments and quotes.
    let bytes = map.as_bytes();
    let (mut i, mut depth, mut entity) = (0usize, 0i32, 0usize);
    let mut close = None;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += 1;
                }
            }
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    if entity == w {
                        close = Some(i);
                        break;
                    }
                    entity += 1;
                }
            }
            _ => {}
        }
        i += 1;
    }
    let close = close.ok_or(HintError::NoWorldspawn)?;
    let mut out = String::with_capacity(map.len() + brushes.iter().map(String::len).sum::<usize>());
    out.push_str(&map[..close]);
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out.push_str("// hint brushes at the volumetric thresholds (quarry maphints)\n");
    for b in brushes {
        out.push_str(b);
    }
    out.push_str(&map[close..]);
    Ok(out)
}

/// Drop the corners of a convex outline that lie within `tol` of the line through
/// their neighbours, the nearest first (ties: the first), until none does.
fn drop_straight(mut p: Vec<[f64; 2]>, tol: f64) -> Vec<[f64; 2]> {
    while p.len() > 3 {
        let n = p.len();
        let height = |i: usize| {
            let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
            let base = (c[0] - a[0]).hypot(c[1] - a[1]);
            let twice = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
            if base > 0.0 { twice / base } else { 0.0 }
        };
        let (i, h) = (0..n)
            .map(|i| (i, height(i)))
            .fold((0, f64::INFINITY), |best, x| if x.1 < best.1 { x } else { best });
        if h >= tol {
            break;
        }
        p.remove(i);
    }
    p
}

/// Convex hull (Andrew's monotone chain), counter-clockwise.
fn convex_hull(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut pts = p.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross =
        |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut lower: Vec<[f64; 2]> = Vec::new();
    for &q in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], q) <= 0.0 {
            lower.pop();
        }
        lower.push(q);
    }
    let mut upper: Vec<[f64; 2]> = Vec::new();
    for &q in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], q) <= 0.0 {
            upper.pop();
        }
        upper.push(q);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analyse::thresholds::Section;
    use crate::geom::Plane;

    #[test]
    fn units_come_from_the_header() {
        let text = "// Quarry level: 2 brushes (1 prisms detail, 1 hull structural), units: 1 file unit = 32 map units, origin 500000.25 4200000.5 120\n{\n}\n";
        assert_eq!(map_units(text), Some(MapUnits { origin: [500000.25, 4200000.5, 120.0], scale: 32.0 }));
        assert_eq!(map_units("{\n}\n"), None);
    }

    #[test]
    fn a_portal_becomes_a_hint_slab_in_worldspawn() {
        // A 4 x 4 square portal across x at x = 10, normal +x.
        let polygon = vec![
            DVec3::new(10.0, -2.0, -2.0),
            DVec3::new(10.0, 2.0, -2.0),
            DVec3::new(10.0, 2.0, 2.0),
            DVec3::new(10.0, -2.0, 2.0),
        ];
        let portal = Portal {
            junction: 1,
            segment: 0,
            section: Section { center: DVec3::new(10.0, 0.0, 0.0), normal: DVec3::X, polygon, area: 16.0 },
        };
        let units = MapUnits { origin: [0.0; 3], scale: 32.0 };
        let b = hint_brushes(&[portal], DVec3::ZERO, &units, &HintOptions::default());
        assert_eq!(b.len(), 1);
        let map = "// head\n{\n\"classname\" \"worldspawn\"\n}\n{\n\"classname\" \"light\"\n}\n";
        let out = add_brushes(map, &b).unwrap();
        let parsed = parse_map(&out).unwrap();
        let w = parsed.worldspawn().unwrap();
        assert_eq!(w.brushes.len(), 1);
        assert_eq!(parsed.entities.len(), 2);
        let sides = &w.brushes[0].sides;
        assert_eq!(sides.len(), 6);
        assert_eq!(sides.iter().filter(|s| s.texture == "common/hint").count(), 1);
        // The hint side lies on x = 320 map units with its normal out along +x; the
        // back at 312 facing -x; every plane faces out of the brush's centre.
        let hint = sides[0].plane().unwrap();
        assert!((hint.normal - DVec3::X).length() < 1e-9 && (hint.dist - 320.0).abs() < 1e-9, "{hint:?}");
        let back: Plane = sides[1].plane().unwrap();
        assert!((back.normal + DVec3::X).length() < 1e-9 && (back.dist + 312.0).abs() < 1e-9, "{back:?}");
        let centre = DVec3::new(316.0, 0.0, 0.0);
        for s in sides {
            let p = s.plane().unwrap();
            assert!(p.normal.dot(centre) < p.dist, "{s:?}");
        }
    }

    #[test]
    fn a_near_straight_corner_gives_the_same_brush() {
        // The square portal with a fifth corner on its top side, a hair out, exactly
        // on it, or a hair in: one brush, the same six sides every time.
        let brush = |bulge: f64| {
            let polygon = vec![
                DVec3::new(10.0, -2.0, -2.0),
                DVec3::new(10.0, 2.0, -2.0),
                DVec3::new(10.0, 2.0, 2.0),
                DVec3::new(10.0, 0.3, 2.0 + bulge),
                DVec3::new(10.0, -2.0, 2.0),
            ];
            let portal = Portal {
                junction: 1,
                segment: 0,
                section: Section {
                    center: DVec3::new(10.0, 0.0, 0.0),
                    normal: DVec3::X,
                    polygon,
                    area: 16.0,
                },
            };
            let units = MapUnits { origin: [0.0; 3], scale: 32.0 };
            hint_brushes(&[portal], DVec3::ZERO, &units, &HintOptions::default())
        };
        let exact = brush(0.0);
        assert_eq!(exact.len(), 1);
        assert_eq!(exact[0].lines().count(), 2 + 6, "{}", exact[0]);
        assert_eq!(brush(1e-9), exact);
        assert_eq!(brush(-1e-9), exact);
        // A real corner (a sixteenth of a metre, 2 map units) stays.
        assert_eq!(brush(1.0 / 16.0)[0].lines().count(), 2 + 7);
    }
}
