//! Spatial indexes shared by the stages: a [`Bvh`] over boxes (and [`TriangleBvh`] over
//! a mesh's triangles) for overlap, ray and nearest queries, and a [`KdTree`] over
//! points for nearest-neighbour and radius queries. Both are built once, are the same
//! on every target and thread count, and answer queries without allocating.

mod bvh;
mod deviation;
mod kdtree;
mod triangles;

pub use bvh::{Bvh, LEAF_SIZE};
pub use deviation::{Deviation, deviation};
pub use kdtree::KdTree;
pub use triangles::{Closest, RayHit, TriangleBvh, ray_triangle};

#[cfg(test)]
mod tests;
