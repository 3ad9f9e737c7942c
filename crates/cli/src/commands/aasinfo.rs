//! `aasinfo`: what a bot can reach in a compiled level's navigation (bspc's `.aas`):
//! the area it lands in from the player start, the share of the grounded areas and of
//! the floor it reaches with the travel a bot uses by default, the farthest area, the
//! islands left out, and optionally the route to a goal point.

use crate::files::{Output, read_input};
use crate::status::Status;
use anyhow::{Context, Result, bail};
use clap::Args;
use quarry_core::DVec3;
use quarry_core::bsp::aas::{self, Aas};
use std::path::{Path, PathBuf};

/// The bots' reach in a level's .aas (bspc's bot navigation) from its player start.
#[derive(Args, Debug, Clone)]
pub struct AasInfo {
    /// The player start "X Y Z" (or X,Y,Z) in map units (default: the
    /// `info_player_start` of LEVEL.bsp, else LEVEL.map, beside the .aas).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub start: Option<String>,
    /// A goal point "X,Y,Z": also say whether a bot reaches it, and by what route.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// How many unreached islands to list, largest floor first.
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub islands: usize,
    /// The report to write (default: stdout).
    #[arg(short, long, value_name = "F")]
    pub output: Option<PathBuf>,
    /// The .aas file (default or `-`: stdin, which then needs --start).
    #[arg(value_name = "LEVEL.aas")]
    pub input: Option<PathBuf>,
}

fn point(text: &str, flag: &str) -> Result<DVec3> {
    let v: Vec<f64> = text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<Result<_, _>>()
        .with_context(|| format!("{flag} {text:?}: give three numbers, X,Y,Z"))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        bail!("{flag} {text:?}: give three numbers, X,Y,Z");
    }
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// The player start of the level beside `aas_path`: its .bsp's entities, else its .map's.
fn start_beside(aas_path: &Path) -> Option<(DVec3, PathBuf)> {
    let bsp = aas_path.with_extension("bsp");
    if let Some(p) = std::fs::read(&bsp).ok().and_then(|b| aas::bsp_player_start(&b)) {
        return Some((p, bsp));
    }
    let map = aas_path.with_extension("map");
    let text = std::fs::read_to_string(&map).ok()?;
    let parsed = quarry_core::write::quake3::parse_map(&text).ok()?;
    let e = parsed.entities.iter().find(|e| e.classname() == Some("info_player_start"))?;
    let v: Vec<f64> = e.get("origin")?.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    (v.len() == 3).then(|| (DVec3::new(v[0], v[1], v[2]), map))
}

impl AasInfo {
    /// Run the command.
    ///
    /// # Errors
    /// A file cannot be read or written, the .aas is malformed, there is no player start,
    /// or no bot area is under it.
    pub fn run(&self, status: &mut Status) -> Result<()> {
        let input = read_input(self.input.as_deref())?;
        let aas = Aas::read(&input.bytes).with_context(|| format!("cannot read {}", input.name))?;
        let start = match (&self.start, &self.input) {
            (Some(s), _) => point(s, "--start")?,
            (None, Some(p)) if p.as_os_str() != "-" => {
                let (s, from) = start_beside(p).with_context(|| {
                    format!(
                        "no player start: neither {} nor {} has an info_player_start; give --start X,Y,Z",
                        p.with_extension("bsp").display(),
                        p.with_extension("map").display()
                    )
                })?;
                status.verbose(1, format_args!("Player start from {}", from.display()));
                s
            }
            _ => bail!("the .aas came from stdin: give the player start with --start X,Y,Z"),
        };
        let goal = self.goal.as_deref().map(|g| point(g, "--goal")).transpose()?;
        status.line(format_args!(
            "{}: {} areas, {} reachabilities, {} nodes, {} clusters",
            input.name,
            aas.areas.len().saturating_sub(1),
            aas.reach.len(),
            aas.nodes.len().saturating_sub(1),
            aas.clusters.len().saturating_sub(1)
        ));
        let r = aas::analyse(&aas, start)?;
        let mut text = r.lines(self.islands).join("\n");
        text.push('\n');
        if let Some(g) = goal {
            match r.route_to(&aas, g) {
                Some(route) => text.push_str(&format!(
                    "Goal ({:.0} {:.0} {:.0}): area {}, reached by a route of {:.0} units ({} moves)\n",
                    g.x, g.y, g.z, route.area, route.length, route.hops
                )),
                None => text.push_str(&format!("Goal ({:.0} {:.0} {:.0}): not reached\n", g.x, g.y, g.z)),
            }
        }
        let out = Output::new(self.output.as_deref());
        out.write(text.as_bytes())?;
        Ok(())
    }
}
