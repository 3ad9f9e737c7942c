//! `dxf2points` and `ascii2points` (thesis 4.2): read survey files, combine them,
//! remove repeated points, order by distance from the origin, write a `.points` file.

use super::{contents, origin_comment, read_survey};
use crate::files::{Output, read_input};
use crate::status::Status;
use anyhow::{Result, bail};
use clap::Args;
use quarry_core::DVec3;
use quarry_core::cloud::{self, CombineOptions};
use quarry_core::write::ply;
use std::path::{Path, PathBuf};

/// Extract the points of survey files into one `.points` file (binary PLY, absolute
/// coordinates, doubles).
#[derive(Args, Debug, Clone)]
pub struct ToPoints {
    /// Another data set to combine with the input, in any readable format (repeatable).
    #[arg(long, value_name = "F")]
    pub combine: Vec<PathBuf>,
    /// The `.points` file to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The survey file: DXF, ASCII points, PLY (default or `-`: stdin).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,
}

fn is_stdin(p: Option<&Path>) -> bool {
    p.is_none_or(|p| p.as_os_str() == "-")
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
        if paths.iter().filter(|p| is_stdin(**p)).count() > 1 {
            bail!("stdin can be read once only: give the other data sets as files");
        }
        let mut surveys = Vec::with_capacity(paths.len());
        for path in paths {
            let input = read_input(path)?;
            let survey = read_survey(status, &input)?;
            status.line(contents(&input, &survey));
            status.warnings(&survey.warnings);
            surveys.push(survey);
        }
        let cloud = cloud::combine(&surveys, &CombineOptions::default());
        let [x, y, z] = cloud.origin.to_array();
        status.verbose(1, format_args!("{} data sets combined, origin ({x}, {y}, {z})", surveys.len()));
        status.verbose(
            2,
            format_args!(
                "{} points read, {} kept",
                surveys.iter().map(|s| s.vertices.len()).sum::<usize>(),
                cloud.points.len()
            ),
        );
        if cloud.duplicates_removed > 0 {
            status.line(format_args!("Removed {} repeated points", cloud.duplicates_removed));
        }
        if cloud.points.is_empty() {
            status.warn("no points were found: the output is empty");
        }
        let absolute: Vec<DVec3> = cloud.points.iter().map(|p| *p + cloud.origin).collect();
        out.write(&ply::write_points(&absolute, &origin_comment(cloud.origin)))?;
        status.line(format_args!("{} contains {} points", out.name(), absolute.len()));
        Ok(())
    }
}
