//! The levels Quarry writes, compiled by the real q3map2 and played in a real Quake III
//! engine: `../shared/tools/q3map2/compile.sh` (bsp `-meta`, then `-vis -fast` and
//! `-light -fast`) and `../shared/tools/engine/load.sh` (ioquake3's dedicated server
//! with OpenArena's data, bot navigation built by bspc, a bot added). Their READMEs say
//! what they judge. Each corpus level (../shared/data, default settings) and each case
//! folder (tests/cases) must compile with no leak and no degenerate, mirrored or
//! duplicate plane, q3map2 must count as many world brushes as were written (the header's
//! counts of prisms, hull, bspc's plane reserve and bots' floor adding up to them), and the
//! level must load with the bot spawned. Where a tool cannot run here (exit 3) the test
//! says so on stderr and skips; a level that cannot pass today is a named known defect.
//!
//! Two tests: [`small_levels_compile_in_q3map2_and_load_with_the_bot_spawned`] runs in CI
//! (the [`LEAN`] levels: seconds of CPU each, bsp, vis and light), and
//! [`every_level_compiles_in_q3map2_and_loads_with_the_bot_spawned`], behind `#[ignore]`,
//! every corpus level and case folder (minutes; `scripts/q3map2-engine.sh` runs it in a
//! release build, one level at a time). Every level gets bsp, vis and light. Each stage
//! runs under a CPU-time limit ([`STAGE_CPU_LIMIT`], [`BSPC_CPU_LIMIT`], `ulimit -t`), not
//! a wall-clock one, so a loaded machine gives the verdict of a quiet one, and a level
//! whose bsp + vis + light take more than [`BUDGET_CPU_S`] of CPU fails. The figures
//! (CPU seconds of every stage) go to stderr (run with `--nocapture`) and, one line a
//! level as it finishes, to `levels.log` in the test's scratch folder; docs/benchmarks.md
//! has them.

#![allow(clippy::unwrap_used)] // test helpers: a failure should stop the test

mod common;

use common::data;
use quarry_core::bsp::aas::{Aas, Reached, analyse};
use quarry_core::pipeline::{ConvertOptions, Input, convert};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

const TOOLS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/tools");

/// Corpus files that make a level with the default settings (a `.dtm` brings its
/// `.str`). The pit scan (155,300 brushes) and the bunny (56,178) are compiled by
/// scripts/compare/q3compile.sh, not here: q3map2's bsp alone takes minutes to hours.
const CORPUS: &[&str] = &[
    "dxf/kirra_pitshell_3dface_r2000.dxf",
    "mesh/kirra_pitshell_cloudcompare.obj",
    "dxf/kirra_pitshell_contours_r12.dxf",
    "dxf/jscad_sphere_r12_3dface.dxf",
    "dxf/ezdxf_uncommon_mesh_polyface_r2018.dxf",
    "dxf/dxfrs_diamond-bin.dxf",
    "dxf/ezdxf_3dface_r2018.dxf",
    "dxf/ezdxf_Leica_Disto_S910_r12_points.dxf",
    "dxf/ezdxf_cc_dxflib_r12.dxf",
    "dxf/ezdxf_minimal_r10_3dface.dxf",
    "dxf/jscad_pyramid-base_polygonmesh_r2000.dxf",
    "dxf/kirra_holes_3dpolyline_r12_duphandles.dxf",
    "mesh/trimesh_busted.STL",
    "points/pdal_1.2-with-color.las",
    "points/pdal_4_6_crop.las",
    "points/pdal_autzen_bmx_2010_pf7.las",
    "points/pdal_gdal_grid_terrain.xyz",
    "points/pdal_simple.laz",
    "points/pdal_test1_4_pf6.las",
    "surpac/mka_pd_stg4_202406_v1.dtm",
    "surpac/test310binary.str",
    "surpac/test310text.str",
];

/// The levels the CI test compiles and loads: the small corpus levels (under 100 brushes,
/// a second or two of q3map2 CPU each, bsp, vis and light), one of each reader's shapes.
const LEAN: &[&str] = &[
    "jscad_sphere_r12_3dface",
    "ezdxf_uncommon_mesh_polyface_r2018",
    "dxfrs_diamond-bin",
    "ezdxf_cc_dxflib_r12",
    "ezdxf_minimal_r10_3dface",
    "ezdxf_leica_disto_s910_r12_points",
];

