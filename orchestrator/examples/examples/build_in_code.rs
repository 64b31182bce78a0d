//! Builds the crane PI system in code (no scenario file), checked as a scenario file is, and
//! runs it, printing the rail position at a few instants.
//!
//! `cargo run -p cosim-examples --example build_in_code`

use cosim_core::{Engine, Session};
use cosim_examples::path;
use cosim_scenario::{SystemBuilder, Waveform};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let system = SystemBuilder::new("crane_pi_in_code", 10.0, 0.01)
        .plant(path("models/crane3d.xml"))
        .fmu("pi_x", path("target/fmu/pi.fmu"))
        .parameter("pi_x", "Kp", 25.32)
        .parameter("pi_x", "Ki", 31.1)
        .parameter("pi_x", "limit", true)
        .reference(
            "x",
            "m",
            Waveform::Step {
                time: 0.5,
                initial: 0.0,
                final_value: 0.27,
            },
        )
        .connect("ref.x", "pi_x.r")
        .connect("plant.x", "pi_x.y")
        .connect("pi_x.u", "plant.ux")
        .system()?;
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
