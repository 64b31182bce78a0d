//! Initialization, by the algorithm's rule: in initialization mode, the components exchange
//! their start outputs before any of them leaves it. Components without an initialization mode
//! (native plants) have published their outputs at the start already and take no part.

use super::{Group, Result, Unit, at};

/// Gauss–Seidel's initialization: components whose outputs all lack feedthrough (plant FMUs,
/// waveforms) first, their outputs published; then the others, in declaration order; then
/// every component's outputs are published.
pub(super) fn in_passes(units: &mut [Option<Unit>], bus: &mut [f64], start: f64) -> Result<()> {
    for stateful_pass in [true, false] {
        for u in units.iter_mut().flatten().filter(|u| u.init_mode) {
            if u.has(Group::Feedthrough) == stateful_pass {
                continue;
            }
            let name = u.name.clone();
            let context = || format!("component '{name}'");
            u.gather(bus, start).map_err(at(context))?;
            u.set_inputs().map_err(at(context))?;
            u.component
                .exit_initialization_mode()
                .map_err(at(context))?;
            if stateful_pass {
                u.publish(Group::Delayed, bus).map_err(at(context))?;
            }
        }
    }
    for u in units.iter_mut().flatten().filter(|u| u.init_mode) {
        let name = u.name.clone();
        publish_all(u, bus).map_err(at(|| format!("component '{name}'")))?;
    }
    Ok(())
}

fn publish_all(u: &mut Unit, bus: &mut [f64]) -> Result<(), super::ComponentError> {
    u.publish(Group::Feedthrough, bus)?;
    u.publish(Group::Delayed, bus)
}

/// libcosim's initialization (`fixed_step_algorithm::initialize`): in initialization mode, as
/// many iterations as there are components with that mode; in each, every one first gets the
/// inputs the previous iteration transferred (none in the first: they keep their start values),
/// then all outputs are read onto the bus (a Jacobi iteration: every component sees the bus as
/// the previous iteration left it). Then every one leaves initialization mode and its outputs
/// are published.
pub(super) fn like_libcosim(units: &mut [Option<Unit>], bus: &mut [f64], start: f64) -> Result<()> {
    let count = units.iter().flatten().filter(|u| u.init_mode).count();
    for iteration in 0..count {
        if iteration > 0 {
            for u in units.iter_mut().flatten().filter(|u| u.init_mode) {
                let name = u.name.clone();
                u.gather(bus, start)
                    .map_err(at(|| format!("component '{name}' (initialization)")))?;
            }
        }
        for u in units.iter_mut().flatten().filter(|u| u.init_mode) {
            let name = u.name.clone();
            let context = || format!("component '{name}' (initialization)");
            if iteration > 0 {
                u.set_inputs().map_err(at(context))?;
            }
            publish_all(u, bus).map_err(at(context))?;
        }
    }
    for u in units.iter_mut().flatten().filter(|u| u.init_mode) {
        let name = u.name.clone();
        let context = || format!("component '{name}'");
        u.component
            .exit_initialization_mode()
            .map_err(at(context))?;
        publish_all(u, bus).map_err(at(context))?;
    }
    Ok(())
}