/// Levels that cannot pass today, with the reason. When one is fixed, take it off this
/// list: the test fails until the list is exact. Verdicts are by CPU time now (see
/// [`STAGE_CPU_LIMIT`]), so a loaded machine no longer decides them. "21:09 run" marks the
/// entries the CPU-judged run of 2026-12-16 21:09-21:50 UTC measured (18 of the 24 levels;
/// docs/benchmarks.md); the rest keep the reason of the wall-clock run of 15:58 UTC. The
/// pits and terrains the bots' floor (solid::botclip, `auto` by default) fixed left the
/// list on 2026-12-17 (bspc in 0.1-6 s of CPU, no warnings, the bot spawned:
/// scripts/compare/botfloor.sh, docs/benchmarks.md), measured one level at a time, not in
/// a run of this test; the extruded ones the bots' floor in layers (solid::botlayers)
/// fixed (kirra_holes, trimesh_busted, case-demo-pit-40-extrude-scaled) left it the same
/// way at 05:30 (bspc 0.5-4.1 s, no warnings, the bot spawned).
const KNOWN_DEFECTS: &[(&str, &str)] = &[
    // None since 2026-12-17 09:30: ezdxf_3dface_r2018 ("ERROR: AAS_MAX_PLANES = 350": bspc's
    // AAS_GetPlane never hashes a negative axial plane, so its 94 axial ledges on 68
    // planes overflowed the table) gets bspc's plane reserve (solid::reserve: 20 hidden
    // prisms, bspc stores 708 planes, no warning), and jscad_pyramid-base_polygonmesh_r2000
    // (no grounded bot area within 8,192 units under the start: its stacked plates all
    // face down, so the bots' floor in layers saw one stretch of air down to the hull's
    // floor) gets a floor on each plate's prism (solid::botlayers).
];

/// Levels whose bot navigation bspc builds with warnings, and how many (load.sh's
/// `aas_warnings`); every other level must build it with none.
/// jscad_sphere: "AAS_SplitFace: tiny back face" and similar from the sphere's slivers.
/// test310text and test310binary: 8 each (27 brushes, no bots' floor; 2026-12-17 02:45,
/// scripts/compare/botfloor.sh, both with the bot spawned).
const BSPC_WARNINGS: &[(&str, usize)] =
    &[("jscad_sphere_r12_3dface", 8), ("test310text", 8), ("test310binary", 8)];

/// The sky shader the levels name, as OpenArena's `scripts/oasky.shader` defines it
/// (the lines q3map2 reads). compile.sh's minimal game folder has only
/// `skies/toxicsky`, which OpenArena lacks; the test compiles with a copy of that
/// folder that also has this one, so the sky is a sky (and lights the level) as in
/// the game.
const SKY_SHADER: &str = "// skies/xtoxicsky_dm9 as OpenArena 0.8.8 defines it (pak0.pk3 scripts/oasky.shader)\n\
textures/skies/xtoxicsky_dm9\n{\n\tsurfaceparm noimpact\n\tsurfaceparm nolightmap\n\tsurfaceparm nomarks\n\
\tsurfaceparm sky\n\tq3map_surfacelight 100\n\tq3map_globaltexture\n\tq3map_sun 1 1 1 32 45 45\n\tskyParms full 512 -\n}\n";

/// The bots' floor's shader (solid::botclip), as Quake III and OpenArena 0.8.8 define it
/// (pak0.pk3 scripts/common.shader); compile.sh's minimal game folder lacks it, and
/// without it q3map2 would make the floor solid.
const BOTCLIP_SHADER: &str = "// common/botclip as OpenArena 0.8.8 defines it (pak0.pk3 scripts/common.shader)\n\
textures/common/botclip\n{\n\tsurfaceparm nodraw\n\tsurfaceparm nolightmap\n\tsurfaceparm nonsolid\n\
\tsurfaceparm trans\n\tsurfaceparm nomarks\n\tsurfaceparm noimpact\n\tsurfaceparm botclip\n}\n";

/// One level to compile.
struct Job {
    name: String,
    inputs: Vec<Input>,
    opts: ConvertOptions,
}

/// What came of it.
#[derive(Debug, Default)]
struct Outcome {
    brushes: usize,
    compile: BTreeMap<String, String>,
    compile_rc: i32,
    /// CPU seconds of the whole compile (bsp, vis and light, every thread).
    compile_cpu: Option<f64>,
    /// CPU seconds of each stage (bsp, vis, light, bspc).
    cpu: BTreeMap<String, f64>,
    load: BTreeMap<String, String>,
    load_rc: i32,
    /// What a bot reaches from the player start in the .aas bspc built (bsp::aas).
    reach: Option<Result<Reached, String>>,
    /// Why it fails, if it does.
    failure: Option<String>,
}

/// `key=value` pairs of a tool's one-line report (a quoted value may hold spaces).
fn figures(line: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut rest = line.trim();
    while let Some(eq) = rest.find('=') {
        let key = rest[..eq].rsplit(' ').next().unwrap().to_string();
        let tail = &rest[eq + 1..];
        let (value, next) = if let Some(q) = tail.strip_prefix('"') {
            let end = q.find('"').unwrap_or(q.len());
            (q[..end].to_string(), q.get(end + 1..).unwrap_or(""))
        } else {
            let end = tail.find(' ').unwrap_or(tail.len());
            (tail[..end].to_string(), &tail[end..])
        };
        out.insert(key, value);
        rest = next;
    }
    out
}

