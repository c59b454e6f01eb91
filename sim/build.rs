//! Embeds every `scenarios/*.toml` of the workspace into the crate, so the scenario module
//! works without the source tree (see `scenario::bundled`).

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let dir = manifest.join("..").join("scenarios");
    println!("cargo:rerun-if-changed={}", dir.display());
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read the scenario directory {}: {e}", dir.display()));
    let mut files: Vec<(String, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let stem = p
                .file_stem()
                .expect("file stem")
                .to_string_lossy()
                .into_owned();
            let abs = p.canonicalize().expect("canonical scenario path");
            (stem, abs)
        })
        .collect();
    files.sort();
    let mut out = String::from(
        "/// Bundled scenario files: (file stem, TOML text), sorted by name.\n\
         pub(crate) static BUNDLED: &[(&str, &str)] = &[\n",
    );
    for (stem, path) in &files {
        out.push_str(&format!(
            "    ({stem:?}, include_str!({:?})),\n",
            path.display().to_string()
        ));
    }
    out.push_str("];\n");
    let dest =
        PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("bundled_scenarios.rs");
    std::fs::write(dest, out).expect("write bundled_scenarios.rs");
}
