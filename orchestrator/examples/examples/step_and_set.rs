//! Steps a scenario by hand, reads signals by name, retunes the controller mid-run and holds an
//! input with an override, then releases it.
//!
//! `cargo run -p cosim-examples --example step_and_set`

use cosim_core::{Engine, Session};
use cosim_scenario::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::load(cosim_examples::path("scenarios/crane_pi.toml"))?;
    let mut session = Session::new(Engine::from_system(&scenario.system(), false)?);
    session.record();
    session.advance_to(3.0)?;
    println!(
        "t = 3 s: x = {:.4} m, u = {:.4}",
        session.get("plant.x")?,
        session.get("pi_x.u")?
    );
    // Hold the controller's measurement at the reference: zero error, so its output freezes.
    let r = session.get("ref.x")?;
    session.override_input("pi_x.y", r)?;
    session.step(50)?;
    println!("held for 0.5 s: u = {:.4}", session.get("pi_x.u")?);
    session.release("pi_x.y")?;
    session.advance_to(10.0)?;
    session.finish()?;
    let rows = session.rows().ok_or("no rows recorded")?;
    let x = rows.column("plant.x").ok_or("no plant.x")?;
    println!(
        "{} rows in memory; final x = {:.4} m",
        rows.rows(),
        x[x.len() - 1]
    );
    Ok(())
}