/// CPU seconds (user + system, every thread) a q3map2 stage or bspc may take before the
/// kernel stops it (`ulimit -t`, RLIMIT_CPU): the limit that gives the same verdict on a
/// quiet and on a loaded machine. Generous: the budget is judged on the measured figures.
const STAGE_CPU_LIMIT: u32 = 150;

/// The same for bspc building the bot navigation (the pit shell's takes about 145 s).
const BSPC_CPU_LIMIT: u32 = 400;

/// Wall seconds a stage may take at all, only so that a hung tool ends: this many times its
/// CPU limit (a machine at load 20 stretches wall time about tenfold).
const WALL_PER_CPU: u32 = 20;

/// The compile budget of issue 6: bsp, vis and light of a corpus level in CPU seconds.
const BUDGET_CPU_S: f64 = 30.0;

/// A tool run under [`STAGE_CPU_LIMIT`]-style limits: `ulimit -t`, then one line
/// `STAGE user sys rc` (bash's `times` of the child) appended to `$QUARRY_CPU_LOG`.
/// `stage` is a shell expression for the stage's name from the tool's arguments.
fn cpu_shim(real: &Path, stage: &str, limit: u32, after: &str) -> String {
    format!(
        "#!/usr/bin/env bash\n# {real} under a CPU-time limit; its CPU seconds appended to $QUARRY_CPU_LOG\n\
         {stage}\n( ulimit -S -t \"${{QUARRY_CPU_LIMIT:-{limit}}}\"; exec \"{real}\" \"$@\" ); rc=$?\n\
         tf=$(mktemp); times >\"$tf\"; t=$(tail -1 \"$tf\"); rm -f \"$tf\"\n{after}\n\
         [ -n \"${{QUARRY_CPU_LOG:-}}\" ] && echo \"$stage $t $rc\" >>\"$QUARRY_CPU_LOG\"\nexit $rc\n",
        real = real.display()
    )
}

fn write_script(path: &Path, text: &str) {
    use std::os::unix::fs::PermissionsExt;
    let _ = std::fs::remove_file(path);
    std::fs::write(path, text).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A copy of compile.sh's folder (the script and the game folder) whose sky shaders
/// include [`SKY_SHADER`] and whose `q3map2` is the real one under a CPU limit
/// ([`cpu_shim`]).
fn compile_tools(scratch: &Path) -> Option<PathBuf> {
    let src = Path::new(TOOLS).join("q3map2");
    if !src.join("compile.sh").is_file() {
        eprintln!("skipped: no q3map2 here ({} is absent)", src.display());
        return None;
    }
    let dir = scratch.join("q3map2");
    let scripts = dir.join("baseq3/scripts");
    std::fs::create_dir_all(&scripts).unwrap();
    std::fs::copy(src.join("compile.sh"), dir.join("compile.sh")).unwrap();
    let stage =
        "stage=bsp; for a in \"$@\"; do case $a in -vis) stage=vis;; -light) stage=light;; esac; done";
    write_script(&dir.join("q3map2"), &cpu_shim(&src.join("q3map2"), stage, STAGE_CPU_LIMIT, ""));
    for f in std::fs::read_dir(src.join("baseq3/scripts")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, scripts.join(f.file_name().unwrap())).unwrap();
    }
    std::fs::write(scripts.join("quarry_sky.shader"), SKY_SHADER).unwrap();
    std::fs::write(scripts.join("quarry_botclip.shader"), BOTCLIP_SHADER).unwrap();
    let list = std::fs::read_to_string(scripts.join("shaderlist.txt")).unwrap();
    std::fs::write(
        scripts.join("shaderlist.txt"),
        format!("{}\nquarry_sky\nquarry_botclip\n", list.trim_end()),
    )
    .unwrap();
    Some(dir)
}

/// bspc under [`BSPC_CPU_LIMIT`] ([`cpu_shim`]), for load.sh's `BSPC`; it also copies the
/// .aas it built to `$QUARRY_AAS_OUT`, so a second load can be given it, and bspc's log
/// (load.sh's `bspc.log` in the folder it runs bspc in) beside it, for its warnings.
fn bspc_tool(scratch: &Path) -> Option<PathBuf> {
    let real = Path::new(TOOLS).join("engine/bspc");
    if !real.is_file() {
        return None;
    }
    let shim = scratch.join("bspc");
    let after = "for a in \"$@\"; do case $a in *.bsp) [ -n \"${QUARRY_AAS_OUT:-}\" ] && [ -s \"${a%.*}.aas\" ] && cp \"${a%.*}.aas\" \"$QUARRY_AAS_OUT\";; esac; done\n\
        [ -n \"${QUARRY_AAS_OUT:-}\" ] && [ -f bspc.log ] && cp bspc.log \"${QUARRY_AAS_OUT%.aas}.bspc.log\"";
    write_script(&shim, &cpu_shim(&real, "stage=bspc", BSPC_CPU_LIMIT, after));
    Some(shim)
}

