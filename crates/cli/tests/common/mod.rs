//! Helpers shared by the command-line tests: run the built `quarry` binary, scratch
//! folders, corpus files.

#![allow(dead_code)] // each test file uses some of them

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

pub const QUARRY: &str = env!("CARGO_BIN_EXE_quarry");
pub const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

/// A fresh scratch folder per test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Run `quarry args...` with `stdin` piped in (empty when `None`).
pub fn run_with(args: &[&str], stdin: Option<&[u8]>) -> Output {
    let mut child = Command::new(QUARRY)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("quarry runs");
    let input = stdin.unwrap_or_default().to_vec();
    let mut pipe = child.stdin.take().expect("stdin");
    let writer = std::thread::spawn(move || {
        // The child may exit without reading (an error): a broken pipe is fine.
        let _ = pipe.write_all(&input);
    });
    let out = child.wait_with_output().expect("quarry finishes");
    let _ = writer.join();
    out
}

pub fn run(args: &[&str]) -> Output {
    run_with(args, None)
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Run and insist on success; return stderr.
pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(out.status.success(), "quarry {args:?} failed:\n{}", stderr(&out));
    stderr(&out)
}

pub fn corpus(file: &str) -> Option<PathBuf> {
    let p = Path::new(DATA).join(file);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIPPED: the corpus file {} is absent (../shared/data beside the project)", p.display());
        None
    }
}

pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Run and insist on failure without a panic; return stderr.
pub fn fails(args: &[&str]) -> String {
    let out = run(args);
    let log = stderr(&out);
    assert!(!out.status.success(), "quarry {args:?} succeeded:\n{log}");
    assert!(!log.contains("panicked"), "{log}");
    log
}

/// compile.sh's exit status and output for `map` (`None`: q3map2 cannot run here).
pub fn q3map2_run(map: &Path) -> Option<(Option<i32>, String)> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/tools/q3map2/compile.sh");
    if !script.exists() {
        eprintln!("SKIPPED: q3map2 is absent ({})", script.display());
        return None;
    }
    let out = Command::new("bash").arg(&script).arg(map).output().expect("compile.sh runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        eprintln!("SKIPPED: q3map2 cannot run here:\n{text}");
        return None;
    }
    Some((out.status.code(), text))
}
