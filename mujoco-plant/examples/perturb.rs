//! Load the crane, perturb it without editing the MJCF, and compare the open-loop responses.
//!
//! `cargo run -p mujoco-plant --example perturb`

use mujoco_plant::{Disturbance, Plant, PlantError};

/// x position after 1 s of a constant 0.2 PWM command on the x drive.
fn x_after_one_second(mut plant: Plant) -> Result<f64, PlantError> {
    let ux = plant.input_index("ux")?;
    let x = plant.output_index("x")?;
    plant.set_input(ux, 0.2);
    for _ in 0..100 {
        plant.step()?;
    }
    Ok(plant.output_values()[x])
}

fn main() -> Result<(), PlantError> {
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/crane3d.xml");
    let nominal = Plant::builder(model).comm_step(0.01).build()?;
    println!(
        "inputs:  {:?}",
        nominal
            .inputs()
            .iter()
            .map(|s| format!("{} [{}]", s.name, s.unit))
            .collect::<Vec<_>>()
    );
    println!(
        "outputs: {:?}",
        nominal
            .outputs()
            .iter()
            .map(|s| format!("{} [{}]", s.name, s.unit))
            .collect::<Vec<_>>()
    );
    println!(
        "nominal:                  x(1 s) = {:.5} m",
        x_after_one_second(nominal)?
    );

    let doubled_gain = Plant::builder(model)
        .comm_step(0.01)
        .scale_actuator_gain("ux", 2.0)
        .build()?;
    println!(
        "drive gain ×2:            x(1 s) = {:.5} m",
        x_after_one_second(doubled_gain)?
    );

    let heavy = Plant::builder(model)
        .comm_step(0.01)
        .scale_body_mass("payload", 2.0)
        .build()?;
    println!(
        "payload mass ×2:          x(1 s) = {:.5} m",
        x_after_one_second(heavy)?
    );

    let delayed = Plant::builder(model)
        .comm_step(0.01)
        .input_delay("ux", 5)
        .build()?;
    println!(
        "input delay 5 steps:      x(1 s) = {:.5} m",
        x_after_one_second(delayed)?
    );

    let pushed = Plant::builder(model)
        .comm_step(0.01)
        .disturbance(Disturbance::joint_step("x", 0.5, -20.0))
        .build()?;
    println!(
        "-20 N on the rail at 0.5 s: x(1 s) = {:.5} m",
        x_after_one_second(pushed)?
    );
    Ok(())
}
