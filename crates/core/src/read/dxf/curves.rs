//! Curves: ARC, CIRCLE, ELLIPSE, SPLINE and polyline bulges, as points no farther than
//! the chord tolerance ([`crate::read::ReadOptions::chord`]) from the curve (thesis 4.2:
//! "replaced with interpolated data derived from user defined granularity parameters").
//!
//! Arcs and bulges: the largest angular step whose sagitta `r (1 - cos(step / 2))` stays
//! within the tolerance. Ellipses: the same step on the major radius (the largest
//! curvature radius bounds the chord error). Splines (NURBS, any degree, rational or
//! not): each knot span is halved until the curve at its quarter points lies within the
//! tolerance of the chord; a spline with fit points only follows its fit points.
//! ARC and CIRCLE are in their OCS (group 210); ELLIPSE and SPLINE in world coordinates.

use std::f64::consts::TAU;

use super::entity::{Ctx, Geom, Parser};
use super::ocs::to_wcs;
use crate::geom::DVec3;
use crate::read::ReadError;

/// Most points one curve may become.
pub(super) const MAX_CURVE_POINTS: usize = 1 << 16;

/// Deepest halving of one spline knot span.
const MAX_DEPTH: u32 = 18;

/// Steps for an arc of radius `r` sweeping `sweep` radians, each within `tol` of it.
pub(super) fn arc_steps(r: f64, sweep: f64, tol: f64) -> usize {
    let r = r.abs();
    if !(r > 0.0 && tol > 0.0 && sweep.is_finite()) {
        return 1;
    }
    let step = if tol >= r { std::f64::consts::FRAC_PI_2 } else { 2.0 * (1.0 - tol / r).acos() };
    let n = (sweep.abs() / step.max(1e-9)).ceil();
    if n.is_finite() { (n as usize).clamp(1, MAX_CURVE_POINTS) } else { MAX_CURVE_POINTS }
}

/// Points of an arc around `c` (z = `c.z`) from angle `a0` over `sweep` radians
/// (counter-clockwise when positive): both ends included unless `closed` (a full
/// circle: the end is the start).
fn arc(c: DVec3, r: f64, a0: f64, sweep: f64, tol: f64, closed: bool) -> Vec<DVec3> {
    let n = arc_steps(r, sweep, tol);
    let last = if closed { n - 1 } else { n };
    (0..=last)
        .map(|k| {
            let a = a0 + sweep * k as f64 / n as f64;
            DVec3::new(c.x + r * a.cos(), c.y + r * a.sin(), c.z)
        })
        .collect()
}

/// The points strictly between `p0` and `p1` on the arc of bulge `b` (the tangent of a
/// quarter of its included angle, positive counter-clockwise), in the polyline's OCS;
/// z runs linearly from `p0.z` to `p1.z`.
fn bulge_between(p0: DVec3, p1: DVec3, b: f64, tol: f64) -> Vec<DVec3> {
    let d = (p1 - p0).truncate();
    let len = d.length();
    if !(b.is_finite() && b != 0.0 && len > 0.0) {
        return Vec::new();
    }
    let left = glam::DVec2::new(-d.y, d.x) / len;
    let mid = (p0.truncate() + p1.truncate()) * 0.5;
    let center = mid + left * (len * (1.0 - b * b) / (4.0 * b));
    let r = (p0.truncate() - center).length();
    let a0 = (p0.y - center.y).atan2(p0.x - center.x);
    let sweep = 4.0 * b.atan();
    let n = arc_steps(r, sweep, tol);
    (1..n)
        .map(|k| {
            let f = k as f64 / n as f64;
            let a = a0 + sweep * f;
            DVec3::new(center.x + r * a.cos(), center.y + r * a.sin(), p0.z + (p1.z - p0.z) * f)
        })
        .collect()
}

