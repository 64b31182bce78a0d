//! Compiles the C shim for the variadic FMI 2.0 logger callback.
fn main() {
    println!("cargo::rerun-if-changed=csrc/fmi2_logger.c");
    cc::Build::new()
        .file("csrc/fmi2_logger.c")
        .warnings(true)
        .compile("cosim_fmi2_logger");
}
