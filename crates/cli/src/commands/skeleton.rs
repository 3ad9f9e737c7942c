//! What `tss2rmat` and `maphints` share: a closed surface from any file (its faces, or
//! points reconstructed as `points2tss --method closed` would), its tetrahedra, the
//! reduced medial axis (computed, or read from an `.rmat`) and the thresholds.

use super::{ReadArgs, explain, load, read_surveys, report_method};
use crate::status::Status;
use anyhow::{Context, Result};
use quarry_core::analyse::rmat::{Interior, Rmat, RmatKind, RmatOptions, reduce_inside};
use quarry_core::analyse::tets::{TetMesh, tetrahedralize};
use quarry_core::analyse::thresholds::{RegionKind, ThresholdOptions, Thresholds, thresholds};
use quarry_core::pipeline::{self, ClosedStats, ConvertOptions, MeshSource, Surfaced};
use quarry_core::reconstruct::Method;
use quarry_core::write::rmat::{as_written, read_rmat};
use quarry_core::{DVec3, Stage};
use std::path::Path;

/// A closed surface and what is computed on it.
pub struct Solid {
    /// The input's name.
    pub name: String,
    /// The surface (local coordinates) and the cloud's origin.
    pub surfaced: Surfaced,
    /// Its tetrahedra.
    pub tets: TetMesh,
}

impl Solid {
    /// File coordinates = local + this.
    pub fn origin(&self) -> DVec3 {
        self.surfaced.cloud.origin
    }
}

/// Read `input` and make its closed surface and tetrahedra.
///
/// # Errors
/// The file cannot be read, has neither faces nor points for a closed surface, or
/// the surface is not closed.
pub fn load_solid(status: &mut Status, input: Option<&Path>, read: &ReadArgs) -> Result<Solid> {
    let inputs = load(status, &[input], read)?;
    let name = inputs[0].name.clone();
    let mut opts = ConvertOptions::default();
    opts.mesh = MeshSource::Auto;
    opts.method = Method::Closed;
    read.apply(&mut opts);
    let surveys = read_surveys(status, &inputs, &opts)?;
    let mut warnings = Vec::new();
    let mut clock = status.clock(&[Stage::Cloud, Stage::Reconstruct, Stage::Repair]);
    let surfaced = pipeline::surface(&surveys, &opts, &mut clock, &mut warnings)
        .map_err(|e| explain(e, status.tool(), &name))
        .with_context(|| format!("cannot make a closed surface of {name}"))?;
    status.done();
    if surfaced.method.is_some() {
        status.line(format_args!(
            "{name} has no faces: its {} points were reconstructed as `points2tss --method closed` would",
            surfaced.cloud.points.len()
        ));
        let figures =
            surfaced.closed.as_ref().map(|r| ClosedStats::from_report(r, surfaced.mesh.signed_volume()));
        report_method(status, surfaced.method.as_ref(), figures.as_ref());
    }
    status.warnings(&warnings);
    status.line(format_args!("{name} contains {} faces", surfaced.mesh.triangles.len()));
    let tets = tetrahedralize(&surfaced.mesh, &RmatOptions::default().tets)
        .with_context(|| format!("cannot fill {name} with tetrahedra"))?;
    status.verbose(
        1,
        format_args!("{} tetrahedra, {} points added on the surface", tets.tets.len(), tets.steiner),
    );
    Ok(Solid { name, surfaced, tets })
}

/// The skeleton: read from `rmat` (file coordinates) or computed in `inside` (the
/// solid's [`Interior`], which [`cut`] then uses too; the nodes as its `.rmat` file
/// would give them back, so both paths give the same thresholds).
///
/// # Errors
/// The `.rmat` file cannot be read or does not parse.
pub fn skeleton(status: &Status, solid: &Solid, inside: &Interior, rmat: Option<&Path>) -> Result<Rmat> {
    match rmat {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
            let r = read_rmat(&text, solid.origin()).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            status.line(format_args!(
                "{} holds {} nodes and {} segments",
                p.display(),
                r.nodes.len(),
                r.segments.len()
            ));
            Ok(r)
        }
        None => {
            let (r, _) = reduce_inside(inside, &RmatOptions::default())
                .with_context(|| format!("no medial axis of {}", solid.name))?;
            Ok(as_written(&r, solid.origin()))
        }
    }
}

/// The skeleton's figures on stderr (the thesis's report lines).
pub fn report_rmat(status: &Status, r: &Rmat) {
    status.line(format_args!(
        "Reduced medial axis: {} nodes ({} junctions, {} corners, {} ends), {} segments",
        r.nodes.len(),
        r.count(RmatKind::Junction),
        r.count(RmatKind::Corner),
        r.count(RmatKind::End),
        r.segments.len()
    ));
    if r.poles > 0 {
        status.line(format_args!(
            "{} inner poles, {} dropped as spikes; scale (90th percentile pole radius) {:.4}",
            r.poles, r.spikes, r.scale
        ));
    }
}

/// The thresholds along `r` of the solid `inside` fills.
pub fn cut(inside: &Interior, r: &Rmat) -> Thresholds {
    thresholds(inside, r, &ThresholdOptions::default())
}

/// The thresholds' figures on stderr.
pub fn report_thresholds(status: &Status, th: &Thresholds) {
    let junctions = th.regions.iter().filter(|g| matches!(g.kind, RegionKind::Junction(_))).count();
    status.line(format_args!(
        "Volumetric thresholds: {} regions ({} segments, {junctions} junctions), {} portals; volume {:.4}, area {:.4}",
        th.regions.len(),
        th.regions.len() - junctions,
        th.portals.len(),
        th.volume,
        th.area
    ));
    for g in &th.regions {
        let what = match g.kind {
            RegionKind::Segment(s) => format!("segment {s}"),
            RegionKind::Junction(n) => format!("junction at node {n}"),
        };
        let smallest = g.smallest.as_ref().map_or("-".to_string(), |s| format!("{:.4}", s.area));
        status.verbose(
            1,
            format_args!(
                "  {what}: volume {:.4}, area {:.4}, smallest cross-section {smallest}",
                g.volume, g.area
            ),
        );
    }
}
