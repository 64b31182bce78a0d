//! The `cosim` command line: one module per subcommand, each with its clap `Args` and a `run`.

use clap::{Parser, Subcommand};

pub mod analyze;
pub mod design;
pub mod export_ssp;
pub mod monte_carlo;
pub mod package;
pub mod reproduce;
pub mod run;
pub mod sweep;
pub mod watch;

/// Robust-control co-simulation: controller FMUs against MuJoCo plants.
#[derive(Debug, Parser)]
#[command(
    name = "cosim",
    version,
    about = "Robust-control co-simulation: FMI 2.0 controller FMUs against MuJoCo plants",
    long_about = "Robust-control co-simulation: FMI 2.0 controller FMUs against MuJoCo plants.\n\n\
        A scenario file (TOML) names a MuJoCo model, one or more controller FMUs, the references \
        and disturbances, and how signals connect. `cosim run` steps everything at a fixed \
        communication step, writes a CSV of every signal (with units), prints step-response \
        metrics and publishes the signals over Zenoh while it runs.",
    after_help = "Examples:\n  \
        cargo fmu                                   # build target/fmu/*.fmu first\n  \
        cosim run scenarios/crane_pi.toml           # run, write results/crane_pi/\n  \
        cosim run scenarios/crane_pi.toml --no-telemetry\n  \
        cosim sweep scenarios/crane_pi.toml --set plant.gain_scale.ux=1,2,4,8\n  \
        cosim sweep scenarios/crane_pi.toml --sample 'plant.gain_scale.ux=loguniform(1,8)' --runs 200\n  \
        cosim watch crane_pi                        # live signals of a running scenario\n  \
        cosim design fopi --plant crane-y --alpha 0.7 --pm 43 --fmu target/fmu/tuned\n  \
        cosim analyze --controller pi:25.32,31.1 --plant crane-x --delay 0.1 --gain 2\n  \
        cosim reproduce --design                    # rewrite docs/reproduction.md\n  \
        cosim export-ssp scenarios/crane_pi.toml -o crane_pi.ssp   # for libcosim, FMPy\n  \
        cosim run --help                            # scenario format and telemetry options"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario: FMUs + MuJoCo plant, write CSV and metrics, publish telemetry.
    #[command(long_about = run::LONG_ABOUT)]
    Run(run::Args),
    /// Robustness studies: a grid or Monte Carlo design, run here or as shards of a plan.
    Sweep(sweep::Args),
    /// Watch a running scenario's signals over Zenoh.
    Watch(watch::Args),
    /// Design a controller by one of the papers' methods: parameters, margins, Bode plot, FMU.
    Design(design::Args),
    /// Margins and sensitivities of a controller–plant pair (nominal, with delay or gain error).
    Analyze(analyze::Args),
    /// Recompute the papers' figures and write the reproduction report.
    Reproduce(reproduce::Args),
    /// Write a scenario as a self-contained SSP 1.0 archive (.ssp) for libcosim, FMPy and others.
    #[command(name = "export-ssp", long_about = export_ssp::LONG_ABOUT)]
    ExportSsp(export_ssp::Args),
    /// Serve one FMU to the `cosim run` that started this process (a component with
    /// host = "process"); not for use by hand.
    #[command(hide = true)]
    Host,
}

/// The hosts of FMUs whose `host` is not `local`: child processes running this same
/// executable as `cosim host`, so that a host always speaks the master's protocol version and
/// nothing else must be installed beside `cosim`.
pub fn process_hosts() -> anyhow::Result<std::sync::Arc<dyn cosim_core::engine::ComponentHosts>> {
    let exe = std::env::current_exe()
        .map_err(|e| anyhow::anyhow!("cannot find this executable to host FMUs with: {e}"))?;
    Ok(std::sync::Arc::new(cosim_host::ProcessHosts::new(
        cosim_host::HostCommand::new(exe, &["host"]),
    )))
}

/// Dispatches a parsed command line. The exit code is 0 but for an interrupted `run` or
/// `sweep`: 128 + the signal's number (130 for SIGINT, 143 for SIGTERM).
pub fn run(cli: Cli) -> anyhow::Result<std::process::ExitCode> {
    let done = |r: anyhow::Result<()>| r.map(|()| std::process::ExitCode::SUCCESS);
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Watch(args) => done(watch::run(args)),
        Command::Design(args) => done(design::run(args)),
        Command::Analyze(args) => done(analyze::run(args)),
        Command::Reproduce(args) => done(reproduce::run(args)),
        Command::ExportSsp(args) => done(export_ssp::run(args)),
        Command::Host => done(cosim_host::serve_inherited().map_err(anyhow::Error::from)),
    }
}
