//! Empty: its presence makes cargo resolve this crate's build-dependencies, which unify the
//! host's features (see Cargo.toml).
fn main() {}
