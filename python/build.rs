//! Compiles the source fingerprint (`fingerprint.rs`) into the extension as
//! `PIRATE_SOURCE_FINGERPRINT`, and reruns when any covered file changes.

#[path = "fingerprint.rs"]
mod fingerprint;

use std::path::Path;

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("python/ sits in the repository");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=fingerprint.rs");
    for s in fingerprint::SOURCES {
        println!("cargo::rerun-if-changed={}", repo.join(s).display());
    }
    println!(
        "cargo::rustc-env=PIRATE_SOURCE_FINGERPRINT={}",
        fingerprint::fingerprint(repo)
    );
}
