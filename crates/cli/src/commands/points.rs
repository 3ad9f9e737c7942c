//! `dxf2points` and `ascii2points` (thesis 4.2): read survey files in any format,
//! place each into the global frame (4-point frame or reference pairs), combine them,
//! remove repeated points, order by distance from the origin, write a `.points` file.

use super::{ReadArgs, load, origin_comment, read_surveys};
use crate::files::Output;
use crate::status::Status;
use anyhow::Result;
use clap::Args;
use quarry_core::DVec3;
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::pipeline::ConvertOptions;
use quarry_core::write::ply;
use std::path::{Path, PathBuf};

/// Extract the points of survey files into one `.points` file (binary PLY, absolute
/// coordinates, doubles).
#[derive(Args, Debug, Clone)]
pub struct ToPoints {
    #[command(flatten)]
    pub read: ReadArgs,
    /// Another data set to combine with the input, in any readable format (repeatable).
    #[arg(long, value_name = "F")]
    pub combine: Vec<PathBuf>,
    /// The `.points` file to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The survey file: DXF, text points, LAS/LAZ, Surpac STR/DTM, PLY, OBJ, STL
    /// (default or `-`: stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

impl ToPoints {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let out = Output::new(self.output.as_deref());
        out.check_binary("a binary .points file")?;
        let paths: Vec<Option<&Path>> = std::iter::once(self.input.as_deref())
            .chain(self.combine.iter().map(|p| Some(p.as_path())))
            .collect();
        let inputs = load(status, &paths, &self.read)?;
        let mut opts = ConvertOptions::default();
        self.read.apply(&mut opts);
        let surveys = read_surveys(status, &inputs, &opts)?;
        if surveys.len() > 1 {
            status.warnings(&cloud::plan_overlaps(&surveys));
        }
        let mut combine = CombineOptions::default();
        combine.merge_distance = opts.merge_distance;
        let cloud = cloud::combine(&surveys, &combine);
        if cloud.duplicates_removed > 0 {
            status.line(format_args!("Removed {} repeated points", cloud.duplicates_removed));
        }
        let absolute: Vec<DVec3> = cloud.points.iter().map(|p| *p + cloud.origin).collect();
        out.write(&ply::write_points(&absolute, &origin_comment(cloud.origin)))?;
        status.line(format_args!("{} contains {} points", out.name(), absolute.len()));
        Ok(())
    }
}
