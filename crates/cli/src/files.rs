//! Input from a path or stdin, output to a path or stdout (thesis 4.1).

use anyhow::{Context, Result, bail};
use quarry_core::pipeline::Input;
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};

/// Name shown for data read from standard input.
pub const STDIN: &str = "<stdin>";
/// Name shown for data written to standard output.
pub const STDOUT: &str = "<stdout>";

/// Whether `path` means a standard stream (`-`).
fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Read a file, or stdin when `path` is absent or `-`. The name is the path as given
/// (the core guesses the format from it) or [`STDIN`] (the core then guesses from
/// the content).
///
/// # Errors
/// The file cannot be read, or stdin is a terminal (nothing was piped in).
pub fn read_input(path: Option<&Path>) -> Result<Input> {
    match path {
        Some(p) if !is_dash(p) => {
            let name = p.display().to_string();
            let bytes = std::fs::read(p).with_context(|| format!("cannot read {name}"))?;
            Ok(Input::new(name, bytes))
        }
        _ => {
            let mut stdin = std::io::stdin().lock();
            if stdin.is_terminal() {
                bail!("no input: give a file name, or pipe the data in (e.g. `quarry ... < pit.dxf`)");
            }
            let mut bytes = Vec::new();
            stdin.read_to_end(&mut bytes).with_context(|| format!("cannot read {STDIN}"))?;
            Ok(Input::new(STDIN, bytes))
        }
    }
}

/// Where a product goes: a file, or stdout when no path (or `-`) was given.
#[derive(Clone, Debug)]
pub struct Output {
    path: Option<PathBuf>,
}

impl Output {
    /// `--output` as given.
    pub fn new(path: Option<&Path>) -> Output {
        Output { path: path.filter(|p| !is_dash(p)).map(Path::to_path_buf) }
    }

    /// The file name shown in status lines, or [`STDOUT`].
    pub fn name(&self) -> String {
        match &self.path {
            Some(p) => p.display().to_string(),
            None => STDOUT.into(),
        }
    }

    /// The file's stem (`pit` for `out/pit.map`), if writing to a file.
    pub fn stem(&self) -> Option<String> {
        self.path.as_ref()?.file_stem().map(|s| s.to_string_lossy().into_owned())
    }

    /// The path, if writing to a file.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Refuse early to send binary data to a terminal, before any work is done.
    ///
    /// # Errors
    /// When stdout is a terminal and no file was given.
    pub fn check_binary(&self, what: &str) -> Result<()> {
        if self.path.is_none() && std::io::stdout().is_terminal() {
            bail!("refusing to write {what} to a terminal: give --output FILE or redirect stdout");
        }
        Ok(())
    }

    /// Write the whole product.
    ///
    /// # Errors
    /// The file or stdout cannot be written.
    pub fn write(&self, bytes: &[u8]) -> Result<()> {
        match &self.path {
            Some(p) => std::fs::write(p, bytes).with_context(|| format!("cannot write {}", p.display())),
            None => {
                let mut out = std::io::stdout().lock();
                out.write_all(bytes)
                    .and_then(|()| out.flush())
                    .with_context(|| format!("cannot write {STDOUT}"))
            }
        }
    }
}
