//! The README's commands work as they stand: the command-line block runs in an empty
//! folder as written (with this build's `quarry` for `target/release/quarry`), and the
//! set-up block ends with the one command that never returns (the server). The set-up
//! script installs Debian packages without their recommends.

use std::path::Path;
use std::process::Command;

const QUARRY: &str = env!("CARGO_BIN_EXE_quarry");
const README: &str = include_str!("../../../README.md");

/// The first ```sh block after `heading` (the whole file when `heading` is empty).
fn sh_block(heading: &str) -> Vec<&'static str> {
    let from = README.find(heading).unwrap_or_else(|| panic!("README has no `{heading}`"));
    let rest = &README[from..];
    let start = rest.find("```sh\n").expect("a sh block") + "```sh\n".len();
    let end = rest[start..].find("```").expect("the block ends");
    rest[start..start + end].lines().collect()
}

#[test]
fn readme_command_line_block_runs_as_written() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("readme");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let block = sh_block("## The command line");
    assert!(block.iter().any(|l| l.starts_with("cargo build --release -p quarry")), "{block:?}");
    let script: Vec<String> = block
        .iter()
        .filter(|l| !l.starts_with("cargo build"))
        .map(|l| if l.starts_with("Q=") { format!("Q='{QUARRY}'") } else { (*l).to_string() })
        .collect();
    assert!(script.iter().any(|l| l == "Q=target/release/quarry" || l.starts_with("Q='")));
    let out = Command::new("bash")
        .args(["-euo", "pipefail", "-c", &script.join("\n")])
        .current_dir(&dir)
        .output()
        .expect("bash runs");
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the README's command-line block fails as written:\n{log}");
    for made in ["pit.xyz", "pit.map", "pit.zip", "pit.points", "pit.tss", "all.points"] {
        let len = std::fs::metadata(dir.join(made)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{made} was not written:\n{log}");
    }
    assert!(log.contains("all.points contains 18000 points"), "{log}");
}

#[test]
fn readme_setup_block_serves_last() {
    let block = sh_block("");
    assert_eq!(block, ["bash scripts/test.sh", "bash scripts/run.sh"], "the README's first commands");
    // run.sh ends by serving (it never returns): nothing may come after it.
    let run = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/run.sh"))
        .expect("run.sh");
    assert!(run.trim_end().ends_with("exec python3 scripts/serve.py \"${PORT:-8000}\""), "{run}");
    let test = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/test.sh"))
        .expect("test.sh");
    assert!(!test.contains("scripts/run.sh") && !test.contains("scripts/serve.py"), "test.sh must return");
    assert!(README.contains("until you press Ctrl-C"), "the README says serving blocks");
    for figure in ["about 32 minutes", "about 14 minutes", "4-5 GB"] {
        assert!(README.contains(figure), "the README states {figure}");
    }
}

#[test]
fn setup_installs_debian_packages_without_recommends() {
    let setup = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/setup.sh"))
        .expect("setup.sh");
    let installs: Vec<&str> = setup.lines().filter(|l| l.contains("apt-get install")).collect();
    assert!(!installs.is_empty(), "setup.sh installs with apt");
    for line in installs {
        assert!(line.contains("--no-install-recommends"), "apt installs recommends: {line}");
    }
    assert!(
        setup.contains("apt_install chromium chromium-driver fonts-liberation"),
        "the browser and its fonts, named"
    );
}
