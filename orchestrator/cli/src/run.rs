//! `cosim run SCENARIO`: one co-simulation run, with results on disk and telemetry on Zenoh.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, Result};

use cosim_core::interrupt::{StopFlag, exit_status, signal_name};
use cosim_core::system::model::Algorithm;
use cosim_outputs::metrics::StepMetrics;
use cosim_run::{Job, RunOptions, Source, default_out_dir, execute_job};
use cosim_scenario::overrides::parse_override;
use cosim_scenario::{TelemetrySection, TlsSection};
use cosim_ssp as ssp;

pub const LONG_ABOUT: &str = "\
Runs a scenario (TOML) or an SSP 1.0 system: loads the MuJoCo plant and the FMUs it names, steps
them together at the communication step, and writes to the results folder:
  signals.csv   every signal per communication point; header `name [unit]`
  run.json      scenario, signals with units, step-response metrics, outcome
  plot.svg      measured signals with their references, and the plant inputs
It prints overshoot, 10-90 % rise time, 2 % settling time and IAE for each [[metrics]] entry.

Before stepping, cosim says how many steps and about how many bytes the run will write, and
refuses a run that would not fit in the free space of the results folder's disk (--no-size-check
runs it anyway). Results stream to disk while the run goes (signals.csv gets its rows at least
every 100 ms of wall time), so memory does not grow with the run. SIGINT (Ctrl-C) or SIGTERM
stops the run at the next communication point; the CSV, the metrics of what ran and plot.svg are
written, run.json says \"state\": \"interrupted\", and cosim exits with 130 (SIGINT) or 143
(SIGTERM). If a component's call blocks the run (an FMU that hangs), cosim ends it 2 s after the
signal with the rows recorded up to then and run.json saying so. A second signal exits at once.
A call that has not returned after --call-timeout (60 s) ends the run too: run.json says
\"fmu-hung\" and names the component, the call and the time, and cosim exits with 1.
If the process dies (an FMU crashes), signals.csv is valid up to the rows flushed before it; a
disk that fills (or a file-size limit) ends the run with signals.csv whole up to its last row.

