//! Object coordinate systems: AutoCAD's arbitrary axis algorithm.

use crate::geom::DVec3;

/// The OCS axes (columns x, y, z) of extrusion direction `n` by AutoCAD's arbitrary
/// axis algorithm; `None` for a zero or non-finite direction.
pub(super) fn ocs_axes(n: DVec3) -> Option<[[f64; 3]; 3]> {
    let len = n.length();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let n = n / len;
    let ax =
        if n.x.abs() < 1.0 / 64.0 && n.y.abs() < 1.0 / 64.0 { DVec3::Y.cross(n) } else { DVec3::Z.cross(n) };
    let ax = ax.normalize();
    let ay = n.cross(ax).normalize();
    Some([ax.to_array(), ay.to_array(), n.to_array()])
}

/// OCS point -> WCS with axes from [`ocs_axes`].
pub(super) fn to_wcs(m: &[[f64; 3]; 3], p: DVec3) -> DVec3 {
    DVec3::from(m[0]) * p.x + DVec3::from(m[1]) * p.y + DVec3::from(m[2]) * p.z
}