/// The CPU seconds of each stage in a [`cpu_shim`] log, and the stages the limit stopped
/// (exit status 152, SIGXCPU at the soft limit, or 137, SIGKILL at the hard one).
fn stage_cpu(log: &Path) -> (BTreeMap<String, f64>, Vec<String>) {
    let mut cpu = BTreeMap::new();
    let mut cut = Vec::new();
    let secs = |t: &str| {
        let (m, s) = t.strip_suffix('s')?.split_once('m')?;
        Some(m.parse::<f64>().ok()? * 60.0 + s.parse::<f64>().ok()?)
    };
    for l in std::fs::read_to_string(log).unwrap_or_default().lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if let [stage, user, sys, rc] = w[..] {
            let t = secs(user).unwrap_or(0.0) + secs(sys).unwrap_or(0.0);
            *cpu.entry(stage.to_string()).or_insert(0.0) += t;
            if rc == "152" || rc == "137" {
                cut.push(stage.to_string());
            }
        }
    }
    (cpu, cut)
}

/// The brush counts of a .map's first line (write::quake3): `// Quarry level: N brushes
/// (P prisms detail, H hull structural[, R hidden prisms of bspc's plane reserve][; ...
/// the bots' floor of B botclip brushes])`.
#[derive(Debug, Default, PartialEq)]
struct Header {
    total: usize,
    prisms: usize,
    hull: usize,
    reserve: usize,
    botclip: usize,
}

impl Header {
    fn read(text: &str) -> Header {
        let line = text.lines().next().unwrap_or("");
        let before = |tag: &str| {
            let at = line.find(tag)?;
            line[..at].rsplit([' ', '(']).next()?.parse().ok()
        };
        Header {
            total: before(" brushes (").unwrap_or(0),
            prisms: before(" prisms detail").unwrap_or(0),
            hull: before(" hull structural").unwrap_or(0),
            reserve: before(" hidden prisms of bspc's plane reserve").unwrap_or(0),
            botclip: before(" botclip brushes").unwrap_or(0),
        }
    }
}

fn run_tool(cmd: &mut Command) -> (i32, String) {
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let line = text.lines().last().unwrap_or("").to_string();
    (out.status.code().unwrap_or(-1), line)
}

/// The tools a level is compiled and loaded with.
struct Tools {
    /// compile.sh's folder ([`compile_tools`]).
    q3map2: PathBuf,
    /// load.sh's folder, if the engine is here.
    engine: Option<PathBuf>,
    /// bspc under its CPU limit ([`bspc_tool`]).
    bspc: Option<PathBuf>,
}

