//! One piece as Valve 220 `.map` text for map2dif.
//!
//! `{ "classname" "worldspawn" ... }` with map2dif's keys and no brushes, then one
//! `{ "classname" "detail" ... }` holding every brush: detail brushes make no zones,
//! so every face is in map2dif's outside zone and is drawn, open pit or closed cave.
//! A side is `( x y z ) ( x y z ) ( x y z ) TEXTURE [ ux uy uz u0 ] [ vx vy vz v0 ] 0 sx sy`.

use super::NULL_TEXTURE;
use crate::geom::DVec3;
use crate::solid::Surface;
use crate::write::num::{push_f64, put_scaled, scaled, scaled_len};
use crate::write::quake3::push_key;

/// Texture scale written on every side (map units a texel, as the Quake III writer's 0.5).
pub const TEXTURE_SCALE: f64 = 0.5;

/// Texture offsets are kept modulo this many texels, so pieces stay aligned with each
/// other for every power-of-two texture up to this size.
const OFFSET_WRAP: f64 = 1024.0;

/// The Quake base-axis table: for the axis most aligned with the normal, the texture
/// U and V axes (floor, ceiling, west, east, south, north walls).
const BASE_AXES: [[DVec3; 3]; 6] = [
    [DVec3::Z, DVec3::X, DVec3::NEG_Y],
    [DVec3::NEG_Z, DVec3::X, DVec3::NEG_Y],
    [DVec3::X, DVec3::Y, DVec3::NEG_Z],
    [DVec3::NEG_X, DVec3::Y, DVec3::NEG_Z],
    [DVec3::Y, DVec3::X, DVec3::NEG_Z],
    [DVec3::NEG_Y, DVec3::X, DVec3::NEG_Z],
];

/// Index into the base-axis table for a side with normal `normal` (first best wins).
#[inline]
pub fn base_axis(normal: DVec3) -> usize {
    let mut best = 0;
    let mut best_dot = f64::NEG_INFINITY;
    for (i, a) in BASE_AXES.iter().enumerate() {
        let d = normal.dot(a[0]);
        if d > best_dot {
            best_dot = d;
            best = i;
        }
    }
    best
}

/// Texture U and V axes of a side with plane normal `normal`.
pub fn texture_axes(normal: DVec3) -> (DVec3, DVec3) {
    let b = BASE_AXES[base_axis(normal)];
    (b[1], b[2])
}

/// Texture offset keeping the texture where it was before the shift by `-origin`
/// (map units): `s = p.U / scale + off` must not change when `p` loses `origin`.
pub fn texture_offset(axis: DVec3, origin: DVec3) -> f64 {
    let off = (axis.dot(origin) / TEXTURE_SCALE).rem_euclid(OFFSET_WRAP);
    if off == 0.0 { 0.0 } else { off }
}

/// The worldspawn keys map2dif reads, after `classname` (`WorldSpawnEntity::
/// parseEntityDescription`; `mapversion` is for editors, map2dif skips it).
pub fn worldspawn(geometry_scale: f64, light_scale: f64) -> Vec<u8> {
    let mut out = Vec::with_capacity(320);
    out.extend_from_slice(b"{\n");
    push_key(&mut out, "classname", "worldspawn");
    push_key(&mut out, "detail_number", "0");
    push_key(&mut out, "min_pixels", "250");
    push_key(&mut out, "geometry_scale", &format!("{geometry_scale:.1}"));
    push_key(&mut out, "light_geometry_scale", &format!("{light_scale:.1}"));
    push_key(&mut out, "ambient_color", "0 0 0");
    push_key(&mut out, "emergency_ambient_color", "0 0 0");
    push_key(&mut out, "mapversion", "220");
    out.extend_from_slice(b"}\n{\n");
    push_key(&mut out, "classname", "detail");
    out
}

/// What follows the three points of a side, for each base axis and surface: the
/// texture, its axes and offsets, rotation and scale.
pub struct Tails {
    /// `[surface][axis]`: visible, then hidden (`NULL`).
    tails: [[Vec<u8>; 6]; 2],
}

