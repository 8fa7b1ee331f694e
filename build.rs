//! The build id recorded with every campaign (provenance): the git commit the
//! program was compiled from, `-dirty` when the tree had uncommitted changes.
//! It is computed when the sources change (not on every commit, which would
//! rebuild the crate for nothing): a binary built before a commit keeps the
//! id of what it was built from, which is what it is.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    for path in ["src", "migrations", "Cargo.toml", "Cargo.lock", "build.rs"] {
        println!("cargo:rerun-if-changed={path}");
    }
    let id = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(commit) => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            format!("git {commit}{}", if dirty { "-dirty" } else { "" })
        }
        None => "unknown (not built from a git checkout)".into(),
    };
    println!("cargo:rustc-env=SWEEP_BUILD_ID={id}");
}