SCENARIO FORMAT (TOML; paths relative to the scenario file):
  name = \"crane_pi\"
  [run]          stop_time = 10.0, step = 0.01, output_dir = \"../results/crane_pi\"
                 algorithm = \"gauss-seidel\" (default) | \"jacobi\"
  [plant]        model = \"../models/crane3d.xml\"            # the native plant, component `plant`
                 mass_scale = { link2 = 1.1 }, gain_scale = { ux = 2.0 }, input_delay = { ux = 5 }
                 initial_position = { q3 = 0.785 }, initial_velocity = { q1 = 0.0 }
  [[plant.point_mass]] body = \"magnet2\", mass = 0.002, pos = [0, 0, 0]
  [[plant.load]] kind = \"joint_step\", joint = \"q1\", time = 10, value = 1.0
                 (also joint_impulse {impulse}, body_step {force, torque},
                  body_impulse {impulse, angular_impulse})
  [[controller]] name = \"pi_x\", fmu = \"../target/fmu/pi.fmu\"
                 parameters = { Kp = 25.32, Ki = 31.1 }, step_multiple = 1
                 inputs  = { r = \"ref.x\", y = \"plant.x\" }   # FMU input  = signal
                 outputs = { u = \"plant.ux\" }                 # FMU output -> input
  [[reference]]  name = \"x\", unit = \"m\", signal = { kind = \"step\", time = 0.5, final = 0.27 }
  [[disturbance]] target = \"plant.ux\", signal = { kind = \"step\", time = 3.0, final = 0.3 }
  [[metrics]]    signal = \"plant.x\", reference = \"ref.x\"
  [telemetry]    enabled = true, mode = \"peer\", listen = [\"tcp/127.0.0.1:7447\"],
                 connect = [], multicast_scouting = false, prefix = \"cosim\", per_signal = false
Waveform kinds: constant {value}, step {time, initial, final}, pulse {time, duration, amplitude},
sine {time, amplitude, frequency [Hz], phase, offset}, ramp {time, slope, final}.

GENERAL FORM: any number of components, wired by connections (mixable with the above):
  [[fmu]]        name = \"crane\", path = \"../target/fmu/crane3d.fmu\", parameters = {..},
                 step_multiple = 10                          # steps every 10th base step
  [[component]]  name = \"arm\", plant = { model = \"../models/neuroarm.xml\", mass_scale = {..} }
                 (or fmu = \"….fmu\", parameters, step_multiple)
  [[connection]] from = \"pi_x.u\", to = \"crane.ux\", factor = 1.0, offset = 0.0
Any output (or `time`) feeds any input of the same type (Real, Integer, Boolean); fan-out is
allowed, several connections into a Real input add up, disturbances add on after them. Units
must match when both ends declare one. An unconnected input keeps its start value (said once).
Gauss-Seidel steps the components in the order of the direct-feedthrough connections
(<ModelStructure>), declaration order otherwise; a cycle of direct feedthrough is an error.
Examples: scenarios/crane_pi_plant_fmu.toml (the crane as its plant FMU, no native plant),
scenarios/fmu_chain.toml (FMUs only, a PI at 10x the base step).
Signals (CSV columns): time, then every output as <component>.<variable> in declaration order
(ref.<name>, plant.<output>, <controller>.<output>, <fmu>.<output>), then applied inputs:
every native plant input and every FMU input fed by a sum or a disturbance.

SSP SYSTEMS: `cosim run system.ssp` (an archive, a folder holding SystemStructure.ssd, or an
.ssd file; anything else is a scenario) runs the FMU components with their parameter bindings,
wired by the connections (with their linear transformations), from the DefaultExperiment's
startTime to its stopTime at the base step of libcosim's osp:FixedStepAlgorithm annotation; a
component's osp:StepSizeHint must be a whole multiple of it. --stop-time and --step supply or
override them. Results go to results/<system name> by default; there are no metrics, plot.svg
shows every signal. --algorithm jacobi runs it as libcosim's fixed-step master does (integer-
nanosecond time points, outputs propagated in initialization mode); cosim export-ssp writes one.
--set does not apply to an SSP.

TELEMETRY (Zenoh, while the run goes on; see README \"Watching telemetry\"):
  cosim/<name>/meta     JSON metadata (signals, units); also answered to queries
  cosim/<name>/frame    little-endian u64 step index + one f64 per signal, in meta order
  cosim/<name>/status   JSON {\"state\": \"running\" | \"finished\" | \"interrupted\" | \"failed\"}";

/// Arguments of `cosim run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
        cosim run scenarios/crane_pi.toml\n  \
        cosim run scenarios/crane_pi.toml --out /tmp/r --stop-time 5 --no-telemetry\n  \
        cosim run scenarios/crane_pi.toml --listen tcp/127.0.0.1:7500 --wait-for-subscriber 5\n  \
        cosim run crane_pi.ssp --algorithm jacobi --no-telemetry --out /tmp/ssp")]
pub struct Args {
    /// The scenario file (TOML), or an SSP: an .ssp archive, an .ssd file or a folder holding
    /// SystemStructure.ssd.
    pub scenario: PathBuf,
    /// Results folder (overrides run.output_dir; default results/<name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// End time in seconds (overrides run.stop_time, or an SSP's stopTime).
    #[arg(long, value_name = "SECONDS")]
    pub stop_time: Option<f64>,
    /// Communication step in seconds (overrides run.step, or an SSP's baseStepSize).
    #[arg(long, value_name = "SECONDS")]
    pub step: Option<f64>,
    /// Do not open a Zenoh session.
    #[arg(long)]
    pub no_telemetry: bool,
    /// Do not write run.mcap (the scenario's run.mcap = false does the same).
    #[arg(long)]
    pub no_mcap: bool,
    /// Zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable; overrides telemetry.listen).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Zenoh endpoint to connect to, e.g. a router's tcp/10.0.0.2:7447 (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// TLS: this run's PEM certificate, for tls/HOST:PORT endpoints (with --tls-key, --tls-ca).
    #[arg(long, value_name = "PEM", requires_all = ["tls_key", "tls_ca"])]
    pub tls_cert: Option<PathBuf>,
    /// TLS: the certificate's PEM private key.
    #[arg(long, value_name = "PEM", requires_all = ["tls_cert", "tls_ca"])]
    pub tls_key: Option<PathBuf>,
    /// TLS: the PEM certificate of the CA that signs the peers' certificates.
    #[arg(long, value_name = "PEM", requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<PathBuf>,
    /// TLS: require peers to present a certificate of that CA too (mutual TLS).
    #[arg(long, requires = "tls_cert")]
    pub tls_mutual: bool,
    /// Serve the run live over the Foxglove WebSocket protocol on HOST:PORT (default
    /// 127.0.0.1:8765): the channels of run.mcap, its 3D scene included, for Foxglove (Open
    /// connection → Foxglove WebSocket) and PlotJuggler (its Foxglove WebSocket source). Add
    /// --realtime 1 to watch at the pace of real time. Slow clients miss messages (counted at
    /// the end), they never slow the run.
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = cosim_live::foxglove::DEFAULT_ADDRESS)]
    pub foxglove: Option<String>,
    /// Rows per second of wall time served live at most (default 1000; 0 = every row): a paced
    /// run below it is served whole, an unpaced one thinned to what a viewer can draw
    /// (run.mcap always has every row).
    #[arg(long, value_name = "HZ", default_value_t = cosim_live::foxglove::DEFAULT_RATE)]
    pub foxglove_rate: f64,
    /// Before stepping, wait up to this many seconds for a subscriber of the frame key and,
    /// with --foxglove, for a Foxglove client's subscription.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub wait_for_subscriber: f64,
    /// Override a scenario key, e.g. --set controller.pi_x.parameters.Kp=20 or
    /// --set plant.gain_scale.ux_drive=2 (repeatable; see `cosim sweep --help` for paths).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Pace the run: simulated time advances FACTOR times as fast as wall-clock time
    /// (1 = real time; useful while watching the telemetry).
    #[arg(long, value_name = "FACTOR")]
    pub realtime: Option<f64>,
    /// Co-simulation algorithm (overrides run.algorithm): gauss-seidel steps the components in
    /// the order of their connections, jacobi steps each from the previous communication point.
    #[arg(long, value_name = "ALGORITHM", value_parser = algorithm_parser())]
    pub algorithm: Option<Algorithm>,
    /// Time every FMU's fmi2DoStep calls and the recording; print the totals at the end and
    /// write them to run.json under "profile" (the sum of the DoStep times is the physical
    /// limit: no master steps faster than its components).
    #[arg(long)]
    pub profile: bool,
    /// Run even when the estimated output does not fit in the free space of the results
    /// folder's disk.
    #[arg(long)]
    pub no_size_check: bool,
    /// End the run when one component's call (an FMU's fmi2DoStep, …) has not returned after
    /// SECONDS: the FMU hangs. run.json then says "fmu-hung" and names the call, signals.csv
    /// keeps every row recorded, and cosim exits with 1. 0: no limit.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    pub call_timeout: f64,
    /// Pass the FMUs' debug log messages to stderr.
    #[arg(short, long)]
    pub verbose: bool,
    /// No progress bar and no summary (errors are still printed).
    #[arg(short, long)]
    pub quiet: bool,
}

/// `--algorithm`: the core's spellings, offered as clap's possible values (so that help and
/// errors list them), parsed onto [`Algorithm`].
fn algorithm_parser() -> impl clap::builder::TypedValueParser<Value = Algorithm> {
    use clap::builder::TypedValueParser as _;
    const ALL: [Algorithm; 2] = [Algorithm::GaussSeidel, Algorithm::Jacobi];
    clap::builder::PossibleValuesParser::new(ALL.map(Algorithm::name))
        // Only the possible values get here, and each is one of `ALL`'s names.
        .map(|name| Algorithm::parse(&name).unwrap_or_default())
}

/// Runs the scenario; the exit code is 0, or 128 + the signal's number for an interrupted run.
pub fn run(args: Args) -> Result<ExitCode> {
    let overrides = args
        .set
        .iter()
        .map(|s| parse_override(s))
        .collect::<Result<Vec<_>, _>>()?;
    let options = ssp::load::Options {
        set: overrides,
        stop_time: args.stop_time,
        step: args.step,
        algorithm: args.algorithm,
    };
    // An SSP: kept open (its extracted archive) until the run is over.
    let mut opened = None;
    let (job, out_dir) = match ssp::load::load(&args.scenario, &options)? {
        ssp::load::Loaded::Ssp {
            opened: o,
            system,
            name,
        } => {
            let mut telemetry = TelemetrySection::default();
            configure_telemetry(&mut telemetry, &args);
            let job = Job {
                description: format!("SSP {}", args.scenario.display()),
                name,
                system,
                telemetry,
                metrics: Vec::new(),
                source: Source::Ssp,
                mcap: !args.no_mcap,
            };
            opened = Some(o);
            let out = args
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("results").join(&job.name));
            (job, out)
        }
        ssp::load::Loaded::Scenario(mut scenario) => {
            configure_telemetry(&mut scenario.telemetry, &args);
            let out = default_out_dir(&scenario, args.out.as_deref());
            if args.no_mcap {
                scenario.run.mcap = false;
            }
            (Job::from_scenario(&scenario), out)
        }
    };
    let stop = StopFlag::new();
    stop.on_signals()
        .context("cannot install the SIGINT/SIGTERM handlers")?;
    ignore_file_size_signal();
    let opts = RunOptions {
        debug_logging: args.verbose,
        realtime: args.realtime,
        wait_for_subscriber: Duration::from_secs_f64(args.wait_for_subscriber.max(0.0)),
        progress: !args.quiet,
        stop,
        notices: !args.quiet,
        profile: args.profile,
        foxglove: args.foxglove.clone(),
        foxglove_rate: args.foxglove_rate,
        stop_grace: Some(STOP_GRACE),
        call_timeout: call_timeout(args.call_timeout)?,
        size_check: !args.no_size_check,
        hosts: Some(crate::process_hosts()?),
        ..RunOptions::new(out_dir.clone())
    };
    let what = if opened.is_some() { "SSP" } else { "scenario" };
    let report = execute_job(&job, &opts)
        .with_context(|| format!("{what} '{}'", args.scenario.display()))?;
    drop(opened);
    report.outcome.as_ref().map_err(|e| {
        anyhow::anyhow!("{e:#} (what was recorded is in {})", opts.out_dir.display())
    })?;
    if !args.quiet {
        println!(
            "{}: {} s simulated in {:.3} s ({:.0}× real time), {} steps of {} s",
            job.name,
            report.simulated(),
            report.wall.as_secs_f64(),
            report.simulated() / report.wall.as_secs_f64().max(1e-9),
            report.steps,
            report.step
        );
        for m in &report.metrics {
            print_metrics(m);
        }
        println!(
            "results: {}  ({}, {}, {}{})",
            opts.out_dir.display(),
            report.csv.display(),
            report.run_json.display(),
            report.plot.display(),
            report
                .mcap
                .as_ref()
                .map_or_else(String::new, |m| format!(", {}", m.display()))
        );
    }
    if let Some(p) = &report.profile {
        print_profile(p, report.rows.saturating_sub(1), report.wall);
    }
    if let Some(f) = &report.foxglove {
        // Asked for, so shown even with --quiet: what the live clients got and missed.
        eprintln!("cosim: {f}");
    }
    if let Some(end) = report.terminated() {
        // Said even with --quiet, as an interruption is: the run is shorter than asked.
        eprintln!(
            "cosim: the run was {end}; what ran is in {}",
            opts.out_dir.display()
        );
    }
    Ok(match report.interrupted() {
        Some(signal) => {
            eprintln!(
                "cosim: interrupted by {} at t = {} s; what ran is in {}",
                signal_name(signal),
                report.simulated(),
                opts.out_dir.display()
            );
            ExitCode::from(u8::try_from(exit_status(signal)).unwrap_or(1))
        }
        None => ExitCode::SUCCESS,
    })
}

/// How long a stop request waits for a blocked run loop before the run is ended without it.
const STOP_GRACE: Duration = Duration::from_secs(2);

/// `--call-timeout`: a positive number of seconds, or 0 for none.
fn call_timeout(seconds: f64) -> Result<Option<Duration>> {
    if seconds == 0.0 {
        return Ok(None);
    }
    Duration::try_from_secs_f64(seconds)
        .ok()
        .filter(|d| !d.is_zero())
        .map(Some)
        .with_context(|| {
            format!("--call-timeout {seconds}: give a positive number of seconds (0: no limit)")
        })
}

/// A file-size limit (`ulimit -f`) kills the process by SIGXFSZ at the write that crosses it;
/// ignored, the write fails with EFBIG instead, and the run ends as on a full disk: cleanly,
/// with signals.csv whole up to its last row.
fn ignore_file_size_signal() {
    // SAFETY: setting a signal's disposition to SIG_IGN takes no pointers and runs no code.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// The `--profile` totals (printed even with --quiet: they were asked for).
fn print_profile(p: &cosim_core::engine::Profile, steps: u64, wall: Duration) {
    let per_step = |d: Duration| d.as_secs_f64() * 1e6 / steps.max(1) as f64;
    println!("profile: µs per communication step ({steps} steps)");
    for (name, t) in &p.do_step {
        println!(
            "  {name:<24} fmi2DoStep {:>10.3} ({} calls, {:.3} s)",
            per_step(t.total),
            t.calls,
            t.total.as_secs_f64()
        );
    }
    let loop_ = per_step(wall);
    let sum = per_step(p.do_step_total);
    let rec = per_step(p.recording);
    println!(
        "  sum of fmi2DoStep         {sum:>10.3}  (each timed call includes ~{} ns of the clock)",
        p.clock_overhead.as_nanos()
    );
    println!("  recording (observers)     {rec:>10.3}");
    println!(
        "  run loop                  {loop_:>10.3}  ({:.2}× the fmi2DoStep sum; {:.3} µs master overhead)",
        loop_ / sum.max(1e-12),
        loop_ - sum - rec
    );
}

fn configure_telemetry(t: &mut TelemetrySection, args: &Args) {
    if args.no_telemetry {
        t.enabled = false;
    }
    if !args.listen.is_empty() {
        t.listen = args.listen.clone();
    }
    if !args.connect.is_empty() {
        t.connect = args.connect.clone();
    }
    if let (Some(certificate), Some(private_key), Some(root_ca)) =
        (&args.tls_cert, &args.tls_key, &args.tls_ca)
    {
        t.tls = Some(TlsSection {
            certificate: certificate.clone(),
            private_key: private_key.clone(),
            root_ca: root_ca.clone(),
            mutual: args.tls_mutual,
        });
    }
}

/// One line of response metrics: step metrics when the reference steps, the peak error and its
/// settling when it is constant (disturbance rejection).
pub fn print_metrics(m: &StepMetrics) {
    let secs = |v: Option<f64>| {
        v.map(|x| format!("{x:.3} s"))
            .unwrap_or_else(|| "not reached".into())
    };
    let u = &m.unit;
    let until = m
        .window_end
        .map_or_else(String::new, |e| format!(" until {e} s"));
    if !m.label().eq(&m.signal) {
        println!(
            "  {} after {} at {} s{until}: peak deviation {:.4e} {u}, back within 2 % of it after {}, IAE {:.4e} {u}·s",
            m.signal,
            m.event,
            m.step_time,
            m.peak_deviation,
            secs(m.deviation_settling_time),
            m.iae
        );
    } else if (m.final_reference - m.final_value).abs() <= f64::EPSILON && m.peak_deviation == 0.0 {
        println!("  {} vs {}: no error", m.signal, m.reference);
    } else if m.rise_time.is_some() || m.overshoot_percent > 0.0 {
        println!(
            "  {} vs {}{until}: final {:.4} {u} (target {:.4}), overshoot {:.1} %, rise {}, settling (2 %) {}, IAE {:.4} {u}·s",
            m.signal,
            m.reference,
            m.final_value,
            m.final_reference,
            m.overshoot_percent,
            secs(m.rise_time),
            secs(m.settling_time),
            m.iae
        );
    } else {
        println!(
            "  {} vs {} from {} s{until}: peak deviation {:.4e} {u} (from the value at that time), back within 2 % of it after {}, final error {:.4e} {u} (against the reference), IAE {:.4e} {u}·s",
            m.signal,
            m.reference,
            m.step_time,
            m.peak_deviation,
            secs(m.deviation_settling_time),
            m.steady_state_error,
            m.iae
        );
    }
}