fn compile_and_load(job: &Job, dir: &Path, tools: &Tools) -> Outcome {
    let mut o = Outcome::default();
    let products = match convert(&job.inputs, &job.opts, &mut quarry_core::NoProgress) {
        Ok(p) => p,
        Err(e) => {
            o.failure = Some(format!("makes no level: {e}"));
            return o;
        }
    };
    let text = std::str::from_utf8(&products.map).unwrap();
    // q3map2 counts worldspawn's brushes: the level's hull, bspc's plane reserve
    // (solid::reserve, hidden detail prisms) and, with a bots' floor (solid::botclip), the
    // floor; the surface's brushes are then in a func_pendulum.
    let parsed = quarry_core::write::quake3::parse_map(text).unwrap();
    o.brushes = parsed.worldspawn().map_or(0, |w| w.brushes.len());
    // The header's counts must add up to what was written, the reserve's prisms apart
    // from the surface's and the hull's.
    let head = Header::read(text);
    let world = head.hull + head.reserve + head.botclip + if head.botclip == 0 { head.prisms } else { 0 };
    if head.total != head.prisms + head.hull + head.reserve
        || parsed.brush_count() != head.total + head.botclip
        || o.brushes != world
    {
        o.failure = Some(format!(
            "the header says {head:?}; the file has {} brushes, {} in worldspawn",
            parsed.brush_count(),
            o.brushes
        ));
        return o;
    }
    let start = parsed.entities.iter().find(|e| e.classname() == Some("info_player_start")).and_then(|e| {
        let v: Vec<f64> = e.get("origin")?.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        (v.len() == 3).then(|| quarry_core::DVec3::new(v[0], v[1], v[2]))
    });
    let map = dir.join(format!("{}.map", job.name));
    std::fs::write(&map, &products.map).unwrap();
    let cpu_log = map.with_extension("cpu");
    let _ = std::fs::remove_file(&cpu_log);
    let cpu_log_s = cpu_log.to_str().unwrap();
    // Every stage under its CPU limit (the shim's `ulimit -t`); the wall limits only end a
    // hung tool.
    let wall = (STAGE_CPU_LIMIT * WALL_PER_CPU).to_string();
    let (rc, line) = run_tool(
        Command::new(tools.q3map2.join("compile.sh"))
            .args([map.as_os_str(), "--vis".as_ref(), "--light".as_ref()])
            .env("Q3_TIMEOUT", &wall)
            .env("QUARRY_CPU_LOG", cpu_log_s),
    );
    o.compile_rc = rc;
    o.compile = figures(&line);
    let (cpu, cut) = stage_cpu(&cpu_log);
    o.compile_cpu = Some(["bsp", "vis", "light"].iter().filter_map(|s| cpu.get(*s)).sum());
    o.cpu = cpu;
    if let Some(stage) = cut.first() {
        o.failure = Some(format!("q3map2's {stage} over its limit of {STAGE_CPU_LIMIT} s of CPU: {line}"));
        return o;
    }
    if rc != 0 {
        o.failure = Some(format!("q3map2 (exit {rc}): {line}"));
        return o;
    }
    let world: usize = o.compile.get("world_brushes").and_then(|v| v.parse().ok()).unwrap_or(0);
    if world != o.brushes {
        o.failure = Some(format!("q3map2 counts {world} world brushes, {} were written", o.brushes));
        return o;
    }
    let total = o.compile_cpu.unwrap_or(0.0);
    let Some(engine) = &tools.engine else {
        if total > BUDGET_CPU_S {
            o.failure =
                Some(format!("bsp+vis+light took {total:.1} s of CPU, over the budget of {BUDGET_CPU_S} s"));
        }
        return o;
    };
    let bsp = map.with_extension("bsp");
    let aas = map.with_extension("aas");
    let _ = std::fs::remove_file(&aas);
    let load = |secs: &str| {
        let mut c = Command::new(engine.join("load.sh"));
        c.arg(&bsp).arg(secs).env("QUARRY_CPU_LOG", cpu_log_s).env("QUARRY_AAS_OUT", &aas);
        c.env("Q3_BSPC_TIMEOUT", (BSPC_CPU_LIMIT * WALL_PER_CPU).to_string());
        if let Some(b) = &tools.bspc {
            c.env("BSPC", b);
        }
        run_tool(&mut c)
    };
    let (mut rc, mut line) = load("10");
    o.load = figures(&line);
    // The engine runs for wall seconds: on a loaded machine it may not have finished
    // loading in them. Once more for longer, given the .aas bspc built (no second bspc run).
    let slow = |l: &BTreeMap<String, String>| {
        l.get("first_error").is_some_and(|e| e.contains("map not loaded after") || e.contains("no 'map:"))
    };
    if rc == 1 && slow(&o.load) && aas.is_file() {
        let first = o.load.clone();
        (rc, line) = load("40");
        o.load = figures(&line);
        for k in ["aas", "aas_areas", "aas_reach", "aas_warnings"] {
            if let Some(v) = first.get(k) {
                o.load.insert(k.to_string(), v.clone());
            }
        }
    }
    o.load_rc = rc;
    // The bots' reach in the .aas bspc built, from the player start.
    if let (Ok(bytes), Some(start)) = (std::fs::read(&aas), start) {
        o.reach = Some(
            Aas::read(&bytes)
                .map_err(|e| e.to_string())
                .and_then(|a| analyse(&a, start).map_err(|e| e.to_string())),
        );
    }
    let _ = std::fs::remove_file(&aas);
    let (cpu, cut) = stage_cpu(&cpu_log);
    o.cpu = cpu;
    if rc == 3 {
        return o;
    }
    if cut.iter().any(|s| s == "bspc") {
        o.failure = Some(format!("bspc over its limit of {BSPC_CPU_LIMIT} s of CPU, no .aas: {line}"));
    } else if rc != 0 {
        o.failure = Some(format!("engine (exit {rc}): {line}"));
    } else if !matches!(o.load.get("aas").map(String::as_str), Some("built" | "given")) {
        o.failure = Some(format!("bspc built no bot navigation (.aas): {line}"));
    } else if o.load.get("bot").map(String::as_str) != Some("spawned") {
        o.failure = Some(format!("the bot did not spawn: {line}"));
    } else if o.load.get("oa_missing_shaders").map(String::as_str) != Some("0") {
        o.failure = Some(format!("OpenArena lacks a shader the level uses: {line}"));
    } else if total > BUDGET_CPU_S {
        o.failure =
            Some(format!("bsp+vis+light took {total:.1} s of CPU, over the budget of {BUDGET_CPU_S} s"));
    } else {
        let want = BSPC_WARNINGS.iter().find(|(n, _)| *n == job.name).map_or(0, |(_, w)| *w);
        let got: usize = o.load.get("aas_warnings").and_then(|v| v.parse().ok()).unwrap_or(0);
        if got != want {
            o.failure =
                Some(format!("bspc printed {got} warnings building the .aas, {want} expected: {line}"));
        } else {
            o.failure = reach_failure(&job.name, o.reach.as_ref());
        }
    }
    o
}

