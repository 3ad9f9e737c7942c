//! `--precalc` (thesis 3.3.4, Fig. 3.3): the exterior medial balls of the surface,
//! found before extrusion, show where prisms will overlap. The smallest ball in a
//! channel (two parts of the surface close in space but far apart on it) bounds the
//! offset that needs no fixing.
//!
//! The balls come from the shrinking-ball method (Ma, Bae, Choi, Mitra & Quintana,
//! *3D medial axis point approximation using nearest neighbors and the normal field*,
//! 2012): at every sample (vertex and face centre, with its normal), a ball tangent
//! to the surface on the brush side shrinks until no other sample lies inside it;
//! each step is one k-d tree query, so no Delaunay is needed. Samples of faces that
//! share a corner with the sample's own are not counted, as overlap detection ignores
//! those faces.

use super::{OverlapOptions, Rings, vertex_normals};
use crate::geom::DVec3;
use crate::mesh::Mesh;
use crate::spatial::KdTree;
use serde::Serialize;

/// Options of [`precalc`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PrecalcOptions {
    /// Balls start at this many offsets in radius: wider ones cannot cause overlap.
    pub start_radius: f64,
    /// Shrinking steps per ball.
    pub max_steps: usize,
}

impl PrecalcOptions {
    /// Balls start at one offset in radius (two in diameter).
    pub const DEFAULT_START_RADIUS: f64 = 1.0;
    /// Steps per ball (the method converges in a handful).
    pub const DEFAULT_MAX_STEPS: usize = 48;
}

impl Default for PrecalcOptions {
    fn default() -> Self {
        PrecalcOptions { start_radius: Self::DEFAULT_START_RADIUS, max_steps: Self::DEFAULT_MAX_STEPS }
    }
}

/// The narrowest exterior ball of one kind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Narrowest {
    /// Its diameter.
    pub diameter: f64,
    /// Its centre (in the surface's coordinates).
    pub centre: [f64; 3],
    /// A face at each of the two points it touches.
    pub faces: [u32; 2],
}

/// What the exterior medial balls show.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Precalc {
    /// Balls computed (one per sample: every used vertex and every face centre).
    pub balls: usize,
    /// The smallest ball in a channel: offsets below its diameter need no fixing there.
    pub channel: Option<Narrowest>,
    /// The smallest ball at a sharp feature (where convergence propagation applies).
    pub sharp: Option<Narrowest>,
    /// Faces touched by balls no wider than the offset (channels and sharp features):
    /// where prisms are expected to reach through.
    pub overlap_faces: usize,
}

impl Precalc {
    /// Lengths times `k`, positions `p * k + shift`: map units to file units.
    pub(crate) fn in_units(mut self, k: f64, shift: DVec3) -> Precalc {
        for n in [&mut self.channel, &mut self.sharp].into_iter().flatten() {
            n.diameter *= k;
            n.centre = (DVec3::from_array(n.centre) * k + shift).to_array();
        }
        self
    }

    /// The largest offset that needs no overlap handling in channels (`None`: any
    /// offset up to the balls' starting size).
    pub fn largest_offset(&self) -> Option<f64> {
        self.channel.map(|c| c.diameter)
    }
}

/// Shrink the ball tangent at sample `i` (normal `n`, exterior behind it) from
/// `opts.start_radius * offset` until no sample `skip` lets through is inside it.
/// `None` when it never shrank (nothing within reach).
fn shrink(
    tree: &KdTree,
    pos: &[DVec3],
    i: usize,
    n: DVec3,
    offset: f64,
    opts: &PrecalcOptions,
    skip: impl Fn(u32) -> bool,
) -> Option<(f64, u32)> {
    let x = pos[i];
    let mut r = opts.start_radius * offset;
    let mut touching = None;
    for _ in 0..opts.max_steps {
        let c = x - n * r;
        let Some((q, d)) = tree.nearest(c, |id| id as usize != i && !skip(id)) else { break };
        if d >= r * (1.0 - 1e-9) {
            break;
        }
        let y = pos[q as usize];
        let denom = 2.0 * n.dot(x - y);
        if denom <= 0.0 {
            break;
        }
        let shrunk = x.distance_squared(y) / denom;
        if shrunk.partial_cmp(&r) != Some(std::cmp::Ordering::Less) {
            break;
        }
        r = shrunk;
        touching = Some(q);
    }
    touching.map(|q| (r, q))
}

/// A sample: a vertex or a face centre.
#[derive(Clone, Copy)]
enum Sample {
    Vertex(u32),
    Face(u32),
}

