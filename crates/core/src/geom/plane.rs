use super::DVec3;

/// A plane `normal . x = dist` with a unit normal pointing out of its brush.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: DVec3,
    /// Distance from the origin along `normal`.
    pub dist: f64,
}

impl Plane {
    /// The plane as q3map2 reads it from three points:
    /// normal = normalize((p2 - p0) x (p1 - p0)). `None` when the points are collinear.
    pub fn from_map_points(p: &[DVec3; 3]) -> Option<Plane> {
        let n = (p[2] - p[0]).cross(p[1] - p[0]);
        let len = n.length();
        if len.partial_cmp(&1e-12) != Some(std::cmp::Ordering::Greater) || !len.is_finite() {
            return None;
        }
        let normal = n / len;
        Some(Plane { normal, dist: normal.dot(p[0]) })
    }

    /// Signed distance of `p` (positive outside the brush).
    pub fn distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p) - self.dist
    }

    /// Intersection point of three planes, `None` when two are (nearly) parallel.
    pub fn intersect3(a: &Plane, b: &Plane, c: &Plane) -> Option<DVec3> {
        let bc = b.normal.cross(c.normal);
        let det = a.normal.dot(bc);
        if det.abs() < 1e-12 {
            return None;
        }
        let p = (bc * a.dist + c.normal.cross(a.normal) * b.dist + a.normal.cross(b.normal) * c.dist) / det;
        p.is_finite().then_some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_points_clockwise_from_outside_gives_outward_normal() {
        // Top face of a box seen from above (+z), listed clockwise as seen from above.
        let p = [DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 1.0, 1.0), DVec3::new(1.0, 0.0, 1.0)];
        let plane = Plane::from_map_points(&p).unwrap();
        assert!((plane.normal - DVec3::Z).length() < 1e-12);
        assert!((plane.dist - 1.0).abs() < 1e-12);
    }

    #[test]
    fn three_axis_planes_meet_at_their_corner() {
        let a = Plane { normal: DVec3::X, dist: 1.0 };
        let b = Plane { normal: DVec3::Y, dist: 2.0 };
        let c = Plane { normal: DVec3::Z, dist: 3.0 };
        let p = Plane::intersect3(&a, &b, &c).unwrap();
        assert!((p - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
    }
}