/// The least share of a level's floor (plan area of its grounded bot areas' ground
/// faces) a bot must reach from the player start with the travel bots use by default
/// (`bsp::aas::analyse`): every level measured (docs/benchmarks.md, "Where the bots
/// can go") reaches 95 % or more but those of [`LOW_REACH`].
const REACH_MIN: f64 = 0.95;

/// Levels whose bots reach less than [`REACH_MIN`] of the floor today, the share they
/// reach at least, and why.
/// The lean levels (under 128 brushes, so no bots' floor: bspc works on the prisms) were
/// measured by this test at 05:44 UTC; the unreached floor there is the surface's tops and
/// ledges over rises of 54 units or more (diamond: its top, 2,976 units up).
/// The others measured 2026-12-17 05:30 UTC (scripts/compare/botfloor.sh, `quarry aasinfo`), not in a
/// run of this test. In each the frontier is a rise of two or more 18-unit steps between
/// neighbouring cells of the bots' floor (solid::botclip): 36 units is past bspc's
/// `phys_maxbarrier` (33; `phys_maxstep` is 19), so a bot walks down everywhere but up only
/// where the floor rises one step a cell (about 16 degrees at 64-unit cells).
const LOW_REACH: &[(&str, f64, &str)] = &[
    (
        "ezdxf_uncommon_mesh_polyface_r2018",
        0.34,
        "34.1 % of the floor, 31 of 49 grounded areas: rises of 54-84 units",
    ),
    (
        "dxfrs_diamond-bin",
        0.81,
        "81.9 % of the floor: its top, 2,976 units above the floor round it, is out of reach",
    ),
    ("ezdxf_leica_disto_s910_r12_points", 0.94, "94.2 % of the floor: ledges 138-330 units up"),
    (
        "case-demo-pit-40",
        0.02,
        "2.1 % of the floor (32 of 2,034 grounded areas): the start is at the pit's bottom and every bench face \
         and the ramp rise 36-126 units a cell",
    ),
    (
        "kirra_pitshell_contours_r12",
        0.88,
        "88.6 % of the floor, 54 % of the grounded areas: steps of 36-380 units",
    ),
    (
        "pdal_1.2-with-color",
        0.52,
        "52.9 % of the floor (2,048-unit cells on a 93,000 x 128,000-unit plan: the terrain rises 36-2,000 units a cell)",
    ),
    // Measured by this test's full run, 2026-12-17 07:05 UTC (the frontiers not analysed yet).
    ("pdal_simple", 0.52, "52.9 % of the floor, 1,016 of 2,409 grounded areas (the same survey as pdal_1.2)"),
    ("pdal_gdal_grid_terrain", 0.019, "2.0 % of the floor, 34 of 1,425 grounded areas"),
    (
        "mka_pd_stg4_202406_v1",
        0.19,
        "19.2 % of the floor, 76 of 2,930 grounded areas (bot navigation since `auto` fits bspc's brush sides)",
    ),
    (
        "kirra_holes_3dpolyline_r12_duphandles",
        0.94,
        "94.8 % of the floor, 370 of 463 grounded areas (layered floor)",
    ),
    ("trimesh_busted", 0.78, "78.7 % of the floor, 16 of 22 grounded areas (layered floor)"),
    // Measured 2026-12-17 09:15 UTC (bspc and `quarry aasinfo` on the level of this test's
    // options): ezdxf_3dface with bspc's plane reserve, the pyramid with the layered floor
    // on each plate's prism.
    (
        "ezdxf_3dface_r2018",
        0.89,
        "89.8 % of the floor, 5 of 32 grounded areas: 27 islands of one area each, the 3DFACE plates' tops \
         (floor at -6,301), which a bot walks off (52 walk-off-ledge reachabilities, 6 walks) but never onto",
    ),
    (
        "jscad_pyramid-base_polygonmesh_r2000",
        0.88,
        "88.3 % of the floor, 43 of 61 grounded areas: the start falls 2,284 units onto a plate; the largest \
         unreached island (15 areas) is on the sloped faces' prisms at 4,521-7,921 units, over the plate it lands on",
    ),
];

/// Why a level's bot navigation fails the reach check, if it does.
fn reach_failure(name: &str, reach: Option<&Result<Reached, String>>) -> Option<String> {
    let r = match reach {
        None => return Some("no .aas or no player start to analyse".into()),
        Some(Err(e)) => return Some(format!("the .aas: {e}")),
        Some(Ok(r)) => r,
    };
    let min = LOW_REACH.iter().find(|(n, ..)| *n == name).map_or(REACH_MIN, |(_, m, _)| *m);
    let got = r.floor_fraction();
    (got < min).then(|| {
        format!(
            "a bot reaches {:.1} % of the floor from the start, under {:.0} %: {}",
            100.0 * got,
            100.0 * min,
            r.lines(3).join("; ")
        )
    })
}

