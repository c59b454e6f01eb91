//! The source fingerprint of the `pirate_hrl` extension: a hash (FNV-1a, 64 bits) over the
//! files its build reads — the crates it compiles (`sim`, `policies`, `learn`, `python`), the
//! bundled scenarios, the embedded training configs, the Python package and the lock file.
//! Compiled into the extension by `python/build.rs` and recomputed by the Python test
//! (`tests/tests/python.rs`), which so knows whether the installed package was built from the
//! sources under test.

use std::path::{Path, PathBuf};

/// Directories and files (relative to the repository) whose contents the fingerprint covers.
pub const SOURCES: [&str; 12] = [
    "Cargo.lock",
    "Cargo.toml",
    "sim",
    "scenarios",
    "policies/Cargo.toml",
    "policies/src",
    "policies/configs",
    "learn/Cargo.toml",
    "learn/src",
    "python/Cargo.toml",
    "python/src",
    "python/pirate_hrl",
];

/// Every file under `path` (itself if a file), skipping Python caches, sorted.
fn files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_file() {
        out.push(path.to_path_buf());
        return;
    }
    let Ok(entries) = std::fs::read_dir(path) else {
        return;
    };
    for entry in entries.flatten() {
        let p = entry.path();
        let cache = p.file_name().is_some_and(|n| n == "__pycache__")
            || p.extension().is_some_and(|e| e == "pyc");
        if !cache {
            files(&p, out);
        }
    }
}

/// The files the fingerprint covers, relative to `repo`, sorted.
pub fn covered(repo: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for s in SOURCES {
        files(&repo.join(s), &mut out);
    }
    let mut rel: Vec<PathBuf> = out
        .iter()
        .filter_map(|p| p.strip_prefix(repo).ok().map(Path::to_path_buf))
        .collect();
    rel.sort();
    rel
}

/// The fingerprint of the sources under `repo`, as 16 hex digits.
pub fn fingerprint(repo: &Path) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for rel in covered(repo) {
        let name = rel.to_string_lossy().replace('\\', "/");
        eat(name.as_bytes());
        eat(&[0]);
        eat(&std::fs::read(repo.join(&rel)).unwrap_or_default());
        eat(&[0]);
    }
    format!("{h:016x}")
}
