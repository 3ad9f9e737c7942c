//! Registration (thesis 2.1.2 and 4.2): the transform that places one data set, in its
//! own coordinates, into the global frame the others share.
//!
//! Two ways to give it ([`Registration`]):
//! - the thesis's **4-point frame**: the local coordinates of the global origin and of
//!   the ends of the global X, Y and Z unit segments. Any invertible affine map follows
//!   from them, so skewed, non-uniformly scaled, rotated (and mirrored) data are placed
//!   exactly; 2D data (local z = 0) land on the plane the frame makes of local z = 0.
//! - **reference point pairs** (the same point in local and in global coordinates):
//!   three or more give the best rotation, uniform scale and translation (Horn's
//!   quaternion rotation, Umeyama's scale: least squares); four or more that are not
//!   coplanar give the full affine map by least squares (the thesis's "full relation").
//!   The residual of every pair is reported.
//!
//! [`apply`] transforms a survey's vertices and, when the map mirrors, reverses its
//! triangles so their normals keep their side.

mod linalg;

use crate::geom::DVec3;
use crate::survey::Survey;
use glam::{DAffine3, DMat3, DQuat};
use serde::{Deserialize, Serialize};

/// The thesis's frame: local coordinates of the global origin and of the ends of the
/// global X, Y and Z unit segments.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Local coordinates of the global origin.
    pub origin: [f64; 3],
    /// Local coordinates of the global point (1, 0, 0).
    pub x: [f64; 3],
    /// Local coordinates of the global point (0, 1, 0).
    pub y: [f64; 3],
    /// Local coordinates of the global point (0, 0, 1).
    pub z: [f64; 3],
}

/// One reference point in both frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pair {
    /// In the data set's own coordinates.
    pub local: [f64; 3],
    /// In the global frame.
    pub global: [f64; 3],
}

/// Which transform reference pairs determine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Affine with four or more non-coplanar pairs, else similarity.
    #[default]
    Auto,
    /// Rotation, uniform scale and translation (axes assumed perpendicular): 3+ pairs.
    Similarity,
    /// Any affine map (skew, non-uniform scale): 4+ non-coplanar pairs.
    Affine,
}

/// How one data set is placed into the global frame (serialised as
/// `{"frame": {...}}` or `{"pairs": {"pairs": [...], "model": "auto"}}`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Registration {
    /// The 4-point frame.
    Frame(Frame),
    /// Reference point pairs.
    Pairs {
        /// The pairs.
        pairs: Vec<Pair>,
        /// Which transform they determine.
        #[serde(default)]
        model: Model,
    },
}

/// What a registration resolved to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// From a 4-point frame.
    Frame,
    /// Rotation, uniform scale, translation.
    Similarity,
    /// Full affine.
    Affine,
}

/// A registration's transform and how well it fits.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// Local -> global.
    pub transform: DAffine3,
    /// What was fitted.
    pub kind: Kind,
    /// Distance between each pair's mapped local point and its global point (empty for a frame).
    pub residuals: Vec<f64>,
}

impl Fit {
    /// Root mean square of the residuals (0 without pairs).
    pub fn rms(&self) -> f64 {
        if self.residuals.is_empty() {
            0.0
        } else {
            (self.residuals.iter().map(|r| r * r).sum::<f64>() / self.residuals.len() as f64).sqrt()
        }
    }

    /// Largest residual (0 without pairs).
    pub fn max(&self) -> f64 {
        self.residuals.iter().copied().fold(0.0, f64::max)
    }
}

/// A registration that determines no transform.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct RegisterError {
    /// What is wrong and what to give instead.
    pub message: String,
}

fn error(message: impl Into<String>) -> RegisterError {
    RegisterError { message: message.into() }
}

/// Relative size under which an eigenvalue of a point spread counts as zero.
const FLAT: f64 = 1e-12;

fn finite(p: &[f64; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// The transform of a 4-point frame: local `p` -> `M^-1 (p - origin)`, where the
/// columns of `M` run from the origin to the X, Y and Z ends.
///
/// # Errors
/// When a coordinate is not finite, or the ends and the origin lie in one plane.
pub fn frame(f: &Frame) -> Result<DAffine3, RegisterError> {
    if ![f.origin, f.x, f.y, f.z].iter().all(finite) {
        return Err(error("the frame has a coordinate that is not a finite number"));
    }
    let o = DVec3::from(f.origin);
    let m = DMat3::from_cols(DVec3::from(f.x) - o, DVec3::from(f.y) - o, DVec3::from(f.z) - o);
    let size = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
    let det = m.determinant();
    if size.is_nan() || size <= 0.0 || det.abs() <= FLAT.sqrt() * size {
        return Err(error(
            "the frame's origin and its X, Y and Z unit-segment ends lie in one plane (or two \
             coincide): they do not make a 3D frame; for 2D data give a Z end off the data's plane",
        ));
    }
    let inv = m.inverse();
    Ok(DAffine3::from_mat3_translation(inv, -(inv * o)))
}

/// Means of the local and global points and the spread of the local points.
fn centred(pairs: &[Pair]) -> (DVec3, DVec3, Vec<DVec3>, Vec<DVec3>) {
    let n = pairs.len() as f64;
    let ml = pairs.iter().map(|p| DVec3::from(p.local)).sum::<DVec3>() / n;
    let mg = pairs.iter().map(|p| DVec3::from(p.global)).sum::<DVec3>() / n;
    let l = pairs.iter().map(|p| DVec3::from(p.local) - ml).collect();
    let g = pairs.iter().map(|p| DVec3::from(p.global) - mg).collect();
    (ml, mg, l, g)
}

/// Eigenvalues (descending) of the covariance of `pts`.
fn spread(pts: &[DVec3]) -> [f64; 3] {
    let mut c = [[0.0; 3]; 3];
    for p in pts {
        let a = p.to_array();
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] += a[i] * a[j];
            }
        }
    }
    linalg::symmetric_eigen(c).0
}