/// The case folders' inputs and options, as tests/cases.rs reads them.
fn case_jobs() -> Vec<Job> {
    #[derive(serde::Deserialize)]
    struct Case {
        input: String,
        #[serde(default)]
        options: toml::Table,
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/cases");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("case.toml").is_file())
        .collect();
    dirs.sort();
    dirs.iter()
        .map(|d| {
            let case: Case = toml::from_str(&std::fs::read_to_string(d.join("case.toml")).unwrap()).unwrap();
            let name = d.file_name().unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(d.join(&case.input)).unwrap();
            Job {
                name: format!("case-{name}"),
                inputs: vec![Input::new(case.input.clone(), bytes)],
                opts: case.options.try_into().unwrap(),
            }
        })
        .collect()
}

fn corpus_jobs() -> Option<Vec<Job>> {
    let mut jobs = Vec::new();
    for rel in CORPUS {
        let bytes = data(rel)?;
        let file = rel.rsplit('/').next().unwrap().to_string();
        let mut inputs = vec![Input::new(file.clone(), bytes)];
        if rel.ends_with(".dtm") {
            let strings = rel.replace(".dtm", ".str");
            inputs.push(Input::new(strings.rsplit('/').next().unwrap().to_string(), data(&strings)?));
        }
        let name = file.rsplit_once('.').map_or(file.as_str(), |(s, _)| s).to_lowercase();
        jobs.push(Job { name, inputs, opts: ConvertOptions::default() });
    }
    Some(jobs)
}

#[test]
fn small_levels_compile_in_q3map2_and_load_with_the_bot_spawned() {
    compile_levels(Some(LEAN));
}

#[test]
#[ignore = "minutes on 2 cores: scripts/q3map2-engine.sh (cargo test --release -p quarry-core --test q3map2_engine -- --ignored --nocapture)"]
fn every_level_compiles_in_q3map2_and_loads_with_the_bot_spawned() {
    compile_levels(None);
}

/// Compiles and loads the levels (`only` those named, else all) and checks the outcomes
/// against [`KNOWN_DEFECTS`] and [`BSPC_WARNINGS`].
fn compile_levels(only: Option<&[&str]>) {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join(if only.is_some() {
        "q3map2_lean"
    } else {
        "q3map2_engine"
    });
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).unwrap();
    let Some(tools) = compile_tools(&scratch) else { return };
    // Can q3map2 run here at all? (exit 3: no.)
    let (rc, line) = run_tool(&mut Command::new(tools.join("compile.sh")));
    if rc == 3 && line.contains("cannot run") {
        eprintln!("skipped: {line}");
        return;
    }
    let engine_dir = Path::new(TOOLS).join("engine");
    let engine = engine_dir.join("load.sh").is_file().then(|| engine_dir.clone());
    if engine.is_none() {
        eprintln!("the engine is absent ({}): levels are compiled, not loaded", engine_dir.display());
    }
    let mut tools = Tools { q3map2: tools, engine, bspc: bspc_tool(&scratch) };
    let mut jobs = if only.is_some() { Vec::new() } else { case_jobs() };
    match corpus_jobs() {
        Some(j) => jobs.extend(j),
        None if only.is_some() => {
            eprintln!("skipped: ../shared/data is absent");
            return;
        }
        None => eprintln!("../shared/data is absent: only the case folders are compiled"),
    }
    // QUARRY_Q3_ONLY=a,b: only the levels named (to re-run a few of the whole corpus).
    if let (None, Ok(names)) = (only, std::env::var("QUARRY_Q3_ONLY")) {
        jobs.retain(|j| names.split(',').any(|n| n == j.name));
    }
    if let Some(names) = only {
        jobs.retain(|j| names.contains(&j.name.as_str()));
        assert_eq!(jobs.len(), names.len(), "a LEAN level is not in CORPUS");
    }
    let levels = scratch.join("levels");
    std::fs::create_dir_all(&levels).unwrap();

    // One level at a time by default (the CPU figures are cleaner, the machine is shared);
    // QUARRY_Q3_JOBS sets how many.
    let workers: usize =
        std::env::var("QUARRY_Q3_JOBS").ok().and_then(|v| v.parse().ok()).unwrap_or(1).max(1);
    let log = Mutex::new(std::fs::File::create(scratch.join("levels.log")).unwrap());
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(i) else { break };
                    let o = compile_and_load(job, &levels, &tools);
                    let line = row(&job.name, &o);
                    eprintln!("{line}");
                    use std::io::Write;
                    let _ = writeln!(log.lock().unwrap(), "{line}");
                    outcomes.lock().unwrap().push((i, o));
                }
            });
        }
    });
    let mut outcomes = outcomes.into_inner().unwrap();
    outcomes.sort_by_key(|(i, _)| *i);

    if let Some((_, o)) = outcomes.iter().find(|(_, o)| o.load_rc == 3) {
        let why = o.load.get("reason").cloned().unwrap_or_default();
        eprintln!("skipped the engine: it cannot run here ({why})");
        tools.engine = None;
    }
    eprintln!("{}", header());
    let mut failed = Vec::new();
    for (i, o) in &outcomes {
        let name = &jobs[*i].name;
        eprintln!("{}", row(name, o));
        if o.failure.is_some() {
            failed.push(name.as_str());
        }
    }
    let ran: Vec<&str> = jobs.iter().map(|j| j.name.as_str()).collect();
    let mut known: Vec<&str> = KNOWN_DEFECTS.iter().map(|(n, _)| *n).filter(|n| ran.contains(n)).collect();
    for (n, why) in KNOWN_DEFECTS.iter().filter(|(n, _)| known.contains(n)) {
        eprintln!("known defect: {n}: {why}");
    }
    failed.sort_unstable();
    known.sort_unstable();
    assert_eq!(failed, known, "levels that fail to compile or to load (see above)");
    assert!(outcomes.len() >= 2, "no level was compiled");
    if tools.engine.is_some() {
        // Every level that passes was loaded and its bot spawned (checked above).
        let loaded =
            outcomes.iter().filter(|(_, o)| o.load.get("result").map(String::as_str) == Some("loaded"));
        assert_eq!(loaded.count(), outcomes.len() - known.len());
    }
}

