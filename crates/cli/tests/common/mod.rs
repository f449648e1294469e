//! Helpers shared by the CLI tests: run the binary, and a fresh directory per test.
// Each test binary uses a different subset of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `tagtrail` with `args` and returns what it did.
pub fn tagtrail(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tagtrail"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh, empty directory `suite/name` under cargo's test scratch directory.
pub fn fresh_dir(suite: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(suite)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as the `&str` argument lists want.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Program output as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
