//! The merge step: every leaf's kept faces into the whole cloud's, with the checks
//! that catch leaves missing, repeated, or from another plan.

use super::RegionFaces;
use serde::Serialize;

/// Why merging the leaves' faces failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    /// A leaf's faces are missing.
    #[error("region {0} has no faces to merge: mesh it first")]
    Missing(usize),
    /// A leaf's faces were given twice.
    #[error("region {0} was given twice")]
    Repeated(usize),
    /// A leaf index past the plan.
    #[error("region {leaf} does not exist: the plan has {leaves} regions (0 to {last})", last = leaves.saturating_sub(1))]
    Unknown {
        /// The leaf named.
        leaf: usize,
        /// Leaves in the plan.
        leaves: usize,
    },
    /// A face names a point past the cloud.
    #[error("region {leaf} has a face with point {point}, but the cloud has {points} points")]
    PointOutOfRange {
        /// The leaf.
        leaf: usize,
        /// The point named.
        point: u32,
        /// Points in the cloud.
        points: usize,
    },
    /// Two leaves kept faces at the same lowest corner: the ownership rule was broken.
    #[error(
        "regions {0} and {1} both kept faces at point {2}: each point has one owner, so these faces come from two different plans or a damaged faces file"
    )]
    Conflict(usize, usize, u32),
    /// A leaf holds one face twice.
    #[error("region {0} holds face {1:?} twice: the faces file was not written by this tool")]
    RepeatedFace(usize, Vec<u32>),
    /// A leaf's faces do not start at their lowest corner.
    #[error(
        "a face of region {0} does not start at its lowest corner (or repeats a corner): the faces file was not written by this tool"
    )]
    Unsorted(usize),
}

/// The faces of every leaf, merged.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Merged<const N: usize = 3> {
    /// The whole cloud's faces (or cells), each starting at its lowest corner, sorted.
    pub triangles: Vec<[u32; N]>,
    /// Points the mesher left out on purpose.
    pub dropped: usize,
    /// Figures.
    pub stats: RegionStats,
}

/// Figures of a run in regions.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RegionStats {
    /// Leaves meshed.
    pub leaves: usize,
    /// Border points meshed (summed over the leaves).
    pub border_points: usize,
    /// Leaves whose border had to be widened past the first margin.
    pub widened: usize,
}

/// Merge the faces of all `leaves` leaves of a cloud of `points` points.
///
/// # Errors
/// A leaf missing, repeated or unknown; a face naming a point past the cloud; two
/// leaves keeping one face.
pub fn merge<const N: usize>(
    faces: Vec<RegionFaces<N>>,
    leaves: usize,
    points: usize,
) -> Result<Merged<N>, MergeError> {
    let mut by_leaf: Vec<Option<RegionFaces<N>>> = vec![None; leaves];
    for f in faces {
        let k = f.leaf;
        let slot = by_leaf.get_mut(k).ok_or(MergeError::Unknown { leaf: k, leaves })?;
        if slot.is_some() {
            return Err(MergeError::Repeated(k));
        }
        if let Some(&p) = f.triangles.iter().flatten().find(|&&p| p as usize >= points) {
            return Err(MergeError::PointOutOfRange { leaf: k, point: p, points });
        }
        *slot = Some(f);
    }
    // Every face starts at its lowest corner and each corner has one owner: a
    // counting sort by that corner, then a sort of each (small) bucket.
    let mut leaves_faces: Vec<RegionFaces<N>> = Vec::with_capacity(leaves);
    for (k, f) in by_leaf.into_iter().enumerate() {
        leaves_faces.push(f.ok_or(MergeError::Missing(k))?);
    }
    const NONE: u32 = u32::MAX;
    let mut owner = vec![NONE; points];
    let mut start = vec![0usize; points + 1];
    let mut out = Merged::default();
    for (k, f) in leaves_faces.iter().enumerate() {
        out.dropped += f.dropped.len();
        out.stats.leaves += 1;
        out.stats.border_points += f.border;
        for t in &f.triangles {
            if t[1..].iter().any(|&x| x <= t[0]) {
                return Err(MergeError::Unsorted(k));
            }
            let o = &mut owner[t[0] as usize];
            if *o != NONE && *o != k as u32 {
                return Err(MergeError::Conflict(*o as usize, k, t[0]));
            }
            *o = k as u32;
            start[t[0] as usize + 1] += 1;
        }
    }
    for v in 0..points {
        start[v + 1] += start[v];
    }
    let mut at = start.clone();
    let mut sorted = vec![[0u32; N]; start[points]];
    for f in &leaves_faces {
        for t in &f.triangles {
            let slot = &mut at[t[0] as usize];
            sorted[*slot] = *t;
            *slot += 1;
        }
    }
    for v in 0..points {
        let bucket = &mut sorted[start[v]..start[v + 1]];
        bucket.sort_unstable();
        if let Some(w) = bucket.windows(2).find(|w| w[0] == w[1]) {
            return Err(MergeError::RepeatedFace(owner[v] as usize, w[0].to_vec()));
        }
    }
    out.triangles = sorted;
    Ok(out)
}
