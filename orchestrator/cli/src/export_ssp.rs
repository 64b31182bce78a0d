//! `cosim export-ssp SCENARIO -o OUT.ssp`: a scenario as a self-contained SSP 1.0 archive.

use std::path::PathBuf;

use anyhow::{Result, bail};

use cosim_scenario::Scenario;
use cosim_scenario::overrides::parse_override;
use cosim_ssp::export::export_to;

pub const LONG_ABOUT: &str = "\
Writes a scenario as a self-contained SSP 1.0 archive (.ssp) that other masters run: libcosim
(libcosimpy, cosim-cli), FMPy, OMSimulator. The archive holds SystemStructure.ssd and every FMU
under resources/:
  plant            the plant FMU of the scenario's model (models/crane3d.xml -> crane3d.fmu),
                   with the plant perturbations as its parameters (mass_scale.<body>,
                   gain_scale.<actuator>, input_delay.<input>, initial_position.<joint>,
                   initial_velocity.<joint>, joint_step loads as load.<joint>/load_time.<joint>)
  <controller>     each controller FMU, with its parameters
  ref_<name>       each reference, as the waveform FMU (kind and parameters of its signal)
  dist_<input>     each disturbance, as the waveform FMU
  sum_<input>      the sum FMU where a disturbance adds onto a controller output (a = the
                   controller output, b = the disturbance; more sources chain more sums)
The connections are the scenario's inputs and outputs; the default experiment is
[0, run.stop_time] with libcosim's fixed-step algorithm at run.step (osp:FixedStepAlgorithm).
[[metrics]], [telemetry] and run.output_dir have no SSP counterpart and are left out; point
masses and impulse or body loads have no plant-FMU parameter, and a scenario with one is refused.

The FMUs come from `cargo fmu` (target/fmu/: the plant FMU, waveform.fmu, sum.fmu), found beside
the scenario's controller FMUs or in the workspace's target/fmu.

Timing in other masters: libcosim's fixed-step algorithm is Jacobi-like (each component steps
from the others' outputs of the previous communication point). References reach the controllers
at the same instant as in `cosim run` (the waveform FMU outputs the value at the end of its step),
but each component boundary between a controller and the plant adds one step: the crane_pi
export drives the plant with the PI output 2 steps later (through the sum) and the disturbance
1 step later than `cosim run` does. See orchestrator/src/ssp/export.rs for the analysis.";

/// Arguments of `cosim export-ssp`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
        cargo fmu                                              # build target/fmu/*.fmu first\n  \
        cosim export-ssp scenarios/crane_pi.toml -o crane_pi.ssp\n  \
        cosim export-ssp scenarios/crane_pi.toml -o /tmp/x.ssp --set plant.gain_scale.ux=2\n  \
        python -c \"from libcosimpy.CosimExecution import CosimExecution; \\\n      \
        e = CosimExecution.from_ssp_file('crane_pi.ssp'); print(e.simulate_until(int(10e9)))\"")]
pub struct Args {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// The archive to write (must end in .ssp, which is how libcosim recognizes an archive).
    #[arg(short, long, value_name = "OUT.ssp")]
    pub out: PathBuf,
    /// Override a scenario key before exporting, e.g. --set plant.gain_scale.ux=2 (repeatable;
    /// the paths of `cosim run --set`).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No summary on stdout.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Exports the scenario; prints one summary line.
pub fn run(args: Args) -> Result<()> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("ssp") {
        bail!(
            "-o '{}': the archive's name must end in .ssp (libcosim unpacks only such files)",
            args.out.display()
        );
    }
    let overrides = args
        .set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<Vec<_>, _>>()?;
    let scenario = Scenario::load_with(&args.scenario, &overrides)?;
    let exported = export_to(&scenario, &args.out)?;
    if !args.quiet {
        let components: Vec<&str> = exported
            .system
            .components
            .iter()
            .map(|c| c.name.as_str())
            .collect();
        println!(
            "wrote {}: {} components ({}), {} connections, {} FMUs",
            args.out.display(),
            components.len(),
            components.join(", "),
            exported.system.connections.len(),
            exported.fmus.len()
        );
    }
    Ok(())
}
