//! Shared helpers of the integration tests: where the real data lives.

#![allow(dead_code)]

pub mod synthetic;

use std::path::PathBuf;

/// `/work/shared/data/<name>` (beside the repository), when present.
pub fn data_dir(name: &str) -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(name);
    if d.exists() {
        Some(d)
    } else {
        println!("SKIPPED: {} is absent", d.display());
        None
    }
}

/// The files of `dir` ending in `ext`, sorted.
pub fn files(dir: &std::path::Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == ext))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}