/// The exterior medial balls of `mesh` (oriented, visible side in front, so the
/// exterior is behind) for an offset of `offset` (mesh units).
///
/// # Examples
/// ```
/// use quarry_core::demo::{ChannelOptions, channel};
/// use quarry_core::solid::overlap::{PrecalcOptions, precalc};
/// let m = channel(&ChannelOptions::default()); // the wall thins to 0.4
/// let p = precalc(&m, 1.0, &PrecalcOptions::default());
/// let widest_safe = p.largest_offset().unwrap();
/// assert!((widest_safe - 0.4).abs() < 0.02, "{widest_safe}");
/// ```
pub fn precalc(mesh: &Mesh, offset: f64, opts: &PrecalcOptions) -> Precalc {
    let nv = mesh.vertices.len();
    let nf = mesh.triangles.len();
    let normals = vertex_normals(mesh);
    let mut rings = Rings::new(mesh);
    let used: Vec<bool> = (0..nv as u32).map(|v| !rings.around(v).is_empty()).collect();
    let mut pos = Vec::with_capacity(nv + nf);
    let mut samples = Vec::with_capacity(nv + nf);
    for v in 0..nv {
        if used[v] {
            pos.push(mesh.vertices[v]);
            samples.push((Sample::Vertex(v as u32), normals[v]));
        }
    }
    for f in 0..nf {
        let [a, b, c] = mesh.corners(f);
        let n = mesh.normal(f);
        if n != DVec3::ZERO {
            pos.push((a + b + c) / 3.0);
            samples.push((Sample::Face(f as u32), n));
        }
    }
    let tree = KdTree::new(&pos);
    let mut out = Precalc { balls: samples.len(), ..Precalc::default() };
    let mut near: Vec<u32> = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    // Per sample: the ball's radius and the sample it came to rest on.
    let mut balls: Vec<Option<(f64, u32)>> = Vec::with_capacity(samples.len());
    for (i, &(sample, n)) in samples.iter().enumerate() {
        // The corners of the sample's own faces, and every vertex one edge from them:
        // samples there belong to faces sharing a corner with the sample's faces.
        corners.clear();
        match sample {
            Sample::Vertex(v) => {
                for &f in rings.around(v) {
                    corners.extend(mesh.triangles[f as usize]);
                }
            }
            Sample::Face(f) => corners.extend(mesh.triangles[f as usize]),
        }
        corners.sort_unstable();
        corners.dedup();
        near.clear();
        for &c in &corners {
            for &f in rings.around(c) {
                near.extend(mesh.triangles[f as usize]);
            }
        }
        near.sort_unstable();
        near.dedup();
        let skip = |id: u32| match samples[id as usize].0 {
            Sample::Vertex(v) => near.binary_search(&v).is_ok(),
            Sample::Face(f) => mesh.triangles[f as usize].iter().any(|c| corners.binary_search(c).is_ok()),
        };
        balls.push(if n == DVec3::ZERO { None } else { shrink(&tree, &pos, i, n, offset, opts, skip) });
    }
    // Sample numbers of vertex samples (vertices without faces have none).
    let mut vertex_sample = vec![u32::MAX; nv];
    for (i, (s, _)) in samples.iter().enumerate() {
        if let Sample::Vertex(v) = s {
            vertex_sample[*v as usize] = i as u32;
        }
    }
    let face_of = |rings: &Rings, s: Sample| match s {
        Sample::Vertex(v) => rings.around(v)[0],
        Sample::Face(f) => f,
    };
    let mut predicted = vec![false; nf];
    let mut neighbours: Vec<u32> = Vec::new();
    for (i, &(sample, n)) in samples.iter().enumerate() {
        let Some((r, q)) = balls[i] else { continue };
        // A channel narrows and widens again: its ball is no larger than its
        // neighbours' on the surface. Towards a sharp crest the balls keep shrinking.
        neighbours.clear();
        match sample {
            Sample::Vertex(v) => {
                for &f in rings.around(v) {
                    neighbours.extend(mesh.triangles[f as usize].iter().map(|&c| vertex_sample[c as usize]));
                }
            }
            Sample::Face(f) => {
                neighbours.extend(mesh.triangles[f as usize].iter().map(|&c| vertex_sample[c as usize]))
            }
        }
        let local_min = neighbours
            .iter()
            .all(|&j| j == i as u32 || balls[j as usize].is_none_or(|(rj, _)| r <= rj * (1.0 + 1e-9)));
        let faces = [face_of(&rings, sample), face_of(&rings, samples[q as usize].0)];
        let ball = Narrowest { diameter: 2.0 * r, centre: (pos[i] - n * r).to_array(), faces };
        let sharp = !local_min || rings.within(mesh, faces[0], faces[1], OverlapOptions::SHARP_RINGS);
        let slot = if sharp { &mut out.sharp } else { &mut out.channel };
        if slot.is_none_or(|s| ball.diameter < s.diameter) {
            *slot = Some(ball);
        }
        if ball.diameter <= offset {
            for s in [sample, samples[q as usize].0] {
                match s {
                    Sample::Vertex(v) => rings.around(v).iter().for_each(|&f| predicted[f as usize] = true),
                    Sample::Face(f) => predicted[f as usize] = true,
                }
            }
        }
    }
    out.overlap_faces = predicted.iter().filter(|&&c| c).count();
    out
}
