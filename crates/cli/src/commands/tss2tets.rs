//! `tss2tets` (thesis 4.5): a closed surface -> the tetrahedra of the solid it
//! encloses, refined for quality like TetGen's `-q`, written as legacy VTK or as
//! TetGen's `.node`/`.ele` pair (chosen by the output's extension).

use super::{MeshArgs, ReadArgs, explain, load, read_surveys, report_method};
use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use quarry_core::analyse::tets::{QualityBound, TetError, TetOptions, tetrahedralize};
use quarry_core::pipeline::{self, ConvertOptions, MeshSource, Surfaced};
use quarry_core::write::tets::{tetgen, vtk};
use quarry_core::{DVec3, Stage};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `-q`: a radius-edge ratio and optionally a smallest dihedral angle, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QualityArg(pub Option<QualityBound>);

fn parse_quality(s: &str) -> Result<QualityArg, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("none") || t.eq_ignore_ascii_case("off") {
        return Ok(QualityArg(None));
    }
    let (ratio, angle) = t.split_once('/').unwrap_or((t, "0"));
    let bad = || {
        format!(
            "'{s}': expected a radius-edge ratio over 1 (e.g. 2.0), optionally /DEGREES (e.g. 2.0/10), or none"
        )
    };
    let radius_edge: f64 = ratio.trim().parse().map_err(|_| bad())?;
    let min_dihedral: f64 = angle.trim().parse().map_err(|_| bad())?;
    if !(radius_edge.is_finite() && radius_edge > 1.0 && (0.0..60.0).contains(&min_dihedral)) {
        return Err(bad());
    }
    Ok(QualityArg(Some(QualityBound { radius_edge, min_dihedral })))
}

/// Fill a closed surface with tetrahedra (boundary-conforming Delaunay, refined for quality).
#[derive(Args, Debug, Clone)]
pub struct Tss2Tets {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub read: ReadArgs,
    /// Quality bound, as TetGen's -q: the largest circumradius / shortest edge ratio,
    /// optionally /D for a smallest dihedral angle in degrees (e.g. 2.0/10); `none`
    /// keeps the conforming Delaunay tetrahedra unrefined.
    #[arg(short = 'q', long = "quality", value_name = "RATIO[/DEG]|none", default_value = "2.0",
          value_parser = parse_quality)]
    pub quality: QualityArg,
    /// Most points the quality refinement adds (default: 8 per surface vertex plus 10,000).
    #[arg(long, value_name = "N")]
    pub max_added: Option<usize>,
    /// The file to write: `.vtk` or `.tets` (legacy VTK), `.node` or `.ele` (TetGen's
    /// pair, both written); default stdout (VTK).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The closed surface: `.tss`, PLY, OBJ, STL, DXF faces; or points (reconstructed
    /// as points2tss does). Default or `-`: stdin.
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

/// How the tetrahedra are written.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Written {
    Vtk,
    /// The `.node` and `.ele` paths.
    TetGen(PathBuf, PathBuf),
}

fn format_of(out: &Output) -> Result<Written> {
    let Some(path) = out.path() else { return Ok(Written::Vtk) };
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("vtk" | "tets") => Ok(Written::Vtk),
        Some("node" | "ele") => Ok(Written::TetGen(path.with_extension("node"), path.with_extension("ele"))),
        _ => bail!(
            "{}: the output's extension chooses its format: .vtk or .tets (legacy VTK), .node or .ele (TetGen)",
            path.display()
        ),
    }
}

impl Tss2Tets {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, the surface is not closed, or it cannot be
    /// tetrahedralized.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let written = format_of(&out)?;
        let inputs = load(status, &[self.input.as_deref()], &self.read)?;
        let name = inputs[0].name.clone();
        let mut opts = ConvertOptions::default();
        opts.mesh = MeshSource::Auto;
        self.mesh.apply(&mut opts);
        self.read.apply(&mut opts);
        let surveys = read_surveys(status, &inputs, &opts)?;
        if surveys.iter().all(|s| s.triangles.is_empty()) {
            status.line(format_args!(
                "{name} has no faces: reconstructing its surface as points2tss does (--method {})",
                self.mesh.method
            ));
        }
        let mut warnings = Vec::new();
        let mut clock = status.clock(&[Stage::Cloud, Stage::Reconstruct, Stage::Repair]);
        let surface = pipeline::surface(&surveys, &opts, &mut clock, &mut warnings);
        status.done();
        let Surfaced { cloud, mesh, method, .. } = surface
            .map_err(|e| explain(e, status.tool(), &name))
            .with_context(|| format!("cannot make the surface of {name}"))?;
        report_method(status, method.as_ref(), None);
        status.warnings(&warnings);
        status.line(format_args!(
            "Surface of {} triangles on {} points, encloses {:.6} cubic units",
            mesh.triangles.len(),
            mesh.vertices.len(),
            mesh.signed_volume().abs()
        ));

