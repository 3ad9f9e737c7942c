//! A convex polygon on the stack, clipped by planes (Sutherland-Hodgman).

use super::{DVec3, Plane};

/// The most corners a [`Polygon`] keeps (a triangle clipped by 13 planes).
pub const MAX_CORNERS: usize = 16;

/// A convex polygon of at most [`MAX_CORNERS`] corners, on the stack.
#[derive(Clone, Copy)]
pub struct Polygon {
    corners: [DVec3; MAX_CORNERS],
    len: usize,
}

impl Polygon {
    /// The triangle `t`.
    pub fn triangle(t: [DVec3; 3]) -> Polygon {
        let mut corners = [DVec3::ZERO; MAX_CORNERS];
        corners[..3].copy_from_slice(&t);
        Polygon { corners, len: 3 }
    }

    /// Its corners in order.
    pub fn points(&self) -> &[DVec3] {
        &self.corners[..self.len]
    }

    /// Keep the part with `plane.distance(x) <= slack` (Sutherland-Hodgman).
    pub fn clip(&mut self, plane: &Plane, slack: f64) {
        if self.len == 0 {
            return;
        }
        let mut out = [DVec3::ZERO; MAX_CORNERS];
        let mut n = 0;
        for i in 0..self.len {
            let (p, q) = (self.corners[i], self.corners[(i + 1) % self.len]);
            let (dp, dq) = (plane.distance(p) - slack, plane.distance(q) - slack);
            if dp <= 0.0 && n < MAX_CORNERS {
                out[n] = p;
                n += 1;
            }
            if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) && n < MAX_CORNERS {
                out[n] = p + (q - p) * (dp / (dp - dq));
                n += 1;
            }
        }
        self.corners = out;
        self.len = n;
    }
}
