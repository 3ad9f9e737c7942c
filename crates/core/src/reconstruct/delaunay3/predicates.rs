//! Exact geometric predicates behind a semi-static floating-point filter, and the
//! symbolic perturbation that makes every degenerate case decide.
//!
//! The filters evaluate the determinants in a fixed order whose rounding error is
//! bounded by a constant times the largest coordinate differences (the bounds CGAL's
//! static filters use, derived by Meyer and Pion's FPG for this evaluation order).
//! When the filter cannot decide, the `robust` crate's adaptive exact arithmetic
//! (Shewchuk's predicates) does.
//!
//! The perturbation is Devillers and Teillaud's ("Perturbations for Delaunay and
//! weighted Delaunay 3D triangulations", 2011): points on a common sphere are told
//! apart by their global index, so the triangulation of any input is unique.

use robust::Coord3D;

/// A point.
pub type P = [f64; 3];

#[inline]
fn coord(p: &P) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// max without NaN handling (one `maxsd`; inputs are finite).
#[inline(always)]
fn mx(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// min without NaN handling.
#[inline(always)]
fn mn(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

#[inline]
fn sign(x: f64) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// Sign of det[q - p, r - p, s - p]: positive when `s` lies on the side of the
/// triangle p, q, r from which p, q, r appear counter-clockwise. Exact.
#[inline(always)]
pub fn orient(p: &P, q: &P, r: &P, s: &P) -> i32 {
    let pqx = q[0] - p[0];
    let pqy = q[1] - p[1];
    let pqz = q[2] - p[2];
    let prx = r[0] - p[0];
    let pry = r[1] - p[1];
    let prz = r[2] - p[2];
    let psx = s[0] - p[0];
    let psy = s[1] - p[1];
    let psz = s[2] - p[2];
    let maxx = mx(mx(pqx.abs(), prx.abs()), psx.abs());
    let maxy = mx(mx(pqy.abs(), pry.abs()), psy.abs());
    let maxz = mx(mx(pqz.abs(), prz.abs()), psz.abs());
    let m01 = pqx * pry - prx * pqy;
    let m02 = pqx * psy - psx * pqy;
    let m12 = prx * psy - psx * pry;
    let det = m01 * psz - m02 * prz + m12 * pqz;
    let eps = 5.110_712_782_997_33e-15 * maxx * maxy * maxz;
    let lo = mn(mn(maxx, maxy), maxz);
    let hi = mx(mx(maxx, maxy), maxz);
    if lo < 1e-97 {
        if lo == 0.0 {
            return 0;
        }
    } else if hi < 1e102 {
        if det > eps {
            return 1;
        }
        if det < -eps {
            return -1;
        }
    }
    orient_exact(p, q, r, s)
}

/// [`orient`] without the filter.
#[cold]
fn orient_exact(p: &P, q: &P, r: &P, s: &P) -> i32 {
    // robust's orient3d(a, b, c, d) is det[a - d, b - d, c - d] = -det[b - a, c - a, d - a].
    sign(robust::orient3d(coord(p), coord(r), coord(q), coord(s)))
}

/// `p - t` and its squared length (a row of the in-sphere determinant).
#[inline(always)]
fn lifted(p: &P, t: &P) -> (f64, f64, f64, f64) {
    let (x, y, z) = (p[0] - t[0], p[1] - t[1], p[2] - t[2]);
    (x, y, z, x * x + y * y + z * z)
}

/// Positive when `t` lies inside the sphere through p, q, r, s (which must be
/// positively oriented, [`orient`] > 0), negative outside, zero on it. Exact.
#[inline]
pub fn insphere(p: &P, q: &P, r: &P, s: &P, t: &P) -> i32 {
    let (ptx, pty, ptz, pt2) = lifted(p, t);
    let (qtx, qty, qtz, qt2) = lifted(q, t);
    let (rtx, rty, rtz, rt2) = lifted(r, t);
    let (stx, sty, stz, st2) = lifted(s, t);
    let maxx = mx(mx(ptx.abs(), qtx.abs()), mx(rtx.abs(), stx.abs()));
    let maxy = mx(mx(pty.abs(), qty.abs()), mx(rty.abs(), sty.abs()));
    let maxz = mx(mx(ptz.abs(), qtz.abs()), mx(rtz.abs(), stz.abs()));
    // Rows pt, rt, qt, st (q and r swapped: positive inside for a positive tet).
    let (a00, a01, a02, a03) = (ptx, pty, ptz, pt2);
    let (a10, a11, a12, a13) = (rtx, rty, rtz, rt2);
    let (a20, a21, a22, a23) = (qtx, qty, qtz, qt2);
    let (a30, a31, a32, a33) = (stx, sty, stz, st2);
    let m01 = a10 * a01 - a00 * a11;
    let m02 = a20 * a01 - a00 * a21;
    let m03 = a30 * a01 - a00 * a31;
    let m12 = a20 * a11 - a10 * a21;
    let m13 = a30 * a11 - a10 * a31;
    let m23 = a30 * a21 - a20 * a31;
    let m012 = m12 * a02 - m02 * a12 + m01 * a22;
    let m013 = m13 * a02 - m03 * a12 + m01 * a32;
    let m023 = m23 * a02 - m03 * a22 + m02 * a32;
    let m123 = m23 * a12 - m13 * a22 + m12 * a32;
    let det = m123 * a03 - m023 * a13 + m013 * a23 - m012 * a33;
    let lo = mn(mn(maxx, maxy), maxz);
    let hi = mx(mx(maxx, maxy), maxz);
    if lo < 1e-58 {
        if lo == 0.0 {
            return 0;
        }
    } else if hi < 1e61 {
        let eps = 1.246_613_653_102_729_8e-13 * maxx * maxy * maxz * (hi * hi);
        if det > eps {
            return 1;
        }
        if det < -eps {
            return -1;
        }
    }
    insphere_exact(p, q, r, s, t)
}

#[cold]
fn insphere_exact(p: &P, q: &P, r: &P, s: &P, t: &P) -> i32 {
    // robust's insphere is positive inside for orient3d(a, b, c, d) > 0 in its
    // convention, which is ours with two points swapped.
    sign(robust::insphere(coord(p), coord(r), coord(q), coord(s), coord(t)))
}

/// [`insphere`] with the perturbation: never zero. `ids` are the global indices of
/// p, q, r, s, t (the perturbation order), all different.
pub fn insphere_sos(pts: [&P; 5], ids: [u32; 5]) -> i32 {
    let [p, q, r, s, t] = pts;
    let o = insphere(p, q, r, s, t);
    if o != 0 {
        return o;
    }
    insphere_perturbed(pts, ids)
}

#[cold]
fn insphere_perturbed(pts: [&P; 5], ids: [u32; 5]) -> i32 {
    let [p0, p1, p2, p3, p] = pts;
    // Most perturbed (largest index) first.
    let mut order = [0usize, 1, 2, 3, 4];
    order.sort_unstable_by(|&a, &b| ids[b].cmp(&ids[a]));
    for &k in &order {
        let o = match k {
            4 => return -1, // the query itself: outside (p0..p3 are a proper tetrahedron)
            3 => orient(p0, p1, p2, p),
            2 => orient(p0, p1, p, p3),
            1 => orient(p0, p, p2, p3),
            _ => orient(p, p1, p2, p3),
        };
        if o != 0 {
            return o;
        }
    }
    debug_assert!(false, "perturbed insphere undecided");
    -1
}

/// Whether `p`, lying in the plane of triangle a, b, c (exactly), is inside its
/// circumcircle, with the perturbation (never undecided). `ids` are the global
/// indices of a, b, c, p.
pub fn in_circle_coplanar_sos(a: &P, b: &P, c: &P, p: &P, ids: [u32; 4]) -> bool {
    // A point off the plane: any sphere through a, b, c meets the plane in their
    // circumcircle, so the sphere through a, b, c, apex decides for points in the
    // plane. The apex steps from a along a coordinate axis (the normal's largest
    // component first), far enough to leave the plane whatever the rounding; a, b, c
    // are not collinear, so some axis leaves it, and the exact orientation says which.
    let n = cross(sub(b, a), sub(c, a));
    let scale = 1.0 + mx(mx(a[0].abs(), a[1].abs()), a[2].abs());
    let mut axes = [0usize, 1, 2];
    axes.sort_unstable_by(|&x, &y| n[y].abs().total_cmp(&n[x].abs()));
    let mut found = None;
    for k in axes {
        let mut apex = *a;
        apex[k] += scale;
        let side = orient(a, b, c, &apex);
        if side != 0 {
            found = Some((apex, side));
            break;
        }
    }
    let Some((apex, side)) = found else {
        debug_assert!(false, "in_circle_coplanar_sos on collinear points {a:?} {b:?} {c:?} n {n:?}");
        return false;
    };
    // (a, b, c, apex) or (a, c, b, apex) is positive: insphere is then > 0 inside.
    let s = if side > 0 { insphere(a, b, c, &apex, p) } else { insphere(a, c, b, &apex, p) };
    if s != 0 {
        return s > 0;
    }
    // Orientation within the plane, seen from the apex's side.
    let local = side;
    let co = |x: &P, y: &P, z: &P| orient(x, y, z, &apex);
    let mut order = [0usize, 1, 2, 3];
    order.sort_unstable_by(|&x, &y| ids[y].cmp(&ids[x]));
    for &k in &order[..3] {
        let o = match k {
            3 => return false,
            2 => co(a, b, p),
            1 => co(a, p, c),
            _ => co(p, b, c),
        };
        if o != 0 {
            return o * local > 0;
        }
    }
    // Only the query's own term is left: outside.
    false
}

#[inline]
fn sub(a: &P, b: &P) -> P {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn cross(a: P, b: P) -> P {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Whether three points lie on one line (exact).
pub fn collinear(a: &P, b: &P, c: &P) -> bool {
    let o2 = |i: usize, j: usize| {
        robust::orient2d(
            robust::Coord { x: a[i], y: a[j] },
            robust::Coord { x: b[i], y: b[j] },
            robust::Coord { x: c[i], y: c[j] },
        )
    };
    o2(0, 1) == 0.0 && o2(1, 2) == 0.0 && o2(2, 0) == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_and_sphere_signs() {
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let y = [0.0, 1.0, 0.0];
        let z = [0.0, 0.0, 1.0];
        assert_eq!(orient(&o, &x, &y, &z), 1);
        assert_eq!(orient(&o, &y, &x, &z), -1);
        assert_eq!(orient(&o, &x, &y, &[3.0, 4.0, 0.0]), 0);
        assert_eq!(insphere(&o, &x, &y, &z, &[0.3, 0.3, 0.3]), 1);
        assert_eq!(insphere(&o, &x, &y, &z, &[2.0, 2.0, 2.0]), -1);
        assert_eq!(insphere(&o, &x, &y, &z, &[1.0, 1.0, 1.0]), 0);
        // The filter's answer agrees with exact arithmetic near degeneracy.
        let e = [1.0, 1.0, 1.0 + 1e-15];
        assert_eq!(
            insphere(&o, &x, &y, &z, &e),
            sign(robust::insphere(coord(&o), coord(&y), coord(&x), coord(&z), coord(&e)))
        );
        // Large coordinates (UTM): the filter passes the case to exact arithmetic.
        let b = [478_000.0, 6_771_700.0, 250.0];
        let shift = |p: &P| [p[0] + b[0], p[1] + b[1], p[2] + b[2]];
        assert_eq!(orient(&shift(&o), &shift(&x), &shift(&y), &shift(&[0.5, 0.5, 0.0])), 0);
    }

    #[test]
    fn perturbation_decides_cospherical_points() {
        // Five corners of a cube lie on one sphere.
        let c = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]];
        assert_eq!(insphere(&c[0], &c[1], &c[2], &c[3], &c[4]), 0);
        let s = insphere_sos([&c[0], &c[1], &c[2], &c[3], &c[4]], [0, 1, 2, 3, 4]);
        assert_eq!(s, -1, "the largest index is perturbed outward");
        let s = insphere_sos([&c[0], &c[1], &c[2], &c[3], &c[4]], [4, 1, 2, 3, 0]);
        assert_ne!(s, 0);
        // Coplanar circle test: the unit square's corners are cocircular.
        let (a, b, cc, d) = ([0.0, 0.0, 5.0], [1.0, 0.0, 5.0], [1.0, 1.0, 5.0], [0.0, 1.0, 5.0]);
        assert!(in_circle_coplanar_sos(&a, &b, &cc, &[0.5, 0.5, 5.0], [0, 1, 2, 3]));
        assert!(!in_circle_coplanar_sos(&a, &b, &cc, &[3.0, 0.5, 5.0], [0, 1, 2, 3]));
        assert!(!in_circle_coplanar_sos(&a, &b, &cc, &d, [0, 1, 2, 3]));
        // Either winding of the triangle gives the same answer; a point on the line
        // of an edge beyond it is outside.
        assert!(in_circle_coplanar_sos(&a, &cc, &b, &[0.5, 0.5, 5.0], [0, 1, 2, 3]));
        assert!(!in_circle_coplanar_sos(&a, &cc, &b, &[3.0, 0.5, 5.0], [0, 1, 2, 3]));
        let (e, f, g) = ([2.0, 0.0, 2.0], [4.5, 4.5, 2.001], [2.0, 1.0, 2.0]);
        for (x, y, z) in [(e, f, g), (f, g, e), (e, g, f)] {
            assert!(!in_circle_coplanar_sos(&x, &y, &z, &[2.0, 4.0, 2.0], [0, 1, 2, 3]));
        }
        assert!(collinear(&a, &b, &[7.0, 0.0, 5.0]));
        assert!(!collinear(&a, &b, &cc));
    }
}
