//! `tss2rmat` (thesis 4.5): a closed surface -> its reduced medial axis (3.1), as
//! Quarry's `.rmat` text, OBJ lines or PLY edges (by the output's extension), and
//! optionally the ventilation network (nodes and branches with length, smallest
//! cross-section and volume) as CSV.

use super::ReadArgs;
use super::skeleton::{cut, load_solid, report_rmat, report_thresholds, skeleton};
use crate::files::Output;
use crate::status::Status;
use anyhow::Result;
use clap::Args;
use quarry_core::analyse::rmat::Interior;
use quarry_core::write::rmat::{write_network_csv, write_obj, write_ply, write_rmat};
use std::path::PathBuf;

/// The skeleton of a closed surface: nodes (ends, corners, junctions) and segments.
#[derive(Args, Debug, Clone)]
pub struct Tss2Rmat {
    #[command(flatten)]
    pub read: ReadArgs,
    /// The skeleton to write: `.rmat` (text, see docs/rmat.md), `.obj` (lines) or
    /// `.ply` (edges); default: `.rmat` text to stdout.
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// Also write the ventilation network (thresholds per segment) as CSV to F.
    #[arg(long, value_name = "F")]
    pub network: Option<PathBuf>,
    /// The surface: `.tss`, PLY, OBJ, STL, DXF faces, or points (reconstructed closed).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

impl Tss2Rmat {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, or the surface is not closed.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        let solid = load_solid(status, self.input.as_deref(), &self.read)?;
        let inside = Interior::new(&solid.tets);
        let r = skeleton(status, &solid, &inside, None)?;
        report_rmat(status, &r);
        let origin = solid.origin();
        let comment = format!(
            "Quarry reduced medial axis of {} (thesis 3.1): {} nodes, {} segments",
            solid.name,
            r.nodes.len(),
            r.segments.len()
        );
        let ext = out.path().and_then(|p| p.extension()).map(|e| e.to_string_lossy().to_ascii_lowercase());
        let bytes = match ext.as_deref() {
            Some("obj") => write_obj(&r, origin, &comment),
            Some("ply") => write_ply(&r, origin, &comment),
            _ => write_rmat(&r, origin, &comment),
        };
        out.write(&bytes)?;
        if let Some(path) = &self.network {
            let th = cut(&inside, &r);
            report_thresholds(status, &th);
            let net = Output::new(Some(path));
            net.write(&write_network_csv(&r, &th, origin))?;
            status.line(format_args!("{} holds the ventilation network", net.name()));
        }
        status.line(format_args!("{} is complete", out.name()));
        Ok(())
    }
}
