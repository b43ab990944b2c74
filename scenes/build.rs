//! Rebuilds the crate when a catalog scene, model file or robot description
//! changes: the folders are embedded in the binary (`include_dir!` in `src/catalog.rs`).
fn main() {
    println!("cargo:rerun-if-changed=catalog");
    println!("cargo:rerun-if-changed=models");
    println!("cargo:rerun-if-changed=robots");
}
