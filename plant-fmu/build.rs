//! The FMU binary finds the libmujoco bundled next to it (`binaries/linux64/`) through an
//! `$ORIGIN` run path, so an FMU copied anywhere loads without `LD_LIBRARY_PATH` and carries no
//! path of the machine that built it. Only the cdylib gets this; the workspace's linker wrapper
//! (scripts/link-with-mujoco-rpath.sh) sees it and adds no `.deps/` path, while this crate's
//! tests and packager, which run from the build tree, get the `.deps/` run path as usual.
fn main() {
    println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,$ORIGIN");
}
