//! Rebuilds the crate when a catalog scene or model file changes: both
//! folders are embedded in the binary (`include_dir!` in `src/catalog.rs`).
fn main() {
    println!("cargo:rerun-if-changed=catalog");
    println!("cargo:rerun-if-changed=models");
}