fn check_pairs(pairs: &[Pair], need: usize, what: &str) -> Result<(), RegisterError> {
    if pairs.len() < need {
        return Err(error(format!("{} reference pair(s): {what} needs at least {need}", pairs.len())));
    }
    if let Some(i) = pairs.iter().position(|p| !finite(&p.local) || !finite(&p.global)) {
        return Err(error(format!("reference pair {} has a coordinate that is not a finite number", i + 1)));
    }
    Ok(())
}

/// Best rotation, uniform scale and translation from local to global (least squares):
/// Horn's quaternion for the rotation, Umeyama's scale.
///
/// # Errors
/// Fewer than 3 pairs, or local points on one line (the rotation about it is free).
pub fn similarity(pairs: &[Pair]) -> Result<DAffine3, RegisterError> {
    check_pairs(pairs, 3, "a rotation, scale and translation")?;
    let (ml, mg, l, g) = centred(pairs);
    let ev = spread(&l);
    if ev[0].is_nan() || ev[0] <= 0.0 || ev[1] <= FLAT * ev[0] {
        return Err(error(
            "the local reference points lie on one line: they do not fix the rotation about it; \
             give a point off that line",
        ));
    }
    // S[a][b] = sum of local_a * global_b.
    let mut s = [[0.0; 3]; 3];
    for (x, y) in l.iter().zip(&g) {
        let (x, y) = (x.to_array(), y.to_array());
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] += x[a] * y[b];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let n = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let (_, vecs) = linalg::symmetric_eigen(n);
    let q = DQuat::from_xyzw(vecs[1][0], vecs[2][0], vecs[3][0], vecs[0][0]).normalize();
    let r = DMat3::from_quat(q);
    let num: f64 = l.iter().zip(&g).map(|(x, y)| y.dot(r * *x)).sum();
    let den: f64 = l.iter().map(|x| x.length_squared()).sum();
    let scale = num / den;
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(error(
            "the reference pairs give no positive scale: check that they pair the same points",
        ));
    }
    let m = r * scale;
    Ok(DAffine3::from_mat3_translation(m, mg - m * ml))
}

/// Least-squares affine map from local to global.
///
/// # Errors
/// Fewer than 4 pairs, or local points in one plane (the map across it is free).
pub fn affine(pairs: &[Pair]) -> Result<DAffine3, RegisterError> {
    check_pairs(pairs, 4, "a full affine relation")?;
    let (ml, mg, l, g) = centred(pairs);
    let ev = spread(&l);
    if ev[0].is_nan() || ev[0] <= 0.0 || ev[2] <= FLAT * ev[0] {
        return Err(error(
            "the local reference points lie in one plane: a full affine relation needs four \
             non-coplanar pairs (or use the similarity model, which needs three)",
        ));
    }
    let mut c = DMat3::ZERO;
    let mut yx = DMat3::ZERO;
    for (x, y) in l.iter().zip(&g) {
        c += outer(*x, *x);
        yx += outer(*y, *x);
    }
    let b = yx * c.inverse();
    Ok(DAffine3::from_mat3_translation(b, mg - b * ml))
}

/// `a b^T`.
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Whether the local points of `pairs` are spread in all three directions.
fn solid(pairs: &[Pair]) -> bool {
    let (_, _, l, _) = centred(pairs);
    let ev = spread(&l);
    ev[0] > 0.0 && ev[2] > FLAT * ev[0]
}

/// The transform a registration gives, with the residuals of its pairs.
///
/// # Errors
/// [`RegisterError`] saying what the frame or the pairs lack.
pub fn fit(reg: &Registration) -> Result<Fit, RegisterError> {
    match reg {
        Registration::Frame(f) => Ok(Fit { transform: frame(f)?, kind: Kind::Frame, residuals: Vec::new() }),
        Registration::Pairs { pairs, model } => {
            let kind = match model {
                Model::Similarity => Kind::Similarity,
                Model::Affine => Kind::Affine,
                Model::Auto if pairs.len() >= 4 && solid(pairs) => Kind::Affine,
                Model::Auto => Kind::Similarity,
            };
            let transform = if kind == Kind::Affine { affine(pairs)? } else { similarity(pairs)? };
            let residuals = pairs
                .iter()
                .map(|p| (transform.transform_point3(DVec3::from(p.local)) - DVec3::from(p.global)).length())
                .collect();
            Ok(Fit { transform, kind, residuals })
        }
    }
}

/// Places a survey into the global frame: every vertex through `t`, and the triangles
/// reversed when `t` mirrors (so their normals keep their side).
pub fn apply(survey: &mut Survey, t: &DAffine3) {
    for v in &mut survey.vertices {
        *v = t.transform_point3(*v);
    }
    if t.matrix3.determinant() < 0.0 {
        for tri in &mut survey.triangles {
            tri.swap(1, 2);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap what they built
mod tests;