impl Tails {
    /// Tails of a piece at `origin` (map units) whose file units are map units times
    /// `resolution`: the axes are divided by it so the texture keeps its size.
    pub fn new(texture: &str, origin: DVec3, resolution: DVec3) -> Tails {
        let make = |tex: &str, axis: usize| {
            let mut t = Vec::with_capacity(96);
            t.push(b' ');
            t.extend_from_slice(tex.as_bytes());
            let b = BASE_AXES[axis];
            for a in [b[1], b[2]] {
                t.extend_from_slice(b" [ ");
                for c in (a / resolution).to_array() {
                    push_f64(&mut t, c);
                    t.push(b' ');
                }
                push_f64(&mut t, texture_offset(a, origin));
                t.extend_from_slice(b" ]");
            }
            t.extend_from_slice(b" 0 ");
            push_f64(&mut t, TEXTURE_SCALE);
            t.push(b' ');
            push_f64(&mut t, TEXTURE_SCALE);
            t.push(b'\n');
            t
        };
        Tails {
            tails: [
                std::array::from_fn(|a| make(texture, a)),
                std::array::from_fn(|a| make(NULL_TEXTURE, a)),
            ],
        }
    }

    /// The tail of a side showing `surface` whose normal picks base axis `axis`.
    #[inline]
    pub fn get(&self, surface: Surface, axis: usize) -> &[u8] {
        let s = usize::from(surface != Surface::Visible);
        &self.tails[s][axis]
    }
}

/// A piece's text laid out before it is written: its head (the worldspawn and the
/// detail entity's key), then per brush its sides, each as its nine coordinates (in
/// ten-thousandths, [`scaled`]) and its tail. Its length is known before a byte is
/// written, so the zip can place every piece first and each piece's task writes it
/// straight into its entry ([`PieceText::write`]): no text buffer of its own.
#[derive(Clone, Debug, Default)]
pub struct PieceText {
    head: Vec<u8>,
    /// Per side: `( x y z ) ( x y z ) ( x y z )` as [`scaled`] integers.
    coords: Vec<[i64; 9]>,
    /// Per side: its tail in `tails`.
    tail: Vec<u8>,
    /// Per brush: how many sides.
    sides: Vec<u8>,
    /// [`NULL_TAIL`], then the surveyed texture's tail for each base axis.
    tails: [Vec<u8>; 7],
    len: usize,
}

impl PieceText {
    /// A piece with worldspawn `head` and the tails of `tails` (its group's).
    pub fn new(head: Vec<u8>, tails: &Tails, brushes: usize, sides: usize) -> PieceText {
        let len = head.len() + 2;
        PieceText {
            head,
            coords: Vec::with_capacity(sides),
            tail: Vec::with_capacity(sides),
            sides: Vec::with_capacity(brushes),
            tails: std::array::from_fn(|i| match i {
                0 => NULL_TAIL.to_vec(),
                a => tails.get(Surface::Visible, a - 1).to_vec(),
            }),
            len,
        }
    }

    /// Open a brush (`{`).
    pub fn brush(&mut self) {
        self.sides.push(0);
        self.len += 4;
    }

    /// A side of the brush opened last: its points (file coordinates already rounded
    /// to four decimals or whole numbers), hidden (`NULL`) or drawn with base axis
    /// `axis`. Brushes have fewer than 64 sides.
    pub fn side(&mut self, points: &[DVec3; 3], hidden: bool, axis: usize) {
        let [a, b, c] = points;
        let c = [a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z].map(scaled);
        let t = if hidden { 0 } else { 1 + axis as u8 };
        // `( x y z ) ( x y z ) ( x y z )`: nine numbers, 20 bytes of brackets and spaces.
        self.len += c.iter().map(|&r| scaled_len(r)).sum::<usize>() + 20 + self.tails[usize::from(t)].len();
        self.coords.push(c);
        self.tail.push(t);
        if let Some(n) = self.sides.last_mut() {
            *n += 1;
        }
    }