/// A polyline's vertices with the arcs of its bulges filled in (OCS in, OCS out);
/// `bulges[i]` belongs to the segment from vertex `i` to the next (the first, when
/// `closed`). The closing arc's points come last, before the (implied) first vertex.
pub(super) fn fill_bulges(pts: &[DVec3], bulges: &[f64], closed: bool, tol: f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(pts.len());
    for (i, &p) in pts.iter().enumerate() {
        out.push(p);
        let next = if i + 1 < pts.len() {
            Some(pts[i + 1])
        } else if closed && pts.len() > 2 {
            Some(pts[0])
        } else {
            None
        };
        if let (Some(q), Some(&b)) = (next, bulges.get(i))
            && out.len() < MAX_CURVE_POINTS * 4
        {
            out.extend(bulge_between(p, q, b, tol));
        }
    }
    out
}

/// A NURBS curve.
struct Nurbs {
    degree: usize,
    knots: Vec<f64>,
    /// Control points with their weights.
    ctrl: Vec<(DVec3, f64)>,
}

impl Nurbs {
    /// de Boor's algorithm in homogeneous coordinates.
    fn at(&self, t: f64) -> DVec3 {
        let p = self.degree;
        let n = self.ctrl.len();
        // The span k with knots[k] <= t < knots[k + 1], p <= k < n.
        let mut k = p;
        while k + 1 < n && self.knots[k + 1] <= t {
            k += 1;
        }
        let mut d: Vec<(DVec3, f64)> = (0..=p)
            .map(|j| {
                let (q, w) = self.ctrl[j + k - p];
                (q * w, w)
            })
            .collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = j + k - p;
                let den = self.knots[i + p + 1 - r] - self.knots[i];
                let a = if den > 0.0 { (t - self.knots[i]) / den } else { 0.0 };
                d[j] = (d[j - 1].0 * (1.0 - a) + d[j].0 * a, d[j - 1].1 * (1.0 - a) + d[j].1 * a);
            }
        }
        let (q, w) = d[p];
        if w != 0.0 { q / w } else { q }
    }

    /// Points within `tol` of the curve, ends included.
    fn sample(&self, tol: f64) -> Vec<DVec3> {
        let (p, n) = (self.degree, self.ctrl.len());
        let mut out = vec![self.at(self.knots[p])];
        for k in p..n {
            let (a, b) = (self.knots[k], self.knots[k + 1]);
            if b > a {
                self.span(a, b, out[out.len() - 1], self.at(b), tol, 0, &mut out);
            }
        }
        out
    }

    #[expect(clippy::too_many_arguments, reason = "one recursive step")]
    fn span(&self, a: f64, b: f64, pa: DVec3, pb: DVec3, tol: f64, depth: u32, out: &mut Vec<DVec3>) {
        let far = |t: f64| {
            let q = self.at(a + (b - a) * t);
            let ab = pb - pa;
            let l2 = ab.length_squared();
            let s = if l2 > 0.0 { ((q - pa).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
            (q - (pa + ab * s)).length() > tol
        };
        if depth < MAX_DEPTH && out.len() < MAX_CURVE_POINTS && (far(0.25) || far(0.5) || far(0.75)) {
            let m = 0.5 * (a + b);
            let pm = self.at(m);
            self.span(a, m, pa, pm, tol, depth + 1, out);
            self.span(m, b, pm, pb, tol, depth + 1, out);
        } else {
            out.push(pb);
        }
    }
}

impl<'a> Parser<'a> {
    /// ARC or CIRCLE (`full`): points, or `None` without a chord tolerance.
    pub(super) fn arc_or_circle(
        &mut self,
        ctx: &Ctx<'a>,
        pos: usize,
        full: bool,
    ) -> Result<Geom<'a>, ReadError> {
        let Some(tol) = self.chord else {
            return Ok(Geom::Curve { pts: None });
        };
        let (mut c, mut r, mut a0, mut a1) = (DVec3::ZERO, 0.0, 0.0, 360.0);
        for t in &self.buf {
            match t.code {
                10 => c.x = self.coord(t, ctx)?,
                20 => c.y = self.coord(t, ctx)?,
                30 => c.z = self.coord(t, ctx)?,
                40 => r = self.coord(t, ctx)?,
                50 => a0 = self.coord(t, ctx)?,
                51 => a1 = self.coord(t, ctx)?,
                _ => {}
            }
        }
        let ocs = self.extrusion(ctx, pos)?;
        let (start, sweep) = if full {
            (0.0, TAU)
        } else {
            let mut s = (a1 - a0).rem_euclid(360.0);
            if s == 0.0 {
                s = 360.0;
            }
            (a0.to_radians(), s.to_radians())
        };
        let mut pts = arc(c, r, start, sweep, tol, full);
        if let Some(m) = &ocs {
            for p in &mut pts {
                *p = to_wcs(m, *p);
            }
        }
        Ok(Geom::Curve { pts: Some(pts) })
    }

    /// ELLIPSE (world coordinates): points, or `None` without a chord tolerance.
    pub(super) fn ellipse(&mut self, ctx: &Ctx<'a>) -> Result<Geom<'a>, ReadError> {
        let Some(tol) = self.chord else {
            return Ok(Geom::Curve { pts: None });
        };
        let (mut c, mut major, mut n) = (DVec3::ZERO, DVec3::X, DVec3::Z);
        let (mut ratio, mut t0, mut t1) = (1.0, 0.0, TAU);
        for t in &self.buf {
            match t.code {
                10 => c.x = self.coord(t, ctx)?,
                20 => c.y = self.coord(t, ctx)?,
                30 => c.z = self.coord(t, ctx)?,
                11 => major.x = self.coord(t, ctx)?,
                21 => major.y = self.coord(t, ctx)?,
                31 => major.z = self.coord(t, ctx)?,
                210 => n.x = self.coord(t, ctx)?,
                220 => n.y = self.coord(t, ctx)?,
                230 => n.z = self.coord(t, ctx)?,
                40 => ratio = self.coord(t, ctx)?,
                41 => t0 = self.coord(t, ctx)?,
                42 => t1 = self.coord(t, ctx)?,
                _ => {}
            }
        }
        let minor = n.cross(major).normalize_or_zero() * (ratio * major.length());
        let mut sweep = (t1 - t0).rem_euclid(TAU);
        if sweep == 0.0 {
            sweep = TAU;
        }
        let full = (sweep - TAU).abs() < 1e-12;
        let steps = arc_steps(major.length(), sweep, tol);
        let last = if full { steps - 1 } else { steps };
        let pts = (0..=last)
            .map(|k| {
                let a = t0 + sweep * k as f64 / steps as f64;
                c + major * a.cos() + minor * a.sin()
            })
            .collect();
        Ok(Geom::Curve { pts: Some(pts) })
    }

    /// SPLINE (world coordinates): points, or `None` without a chord tolerance.
    pub(super) fn spline(&mut self, ctx: &Ctx<'a>, pos: usize) -> Result<Geom<'a>, ReadError> {
        let Some(tol) = self.chord else {
            return Ok(Geom::Curve { pts: None });
        };
        let mut degree = 3i64;
        let mut flags = 0i64;
        let mut knots = Vec::new();
        let mut weights = Vec::new();
        let mut ctrl: Vec<DVec3> = Vec::new();
        let mut fit: Vec<DVec3> = Vec::new();
        for t in &self.buf {
            match t.code {
                70 => flags = self.int(t, ctx)?,
                71 => degree = self.int(t, ctx)?,
                40 => knots.push(self.coord(t, ctx)?),
                41 => weights.push(self.coord(t, ctx)?),
                10 => ctrl.push(DVec3::new(self.coord(t, ctx)?, 0.0, 0.0)),
                20 => {
                    if let Some(p) = ctrl.last_mut() {
                        p.y = self.coord(t, ctx)?;
                    }
                }
                30 => {
                    if let Some(p) = ctrl.last_mut() {
                        p.z = self.coord(t, ctx)?;
                    }
                }
                11 => fit.push(DVec3::new(self.coord(t, ctx)?, 0.0, 0.0)),
                21 => {
                    if let Some(p) = fit.last_mut() {
                        p.y = self.coord(t, ctx)?;
                    }
                }
                31 => {
                    if let Some(p) = fit.last_mut() {
                        p.z = self.coord(t, ctx)?;
                    }
                }
                _ => {}
            }
        }
        let p = usize::try_from(degree).unwrap_or(0);
        let weights_ok =
            weights.is_empty() || (weights.len() == ctrl.len() && weights.iter().all(|&w| w > 0.0));
        let knots_ok = knots.len() == ctrl.len() + p + 1 && knots.windows(2).all(|w| w[0] <= w[1]);
        if (1..=11).contains(&p) && ctrl.len() > p && weights_ok && knots_ok && knots[p] < knots[ctrl.len()] {
            let w = |i: usize| if weights.is_empty() { 1.0 } else { weights[i] };
            let curve =
                Nurbs { degree: p, knots, ctrl: ctrl.iter().enumerate().map(|(i, &q)| (q, w(i))).collect() };
            let mut pts = curve.sample(tol);
            if flags & 1 != 0 && pts.len() > 2 && pts.first() == pts.last() {
                pts.pop();
            }
            return Ok(Geom::Curve { pts: Some(pts) });
        }
        if fit.len() >= 2 {
            return Ok(Geom::Curve { pts: Some(fit) });
        }
        let label = ctx.label();
        let (nk, nc) = (knots.len(), ctrl.len());
        self.notes.add("spline", || {
            (
                Some(pos),
                Some(label),
                format!(
                    "SPLINE of degree {degree} with {nc} control points, {nk} knots and no fit points \
                     does not define a curve: skipped"
                ),
            )
        });
        Ok(Geom::Skip)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests {
    use super::*;

    #[test]
    fn arc_points_stay_within_the_chord_tolerance() {
        for (r, tol) in [(10.0, 0.01), (1000.0, 0.5), (1.0, 2.0)] {
            let pts = arc(DVec3::ZERO, r, 0.0, TAU, tol, true);
            for w in pts.windows(2) {
                let mid = (w[0] + w[1]) * 0.5;
                assert!(r - mid.length() <= tol * (1.0 + 1e-9), "r {r} tol {tol}");
            }
            assert!(pts.iter().all(|p| (p.length() - r).abs() < 1e-9));
        }
        assert_eq!(arc(DVec3::ZERO, 10.0, 0.0, TAU, 10.0 * (1.0 - (TAU / 8.0).cos()), true).len(), 4);
    }

    #[test]
    fn a_half_circle_bulge_goes_through_the_far_point() {
        // Bulge 1: a half circle from (0,0) to (2,0), counter-clockwise: below the chord.
        let pts =
            fill_bulges(&[DVec3::new(0.0, 0.0, 5.0), DVec3::new(2.0, 0.0, 5.0)], &[1.0, 0.0], false, 1e-3);
        assert!(pts.len() > 10);
        assert!(
            pts.iter().all(|p| ((p.truncate() - glam::DVec2::new(1.0, 0.0)).length() - 1.0).abs() < 1e-9)
        );
        assert!(pts.iter().any(|p| (p.y + 1.0).abs() < 1e-3), "the arc passes (1, -1)");
        assert!(pts.iter().all(|p| p.z == 5.0));
        // Negative bulge: clockwise, above.
        let pts = fill_bulges(&[DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0)], &[-1.0], false, 1e-3);
        assert!(pts.iter().all(|p| p.y >= -1e-12));
    }

    #[test]
    fn a_quadratic_rational_spline_is_a_circle_arc() {
        // A quarter circle of radius 1 as a rational quadratic NURBS.
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let c = Nurbs {
            degree: 2,
            knots: vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            ctrl: vec![(DVec3::X, 1.0), (DVec3::new(1.0, 1.0, 0.0), w), (DVec3::Y, 1.0)],
        };
        let pts = c.sample(1e-4);
        assert_eq!(pts[0], DVec3::X);
        assert!((pts[pts.len() - 1] - DVec3::Y).length() < 1e-12);
        assert!(pts.iter().all(|p| (p.length() - 1.0).abs() < 1e-12));
        for w in pts.windows(2) {
            assert!(1.0 - ((w[0] + w[1]) * 0.5).length() <= 1e-4);
        }
    }
}
