//! `quarry`: the command line of Quarry. Subcommands follow the thesis's tools
//! (chapter 4): `dxf2points` / `ascii2points` -> `points2tss` -> `tss2map` (and
//! `tss2tets`, the solid's tetrahedra), plus
//! `convert` for the whole path and `demo` for the built-in pit.
//!
//! Unix conventions (thesis 4.1): input from a file or stdin, output to `--output`
//! or stdout, status lines and a progress bar on stderr, non-zero exit on error.

mod commands;
mod files;
mod status;

use clap::{Parser, Subcommand};
use commands::aasinfo::AasInfo;
use commands::convert::Convert;
use commands::demo::Demo;
use commands::geometryinfo::GeometryInfo;
use commands::maphints::MapHints;
use commands::points::ToPoints;
use commands::points2tss::Points2Tss;
use commands::tss2map::Tss2Map;
use commands::tss2rmat::Tss2Rmat;
use commands::tss2tets::Tss2Tets;
use status::Status;
use std::process::ExitCode;

/// Mine and pit survey data to game levels (Quake III .map, Torque).
#[derive(Parser, Debug)]
#[command(name = "quarry", version, about, propagate_version = true)]
struct Cli {
    /// More status on stderr: `-v` what was chosen and the stage times, `-vv` the
    /// stages' inner counts, `-vvv` every detail (thesis 4.3).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Extract the points of DXF (or any readable) files into a .points file.
    #[command(name = "dxf2points")]
    Dxf2points(ToPoints),
    /// Extract the points of ASCII point (or any readable) files into a .points file.
    #[command(name = "ascii2points")]
    Ascii2points(ToPoints),
    /// Triangulate points into a thin-surface solid (.tss): 2.5D for terrain, 3D for closed workings.
    #[command(name = "points2tss")]
    Points2tss(Points2Tss),
    /// Turn a surface (.tss, PLY, OBJ, STL, DXF faces) into a Quake III map or a Torque package.
    #[command(name = "tss2map")]
    Tss2map(Tss2Map),
    /// Fill a closed surface with tetrahedra (quality-refined, TetGen's -q): VTK or TetGen .node/.ele.
    #[command(name = "tss2tets")]
    Tss2tets(Tss2Tets),
    /// Measure a surface (or points, reconstructed): points, faces, dimensions, area,
    /// closed volume; `--repair` first; text or `--json`.
    #[command(name = "geometryinfo")]
    Geometryinfo(GeometryInfo),
    /// The reduced medial axis of a closed surface (nodes and segments) as .rmat, OBJ or PLY.
    #[command(name = "tss2rmat")]
    Tss2rmat(Tss2Rmat),
    /// Add hint brushes at the volumetric thresholds of a closed surface to its .map.
    #[command(name = "maphints")]
    Maphints(MapHints),
    /// The whole path: survey files to a level, with figures and timings.
    #[command(name = "convert")]
    Convert(Convert),
    /// What a bot reaches in a compiled level's navigation (bspc's .aas) from the player start.
    #[command(name = "aasinfo")]
    Aasinfo(AasInfo),
    /// Write a built-in demo (the benched pit, or the tunnel network) as an ASCII point file.
    #[command(name = "demo")]
    Demo(Demo),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let tool = match &cli.command {
        Command::Dxf2points(_) => "dxf2points",
        Command::Ascii2points(_) => "ascii2points",
        Command::Points2tss(_) => "points2tss",
        Command::Tss2map(_) => "tss2map",
        Command::Tss2tets(_) => "tss2tets",
        Command::Geometryinfo(_) => "geometryinfo",
        Command::Tss2rmat(_) => "tss2rmat",
        Command::Maphints(_) => "maphints",
        Command::Convert(_) => "convert",
        Command::Demo(_) => "demo",
        Command::Aasinfo(_) => "aasinfo",
    };
    let mut status = Status::new(tool).with_verbosity(cli.verbose.min(3));
    let result = match &cli.command {
        Command::Dxf2points(c) | Command::Ascii2points(c) => c.run(&mut status),
        Command::Points2tss(c) => c.run(&mut status),
        Command::Tss2map(c) => c.run(&mut status),
        Command::Tss2tets(c) => c.run(&mut status),
        Command::Geometryinfo(c) => c.run(&mut status),
        Command::Tss2rmat(c) => c.run(&mut status),
        Command::Maphints(c) => c.run(&mut status),
        Command::Convert(c) => c.run(&mut status),
        Command::Demo(c) => c.run(&mut status),
        Command::Aasinfo(c) => c.run(&mut status),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            status.error(&e);
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn options_parse() {
        let cli = Cli::try_parse_from([
            "quarry",
            "tss2map",
            "--offset",
            "@0.2",
            "--intrude",
            "-o",
            "a.map",
            "a.tss",
        ]);
        assert!(cli.is_ok(), "{cli:?}");
        let bad = Cli::try_parse_from(["quarry", "tss2map", "--intrude", "--extrude"]);
        assert!(bad.is_err());
        let bad = Cli::try_parse_from(["quarry", "points2tss", "--max-edge", "@x"]);
        assert!(bad.is_err());
        let ok = Cli::try_parse_from(["quarry", "points2tss", "--max-edge", "none"]);
        assert!(ok.is_ok());
        // k-d regions: sizes, the three distributed steps, and what cannot go together.
        for args in [
            &["points2tss", "--regions", "auto", "a.xyz"][..],
            &["points2tss", "--regions", "100000", "a.xyz"],
            &["points2tss", "--plan", "dir", "--margin", "2", "a.xyz"],
            &["points2tss", "--region", "dir", "3"],
            &["points2tss", "--merge", "dir", "-o", "a.tss"],
            &["convert", "--regions", "off", "-o", "a.map", "a.xyz"],
        ] {
            let cli = Cli::try_parse_from(std::iter::once("quarry").chain(args.iter().copied()));
            assert!(cli.is_ok(), "{args:?}: {cli:?}");
        }
        for args in [
            &["points2tss", "--regions", "10", "a.xyz"][..],
            &["points2tss", "--regions", "many", "a.xyz"],
            &["points2tss", "--region", "dir"],
            &["points2tss", "--region", "dir", "3", "a.xyz"],
            &["points2tss", "--plan", "dir", "--merge", "dir"],
            &["points2tss", "--margin", "2", "a.xyz"],
            &["points2tss", "--plan", "dir", "--margin", "-1", "a.xyz"],
        ] {
            let cli = Cli::try_parse_from(std::iter::once("quarry").chain(args.iter().copied()));
            assert!(cli.is_err(), "{args:?} was accepted");
        }
    }
}