    /// Bytes of the text.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Write the text into `out`, exactly [`PieceText::len`] bytes.
    pub fn write(&self, out: &mut [u8]) {
        let out = &mut out[..self.len];
        let mut pos = self.head.len();
        out[..pos].copy_from_slice(&self.head);
        let mut s = 0;
        for &n in &self.sides {
            out[pos..pos + 2].copy_from_slice(b"{\n");
            pos += 2;
            for _ in 0..n {
                let c = &self.coords[s];
                for p in 0..3 {
                    out[pos..pos + 2].copy_from_slice(b"( ");
                    pos += 2;
                    for &r in &c[3 * p..3 * p + 3] {
                        pos += put_scaled(&mut out[pos..], r);
                        out[pos] = b' ';
                        pos += 1;
                    }
                    out[pos] = b')';
                    pos += 1;
                    if p < 2 {
                        out[pos] = b' ';
                        pos += 1;
                    }
                }
                let tail = &self.tails[usize::from(self.tail[s])];
                out[pos..pos + tail.len()].copy_from_slice(tail);
                pos += tail.len();
                s += 1;
            }
            out[pos..pos + 2].copy_from_slice(b"}\n");
            pos += 2;
        }
        out[pos..pos + 2].copy_from_slice(b"}\n");
        debug_assert_eq!(pos + 2, self.len);
    }

    /// The text in a buffer of its own (pieces the zip crate writes: deflated, zip64).
    pub fn text(&self) -> Vec<u8> {
        let mut out = vec![0; self.len];
        self.write(&mut out);
        out
    }
}

/// What follows the points of a never-drawn side: map2dif ignores its texture axes.
pub const NULL_TAIL: &[u8] = b" NULL [ 1 0 0 0 ] [ 0 1 0 0 ] 0 1 1\n";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_axes_follow_the_base_table() {
        assert_eq!(texture_axes(DVec3::Z), (DVec3::X, DVec3::NEG_Y));
        assert_eq!(texture_axes(DVec3::NEG_Z), (DVec3::X, DVec3::NEG_Y));
        assert_eq!(texture_axes(DVec3::X), (DVec3::Y, DVec3::NEG_Z));
        assert_eq!(texture_axes(DVec3::NEG_X), (DVec3::Y, DVec3::NEG_Z));
        assert_eq!(texture_axes(DVec3::Y), (DVec3::X, DVec3::NEG_Z));
        assert_eq!(texture_axes(DVec3::new(0.1, -0.9, 0.3).normalize()), (DVec3::X, DVec3::NEG_Z));
        // A 45-degree tie goes to the first axis of the table (floor before walls).
        assert_eq!(texture_axes(DVec3::new(1.0, 0.0, 1.0).normalize()), (DVec3::X, DVec3::NEG_Y));
    }

    #[test]
    fn pieces_keep_textures_aligned() {
        // An offset of O.U / 0.5 texels (mod 1024) keeps s = p.U / 0.5 + off unchanged.
        let o = DVec3::new(1000.0, -37.0, 5.0);
        assert_eq!(texture_offset(DVec3::X, o), (2000.0_f64).rem_euclid(1024.0));
        assert_eq!(texture_offset(DVec3::NEG_Y, o), 74.0);
        assert_eq!(texture_offset(DVec3::NEG_Z, o), 1014.0);
    }

    #[test]
    fn tails_scale_the_axes_with_the_resolution() {
        let t = Tails::new("rock", DVec3::ZERO, DVec3::new(8.0, 8.0, 4.0));
        assert_eq!(t.get(Surface::Visible, 0), b" rock [ 0.125 0 0 0 ] [ 0 -0.125 0 0 ] 0 0.5 0.5\n");
        assert_eq!(t.get(Surface::Hidden, 2), b" NULL [ 0 0.125 0 0 ] [ 0 0 -0.25 0 ] 0 0.5 0.5\n");
        assert_eq!(t.get(Surface::Sky, 2), t.get(Surface::Hidden, 2));
    }
}