/// The columns of [`row`].
fn header() -> String {
    format!(
        "{:<36} {:>7} {:>7} {:>8} {:>6} {:>6} {:>7} {:>7} {:>6} {:>8} {:>6} {:>13}",
        "level",
        "brushes",
        "q3_world",
        "clusters",
        "bsp",
        "vis",
        "light",
        "bspc",
        "leaked",
        "bot",
        "bspc_w",
        "reach"
    )
}

/// One level's figures (CPU seconds a stage) and, on the next line, why it fails.
fn row(name: &str, o: &Outcome) -> String {
    let get = |m: &BTreeMap<String, String>, k: &str| m.get(k).cloned().unwrap_or_else(|| "-".into());
    let cpu = |k: &str| o.cpu.get(k).map_or("-".into(), |c| format!("{c:.2}"));
    let reach = match &o.reach {
        Some(Ok(r)) => format!("{:.1}%/{:.1}%", 100.0 * r.count_fraction(), 100.0 * r.floor_fraction()),
        Some(Err(_)) => "error".into(),
        None => "-".into(),
    };
    let mut line = format!(
        "{:<36} {:>7} {:>7} {:>8} {:>6} {:>6} {:>7} {:>7} {:>6} {:>8} {:>6} {:>13}",
        name,
        o.brushes,
        get(&o.compile, "world_brushes"),
        get(&o.compile, "clusters"),
        cpu("bsp"),
        cpu("vis"),
        cpu("light"),
        cpu("bspc"),
        get(&o.compile, "leaked"),
        get(&o.load, "bot"),
        get(&o.load, "aas_warnings"),
        reach,
    );
    if let Some(Ok(r)) = &o.reach {
        for l in r.lines(3) {
            line.push_str(&format!("\n    {l}"));
        }
    }
    if let Some(f) = &o.failure {
        line.push_str(&format!("\n  {name}: {f}"));
    }
    line
}

#[test]
fn the_header_gives_the_reserve_apart_from_the_hull_and_the_floor() {
    let h = Header::read(
        "// Quarry level: 54 brushes (28 prisms detail, 6 hull structural, 20 hidden prisms of bspc's plane \
         reserve), units: 1 file unit = 30.4071 map units, origin 2768 2051 208\n{",
    );
    assert_eq!(h, Header { total: 54, prisms: 28, hull: 6, reserve: 20, botclip: 0 });
    let h = Header::read(
        "// Quarry level: 326 brushes (320 prisms detail, 6 hull structural; the prisms in a func_pendulum, bspc \
         reads the bots' floor of 318 botclip brushes), units: 1 file unit = 32 map units, origin 0 0 480",
    );
    assert_eq!(h, Header { total: 326, prisms: 320, hull: 6, reserve: 0, botclip: 318 });
}

#[test]
fn the_cpu_log_gives_each_stage_its_seconds_and_the_cut_ones() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("q3map2_cpu_log");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("level.cpu");
    // What the shim appends: bash's `times` line of the children, then the exit status.
    std::fs::write(&log, "bsp 0m1.250s 0m0.050s 0\nvis 0m0.010s 0m0.000s 0\nlight 2m30.000s 0m0.500s 152\nbspc 1m0.5s 0m0.0s 0\n")
        .unwrap();
    let (cpu, cut) = stage_cpu(&log);
    assert_eq!(cpu.len(), 4);
    assert!((cpu["bsp"] - 1.3).abs() < 1e-9);
    assert!((cpu["light"] - 150.5).abs() < 1e-9);
    assert!((cpu["bspc"] - 60.5).abs() < 1e-9);
    assert_eq!(cut, ["light"]);
}
