//! Builds the crane PI system in code (no scenario file), checked as a scenario file is, and
//! runs it, printing the rail position at a few instants. The builder's chain is
//! `cosim_examples::crane_pi` (this crate's `src/lib.rs`), which the tests run against the
//! TOML scenario.
//!
//! `cargo run -p cosim-examples --example build_in_code`

use cosim_core::{Engine, Session};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let system = cosim_examples::crane_pi().system()?;
    let mut session = Session::new(Engine::from_system(&system, false)?);
    for t in [1.0, 2.0, 5.0, 10.0] {
        session.advance_to(t)?;
        println!(
            "t = {:>4} s  x = {:.4} m",
            session.time(),
            session.get("plant.x")?
        );
    }
    session.finish()?;
    Ok(())
}
