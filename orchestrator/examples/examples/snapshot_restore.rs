//! What-if branches from one state: runs to 4 s, saves the whole system, tries two disturbance
//! levels from there by holding the plant input, and restores between them. The snapshot also
//! goes through bytes, as it would to a file.
//!
//! `cargo run -p cosim-examples --example snapshot_restore`

use cosim_core::engine::snapshot::Snapshot;
use cosim_core::{Engine, Session};
use cosim_scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::load(cosim_examples::path("scenarios/crane_pi.toml"))?;
    let mut session = Session::new(Engine::from_system(&scenario.system(), false)?);
    session.advance_to(4.0)?;
    let saved = Snapshot::from_bytes(&session.snapshot()?.to_bytes()?)?;
    for push in [0.0, 0.5] {
        session.restore(&saved)?;
        session.override_input("plant.ux", push)?;
        session.advance_to(6.0)?;
        println!(
            "plant input held at {push} from 4 s: x(6 s) = {:.4} m",
            session.get("plant.x")?
        );
        session.release("plant.ux")?;
    }
    session.finish()?;
    Ok(())
}
