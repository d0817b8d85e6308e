//! Keeps the C ABI's entry points in the program (they are GC roots for the linker) and places
//! the image in the Cortex-M4's code region with a minimal linker script.

fn main() {
    for symbol in [
        "armsim_comp_init",
        "armsim_comp_step",
        "armsim_comp32_init",
        "armsim_comp32_step",
        "armsim_comp_set_applied",
        "armsim_comp32_set_applied",
    ] {
        println!("cargo:rustc-link-arg=--undefined={symbol}");
    }
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    println!("cargo:rustc-link-arg=-T{dir}/m4.ld");
    println!("cargo:rerun-if-changed=m4.ld");
}
