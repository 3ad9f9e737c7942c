//! `maphints` (thesis 4.5, 4.7): hint brushes at the volumetric thresholds of a
//! closed surface added to an existing Quake III `.map` (the `tss2map` of it).

use super::ReadArgs;
use super::skeleton::{cut, load_solid, report_rmat, report_thresholds, skeleton};
use crate::files::Output;
use crate::status::Status;
use anyhow::{Context, Result, bail};
use clap::Args;
use quarry_core::analyse::rmat::Interior;
use quarry_core::write::hints::{HintOptions, add_brushes, hint_brushes, map_units};
use std::path::PathBuf;

/// Add a hint brush at each volumetric threshold (common/hint on the portal plane,
/// common/skip on its other sides) to a `.map`.
#[derive(Args, Debug, Clone)]
pub struct MapHints {
    #[command(flatten)]
    pub read: ReadArgs,
    /// The `.map` to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The skeleton from `tss2rmat` (default: computed from the surface).
    #[arg(long, value_name = "F")]
    pub rmat: Option<PathBuf>,
    /// Tetrahedra of the thesis's form (`tss2tets` output): they are computed again
    /// from SURFACE, which must be given.
    #[arg(long, value_name = "F")]
    pub tets: Option<PathBuf>,
    /// How far each hint reaches past its portal's outline, in map units.
    #[arg(long, value_name = "UNITS", default_value_t = HintOptions::DEFAULT_MARGIN)]
    pub margin: f64,
    /// The level: a `.map` written by `tss2map` or `convert` (its first line gives the units).
    #[arg(value_name = "LEVEL.map")]
    pub map: PathBuf,
    /// The closed surface the level was made from (`.tss`, PLY, OBJ, STL) or its points.
    #[arg(value_name = "SURFACE")]
    pub surface: Option<PathBuf>,
}

impl MapHints {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, the map has no units line, or the surface is
    /// not closed.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let Some(surface) = &self.surface else {
            bail!(
                "give the surface the level was made from after LEVEL.map (e.g. `quarry maphints -o d2.map d.map d.tss`): \
                 the thresholds need its tetrahedra{}",
                if self.tets.is_some() {
                    ", and --tets files are not read (they are computed again)"
                } else {
                    ""
                }
            );
        };
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            bail!("--margin {}: give 0 or more map units", self.margin);
        }
        let map_name = self.map.display().to_string();
        let text = std::fs::read_to_string(&self.map).with_context(|| format!("cannot read {map_name}"))?;
        let units = map_units(&text).with_context(|| {
            format!("{map_name}: its first line does not give its units (write it with `quarry tss2map` or `quarry convert`)")
        })?;
        if self.tets.is_some() {
            status.line("The tetrahedra are computed again from the surface (--tets is not read)");
        }
        let out = Output::new(self.output.as_deref());
        let solid = load_solid(status, Some(surface), &self.read)?;
        let inside = Interior::new(&solid.tets);
        let r = skeleton(status, &solid, &inside, self.rmat.as_deref())?;
        report_rmat(status, &r);
        let th = cut(&inside, &r);
        report_thresholds(status, &th);
        let mut opts = HintOptions::default();
        opts.margin = self.margin;
        let brushes = hint_brushes(&th.portals, solid.origin(), &units, &opts);
        let with = add_brushes(&text, &brushes).with_context(|| format!("cannot add hints to {map_name}"))?;
        out.write(with.as_bytes())?;
        status.line(format_args!("Added {} hint brushes at {} portals", brushes.len(), th.portals.len()));
        status.line(format_args!("{} is complete", out.name()));
        Ok(())
    }
}
