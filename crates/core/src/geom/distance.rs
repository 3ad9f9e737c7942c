//! Closest points and distances between points, segments and triangles (Ericson,
//! *Real-Time Collision Detection*, 5.1): used by the spatial queries and the
//! offset-overlap report.

use super::DVec3;

/// The point of triangle `a b c` closest to `p` (its corners, edges or inside).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // A degenerate (flat) triangle: the nearest of its edges.
        let best = |x: DVec3, y: DVec3| closest_point_on_segment(p, x, y);
        let cands = [best(a, b), best(b, c), best(c, a)];
        return cands
            .into_iter()
            .min_by(|x, y| x.distance_squared(p).total_cmp(&y.distance_squared(p)))
            .unwrap_or(a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

/// The point of segment `a b` closest to `p`.
pub fn closest_point_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
}

/// Squared distance between segments `p1 q1` and `p2 q2`.
pub fn segment_segment_distance_squared(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    const EPS: f64 = 1e-300;
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.length_squared();
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 0.0 { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    (p1 + d1 * s).distance_squared(p2 + d2 * t)
}

/// Whether segment `p q` crosses or touches triangle `a b c`.
pub fn segment_hits_triangle(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let n = (b - a).cross(c - a);
    let (dp, dq) = (n.dot(p - a), n.dot(q - a));
    if (dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0) || n.length_squared() == 0.0 {
        return false;
    }
    if dp == dq {
        // In the triangle's plane: coplanar contact shows up as an edge-edge distance of 0.
        return false;
    }
    let x = p + (q - p) * (dp / (dp - dq));
    let inside = |u: DVec3, v: DVec3| n.dot((v - u).cross(x - u)) >= 0.0;
    inside(a, b) && inside(b, c) && inside(c, a)
}

/// Distance between triangles `s` and `t` (0 when they touch or cross).
pub fn triangle_distance(s: &[DVec3; 3], t: &[DVec3; 3]) -> f64 {
    for i in 0..3 {
        let (p, q) = (s[i], s[(i + 1) % 3]);
        if segment_hits_triangle(p, q, t[0], t[1], t[2]) {
            return 0.0;
        }
        let (p, q) = (t[i], t[(i + 1) % 3]);
        if segment_hits_triangle(p, q, s[0], s[1], s[2]) {
            return 0.0;
        }
    }
    let mut best = f64::INFINITY;
    for i in 0..3 {
        best = best.min(closest_point_on_triangle(s[i], t[0], t[1], t[2]).distance_squared(s[i]));
        best = best.min(closest_point_on_triangle(t[i], s[0], s[1], s[2]).distance_squared(t[i]));
        for j in 0..3 {
            let d = segment_segment_distance_squared(s[i], s[(i + 1) % 3], t[j], t[(j + 1) % 3]);
            best = best.min(d);
        }
    }
    best.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [DVec3; 3] {
        [DVec3::ZERO, DVec3::X * 2.0, DVec3::Y * 2.0]
    }

    #[test]
    fn closest_points_on_a_triangle() {
        let [a, b, c] = tri();
        assert_eq!(closest_point_on_triangle(DVec3::new(0.5, 0.5, 3.0), a, b, c), DVec3::new(0.5, 0.5, 0.0));
        assert_eq!(closest_point_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c), a);
        assert_eq!(closest_point_on_triangle(DVec3::new(1.0, -4.0, 1.0), a, b, c), DVec3::new(1.0, 0.0, 0.0));
        let h = closest_point_on_triangle(DVec3::new(2.0, 2.0, 0.0), a, b, c);
        assert!((h - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn segment_distances() {
        let d = segment_segment_distance_squared(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 1.0, 3.0),
            DVec3::new(0.5, -1.0, 3.0),
        );
        assert!((d - 9.0).abs() < 1e-12);
        // Parallel segments, offset along their length.
        let d = segment_segment_distance_squared(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(3.0, 2.0, 0.0),
            DVec3::new(4.0, 2.0, 0.0),
        );
        assert!((d - 8.0).abs() < 1e-12, "{d}");
    }

    #[test]
    fn triangle_distances() {
        let s = tri();
        let up = s.map(|p| p + DVec3::Z * 0.75);
        assert!((triangle_distance(&s, &up) - 0.75).abs() < 1e-12);
        // One pierces the other: distance 0.
        let t = [DVec3::new(0.5, 0.5, -1.0), DVec3::new(0.5, 0.5, 1.0), DVec3::new(5.0, 5.0, 1.0)];
        assert_eq!(triangle_distance(&s, &t), 0.0);
        // Edge to edge, crossed at right angles.
        let t = [DVec3::new(3.0, -1.0, 1.0), DVec3::new(3.0, 1.0, 1.0), DVec3::new(4.0, 0.0, 5.0)];
        assert!((triangle_distance(&s, &t) - 2.0_f64.sqrt()).abs() < 1e-12);
    }
}
