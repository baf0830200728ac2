//! Finding the `gyroflex_fmu` shared library to bundle.
//!
//! The choice: the library built in the same Cargo profile as the running
//! `gyroflex` executable, `libgyroflex_fmu.so` in the executable's folder
//! (`target/<profile>/`, or its parent when the executable is a test binary
//! in `target/<profile>/deps/`); else the installed library,
//! `PREFIX/lib/gyroflex/libgyroflex_fmu.so` for an executable
//! `PREFIX/bin/gyroflex` (`scripts/install.sh PREFIX` puts both there), so
//! an installed `gyroflex` packages from any folder without the source
//! tree. When neither exists and the executable runs from a Cargo target
//! folder (its profile folder holds Cargo's `.fingerprint` bookkeeping),
//! `cargo build -p gyroflex-fmu` runs with that profile in the workspace the
//! executable was compiled from (`CARGO_MANIFEST_DIR`, known at compile
//! time). An installed executable never touches that source path: without
//! its library it fails with a message naming every place it looked.

use std::path::{Path, PathBuf};
use std::process::Command;

/// File name of the cdylib on Linux.
pub const LIBRARY_FILE: &str = "libgyroflex_fmu.so";

/// The folders where a library of the running executable's profile lives.
pub fn candidate_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        if let Some(d) = exe.parent() {
            dirs.push(d.to_path_buf());
            if d.file_name().is_some_and(|n| n == "deps") {
                if let Some(p) = d.parent() {
                    dirs.push(p.to_path_buf());
                }
            }
        }
    }
    dirs
}

/// Where `scripts/install.sh PREFIX` puts the library, relative to
/// `PREFIX` (the executable is `PREFIX/bin/gyroflex`).
pub const INSTALLED_DIR: &str = "lib/gyroflex";

/// The installed library's folder for the running executable:
/// `PREFIX/lib/gyroflex` for `PREFIX/bin/gyroflex`.
pub fn installed_dir() -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.join(INSTALLED_DIR))
}

/// Whether `dir` (the profile folder `target/<profile>` of
/// [`candidate_dirs`]) is a folder Cargo builds into: Cargo keeps its
/// `.fingerprint` records there, an install prefix has none.
pub fn is_cargo_profile_dir(dir: &Path) -> bool {
    dir.join(".fingerprint").is_dir()
}

/// The library next to the executable, else the installed one, else (for an
/// executable in a Cargo target folder only) built with cargo.
pub fn locate() -> Result<PathBuf, String> {
    let dirs = candidate_dirs();
    let looked: Vec<PathBuf> = dirs
        .iter()
        .cloned()
        .chain(installed_dir())
        .map(|d| d.join(LIBRARY_FILE))
        .collect();
    if let Some(p) = looked.iter().find(|p| p.is_file()) {
        return Ok(p.clone());
    }
    match dirs.last() {
        Some(dir) if is_cargo_profile_dir(dir) => build_with_cargo(dir),
        _ => Err(not_found_message(&looked)),
    }
}

/// The error of an executable outside a Cargo target folder whose library
/// is missing: every path it looked at, and how to fix it.
fn not_found_message(looked: &[PathBuf]) -> String {
    let paths: Vec<String> = looked.iter().map(|p| p.display().to_string()).collect();
    format!(
        "{LIBRARY_FILE} not found (looked at {}): reinstall with \
         `bash scripts/install.sh PREFIX`, or pass --library PATH",
        paths.join(", ")
    )
}

/// The Cargo profile of a `target/<profile>` folder.
fn profile_of(dir: &Path) -> String {
    dir.file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("debug")
        .to_string()
}

/// Runs `cargo build -p gyroflex-fmu` for the profile of `dir` and returns
/// the library it produced there.
pub fn build_with_cargo(dir: &Path) -> Result<PathBuf, String> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !workspace.join("fmu").join("Cargo.toml").is_file() {
        return Err(format!(
            "{LIBRARY_FILE} is not next to the executable (looked in {} and PREFIX/{INSTALLED_DIR}) \
             and the gyroflex workspace {} it was built from is gone: install with \
             scripts/install.sh PREFIX, or pass --library",
            dir.display(),
            workspace.display()
        ));
    }
    let profile = profile_of(dir);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace)
        .args(["build", "-p", "gyroflex-fmu", "--profile"])
        .arg(if profile == "debug" { "dev" } else { &profile });
    // Build into the target folder the executable lives in.
    if let Some(target) = dir.parent() {
        cmd.env("CARGO_TARGET_DIR", target);
    }
    eprintln!(
        "gyroflex build: {LIBRARY_FILE} not found in {}; running cargo build -p gyroflex-fmu",
        dir.display()
    );
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run cargo to build gyroflex-fmu: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build -p gyroflex-fmu failed ({status})"));
    }
    let lib = dir.join(LIBRARY_FILE);
    if lib.is_file() {
        Ok(lib)
    } else {
        Err(format!(
            "cargo build -p gyroflex-fmu succeeded but {} does not exist",
            lib.display()
        ))
    }
}
