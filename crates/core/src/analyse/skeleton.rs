//! The skeleton and regions of a closed surface in one call, as `quarry geometryinfo`
//! and the page's worker run them: its tetrahedra ([`tets`](super::tets)), the reduced
//! medial axis ([`rmat`](super::rmat), its nodes as its `.rmat` file gives them back,
//! so `tss2rmat`, `maphints` and this agree to the last bit), the volumetric thresholds
//! ([`thresholds`](super::thresholds)), and the report's section of them.

use super::report::{RegionReport, SkeletonReport};
use super::rmat::{Interior, Rmat, RmatError, RmatKind, RmatOptions, reduce};
use super::tets::{TetMesh, tetrahedralize};
use super::thresholds::{RegionKind, ThresholdOptions, Thresholds, thresholds};
use crate::geom::DVec3;
use crate::mesh::Mesh;

/// What [`skeleton`] is doing, for a progress display: each step starts as it is named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Filling the surface with tetrahedra.
    Tetrahedra,
    /// The reduced medial axis.
    Axis,
    /// Regions, cross-sections and portals.
    Thresholds,
}

impl Step {
    /// Every step in order.
    pub const ALL: [Step; 3] = [Step::Tetrahedra, Step::Axis, Step::Thresholds];

    /// Lower-case name, as shown to users.
    pub fn name(self) -> &'static str {
        match self {
            Step::Tetrahedra => "tetrahedra",
            Step::Axis => "skeleton",
            Step::Thresholds => "thresholds",
        }
    }
}

/// A closed surface's tetrahedra, skeleton and regions (the surface's coordinates).
#[derive(Clone, Debug)]
pub struct Skeleton {
    /// The tetrahedra (their surface is the input's, refined).
    pub tets: TetMesh,
    /// The reduced medial axis.
    pub rmat: Rmat,
    /// Regions per segment and junction, and the portals between them.
    pub thresholds: Thresholds,
}

/// The skeleton and regions of the closed surface `mesh` (relative to `origin`, the
/// survey's frame: the skeleton's nodes go through it as its `.rmat` file would).
/// `step` is told each step as it starts.
///
/// # Errors
/// The surface has no tetrahedra (open, self-crossing, degenerate) or encloses nothing.
///
/// # Examples
/// ```
/// use quarry_core::analyse::skeleton::skeleton;
/// use quarry_core::{DVec3, Mesh};
/// // A closed 10 x 2 x 2 box: one straight run.
/// let v = [[0., 0., 0.], [10., 0., 0.], [10., 2., 0.], [0., 2., 0.], [0., 0., 2.], [10., 0., 2.], [10., 2., 2.], [0., 2., 2.]];
/// let t = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]];
/// let mesh = Mesh::new(v.iter().map(|p| DVec3::from_array(*p)).collect(), t.to_vec());
/// let s = skeleton(&mesh, DVec3::ZERO, &mut |_| {}).unwrap();
/// assert!((s.thresholds.volume - 40.0).abs() < 1e-9);
/// assert!(!s.rmat.segments.is_empty());
/// ```
pub fn skeleton(mesh: &Mesh, origin: DVec3, step: &mut dyn FnMut(Step)) -> Result<Skeleton, RmatError> {
    let opts = RmatOptions::default();
    step(Step::Tetrahedra);
    let tets = tetrahedralize(mesh, &opts.tets)?;
    step(Step::Axis);
    let (mut rmat, _) = reduce(&tets, &opts)?;
    // As `tss2rmat`'s file holds them (`write::rmat::as_written`).
    rmat.through_frame(origin);
    step(Step::Thresholds);
    let th = thresholds(&Interior::new(&tets), &rmat, &ThresholdOptions::default());
    Ok(Skeleton { tets, rmat, thresholds: th })
}

impl Skeleton {
    /// The report's section: counts, totals and every region's figures.
    pub fn report(&self) -> SkeletonReport {
        let r = &self.rmat;
        let th = &self.thresholds;
        let regions = th
            .regions
            .iter()
            .map(|g| {
                let (kind, index) = match g.kind {
                    RegionKind::Segment(s) => ("segment", s),
                    RegionKind::Junction(n) => ("junction", n),
                };
                RegionReport {
                    kind,
                    index,
                    volume: g.volume,
                    area: g.area,
                    length: g.length,
                    tetrahedra: g.tets,
                    smallest_section: g.smallest.as_ref().map(|s| s.area),
                }
            })
            .collect();
        SkeletonReport {
            tetrahedra: self.tets.tets.len(),
            nodes: r.nodes.len(),
            junctions: r.count(RmatKind::Junction),
            corners: r.count(RmatKind::Corner),
            ends: r.count(RmatKind::End),
            segments: r.segments.len(),
            portals: th.portals.len(),
            volume: th.volume,
            area: th.area,
            regions,
        }
    }
}