        let mut topts = TetOptions::default();
        topts.quality = self.quality.0;
        topts.max_added = self.max_added;
        match topts.quality {
            Some(q) if q.min_dihedral > 0.0 => status.line(format_args!(
                "Tetrahedralizing: radius-edge ratio at most {}, dihedral angles at least {} degrees",
                q.radius_edge, q.min_dihedral
            )),
            Some(q) => {
                status.line(format_args!("Tetrahedralizing: radius-edge ratio at most {}", q.radius_edge))
            }
            None => status.line("Tetrahedralizing: conforming Delaunay, no quality refinement (-q none)"),
        }
        let start = Instant::now();
        let tets = tetrahedralize(&mesh, &topts).map_err(|e| match e {
            TetError::NotClosed { border, .. } => anyhow!(
                "{name} is not a closed surface ({border} border edges): {e}; close it and run tss2tets again"
            ),
            e => anyhow!("cannot tetrahedralize {name}: {e}"),
        })?;
        let time = start.elapsed();
        let (volume, enclosed) = (tets.volume(), tets.surface_volume().abs());
        let q = tets.quality();
        status.line(format_args!(
            "{} tetrahedra on {} points ({} added on the surface, {} inside; {} circumcentres left out for encroaching the surface, {} tetrahedra left at the surface's floor)",
            tets.tets.len(),
            tets.points.len(),
            tets.steiner,
            tets.inside,
            tets.rejected,
            tets.unrefined
        ));
        status.line(format_args!(
            "Volume {volume:.6}, the surface encloses {enclosed:.6} (relative difference {:.1e})",
            if enclosed > 0.0 { (volume - enclosed).abs() / enclosed } else { 0.0 }
        ));
        status.line(format_args!(
            "Dihedral angles {:.2} to {:.2} degrees ({} tetrahedra under 5 degrees); radius-edge ratio at most {:.3}",
            q.min_dihedral, q.max_dihedral, q.under_5_degrees, q.max_radius_edge
        ));
        if tets.abandoned {
            status.warn(
                "the quality refinement lost a surface triangle (it should not: please report it): these are the unrefined conforming tetrahedra",
            );
        }
        if tets.bound_reached {
            status.warn(format_args!(
                "the refinement stopped at its bound of added points (--max-added): {} tetrahedra are still over the ratio",
                tets.over_ratio(self.quality.0.map_or(f64::INFINITY, |b| b.radius_edge))
            ));
        }
        status.verbose(1, format_args!("tetrahedra  {:>9.3} s", time.as_secs_f64()));

        let absolute: Vec<DVec3> = tets.points.iter().map(|p| *p + cloud.origin).collect();
        match written {
            Written::Vtk => {
                let title = format!("Quarry tss2tets: tetrahedra of {}", file_name(&name));
                out.write(&vtk(&absolute, &tets.tets, &title))?;
                status.line(format_args!("{} is complete", out.name()));
            }
            Written::TetGen(node, ele) => {
                let (n, e) = tetgen(&absolute, &tets.tets);
                std::fs::write(&node, n).with_context(|| format!("cannot write {}", node.display()))?;
                std::fs::write(&ele, e).with_context(|| format!("cannot write {}", ele.display()))?;
                status.line(format_args!("{} and {} are complete", node.display(), ele.display()));
            }
        }
        Ok(())
    }
}

fn file_name(name: &str) -> String {
    Path::new(name).file_name().map_or_else(|| name.to_string(), |n| n.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_parses_like_tetgen() {
        assert_eq!(
            parse_quality("2.0"),
            Ok(QualityArg(Some(QualityBound { radius_edge: 2.0, min_dihedral: 0.0 })))
        );
        assert_eq!(
            parse_quality("1.4/10"),
            Ok(QualityArg(Some(QualityBound { radius_edge: 1.4, min_dihedral: 10.0 })))
        );
        assert_eq!(parse_quality("none"), Ok(QualityArg(None)));
        for bad in ["0.5", "x", "2/70", "2/-1", "inf"] {
            assert!(parse_quality(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_extension_chooses_the_format() {
        let f = |p: &str| format_of(&Output::new(Some(Path::new(p))));
        assert_eq!(f("a.vtk").unwrap(), Written::Vtk);
        assert_eq!(f("d.tets").unwrap(), Written::Vtk);
        assert_eq!(f("x/d.ele").unwrap(), Written::TetGen("x/d.node".into(), "x/d.ele".into()));
        assert!(f("d.txt").unwrap_err().to_string().contains(".node or .ele"));
        assert_eq!(format_of(&Output::new(None)).unwrap(), Written::Vtk);
    }
}
