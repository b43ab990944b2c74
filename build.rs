//! Records the git commit the binary is built from as `MECHLAB_GIT_COMMIT`
//! (for `results.json`); nothing when git or the repository is absent
//! (a crates.io or tarball build), or `MECHLAB_GIT_COMMIT` as given.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string()).filter(|s| !s.is_empty())
}

fn main() {
    println!("cargo:rerun-if-env-changed=MECHLAB_GIT_COMMIT");
    if let Ok(given) = std::env::var("MECHLAB_GIT_COMMIT") {
        println!("cargo:rustc-env=MECHLAB_GIT_COMMIT={given}");
        return;
    }
    let Some(commit) = git(&["rev-parse", "HEAD"]) else { return };
    println!("cargo:rustc-env=MECHLAB_GIT_COMMIT={commit}");
    // Rebuild when HEAD moves: HEAD itself, the branch it names, packed refs.
    let mut watch = vec!["HEAD".to_string(), "packed-refs".to_string()];
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watch.push(r);
    }
    for w in watch {
        if let Some(p) = git(&["rev-parse", "--git-path", &w]) {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
