//! q3map2's leak point file (`.lin`): the leak's path, one `x y z` point a line with
//! six decimals (`%f %f %f`), from the outside to the entity that leaked. Radiant
//! draws it when the file sits beside the `.map` under the same name.

use crate::geom::DVec3;
use std::fmt::Write as _;

/// The `.lin` text of a path (map units).
///
/// # Examples
/// ```
/// use quarry_core::DVec3;
/// let lin = quarry_core::write::lin::write_lin(&[DVec3::new(1.0, -2.5, 3.0), DVec3::ZERO]);
/// assert_eq!(lin, b"1.000000 -2.500000 3.000000\n0.000000 0.000000 0.000000\n");
/// ```
pub fn write_lin(path: &[DVec3]) -> Vec<u8> {
    let mut s = String::with_capacity(path.len() * 40);
    for p in path {
        // Rust prints -0.0 as "-0.000000"; q3map2's %f does too, but a clean 0 reads better.
        let f = |x: f64| if x == 0.0 { 0.0 } else { x };
        let _ = writeln!(s, "{:.6} {:.6} {:.6}", f(p.x), f(p.y), f(p.z));
    }
    s.into_bytes()
}
