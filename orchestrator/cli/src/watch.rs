//! `cosim watch`: subscribe to a running (or starting) `cosim run` over Zenoh and print its
//! signals as they arrive.

#[cfg(feature = "zenoh")]
use std::sync::mpsc;
#[cfg(feature = "zenoh")]
use std::time::{Duration, Instant};

use anyhow::Result;
#[cfg(feature = "zenoh")]
use anyhow::anyhow;
#[cfg(feature = "zenoh")]
use cosim_live::watch::{Message, Watcher};
#[cfg(feature = "zenoh")]
use cosim_scenario::TelemetrySection;

/// Arguments of `cosim watch`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    cosim run scenarios/crane_pi.toml --realtime 1 &     # listens on tcp/127.0.0.1:7447\n  \
    cosim watch crane_pi --connect tcp/127.0.0.1:7447\n  \
    cosim watch crane_pi --signals plant.x,ref.x --every 5")]
pub struct Args {
    /// Scenario name of the run to watch (its `name`).
    pub run: String,
    /// Zenoh endpoint of the cosim peer (repeatable).
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    pub connect: Vec<String>,
    /// Endpoint to listen on instead (repeatable), e.g. when cosim is given --connect.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Key-expression prefix.
    #[arg(long, default_value = "cosim")]
    pub prefix: String,
    /// Comma-separated signals to show (default: all).
    #[arg(long, value_delimiter = ',')]
    pub signals: Vec<String>,
    /// Print every N-th frame.
    #[arg(long, default_value_t = 10)]
    pub every: u64,
    /// Give up after this many seconds without any message.
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
    pub timeout: f64,
}

/// Built without Zenoh (the `zenoh` feature off, as scripts/demo.sh builds `cosim`), there is
/// nothing to subscribe with: says how to build it in.
#[cfg(not(feature = "zenoh"))]
pub fn run(args: Args) -> Result<()> {
    anyhow::bail!(
        "cosim watch {}: this cosim was built without Zenoh (scripts/demo.sh builds it so, to \
         build faster); build it with Zenoh with `cargo build --release -p cosim` and run \
         target/release/cosim watch again",
        args.run
    )
}

#[cfg(feature = "zenoh")]
pub fn run(args: Args) -> Result<()> {
    let cfg = TelemetrySection {
        listen: args.listen.clone(),
        connect: if args.listen.is_empty() {
            args.connect.clone()
        } else {
            Vec::new()
        },
        ..TelemetrySection::default()
    };
    let watcher = Watcher::open(&cfg, &args.prefix, &args.run)?;

    let mut columns: Option<(Vec<String>, Vec<usize>)> = None;
    // Frames before the metadata (a subscriber that connected late): ask for it once.
    let mut asked_meta = false;
    let mut last = Instant::now();
    let timeout = Duration::from_secs_f64(args.timeout);
    loop {
        match watcher.recv_timeout(Duration::from_millis(200)) {
            Ok(Message::Meta(meta)) => {
                if columns.is_none() {
                    columns = Some(print_header(&meta, &args)?);
                }
                last = Instant::now();
            }
            Ok(Message::Frame(k, values)) => {
                last = Instant::now();
                if columns.is_none()
                    && !asked_meta
                    && let Some(meta) = watcher.query_meta()
                {
                    columns = Some(print_header(&meta, &args)?);
                }
                asked_meta = true;
                if k % args.every.max(1) != 0 {
                    continue;
                }
                let line: Vec<String> = match &columns {
                    Some((header, picked)) => picked
                        .iter()
                        .zip(header)
                        .map(|(&j, h)| {
                            format!(
                                "{:>w$.6}",
                                values.get(j).copied().unwrap_or(f64::NAN),
                                w = h.len()
                            )
                        })
                        .collect(),
                    None => values.iter().map(|v| format!("{v:.6}")).collect(),
                };
                println!("{}", line.join("  "));
            }
            Ok(Message::Status(status)) => {
                last = Instant::now();
                let state = status["state"].as_str().unwrap_or("?").to_string();
                eprintln!("cosim watch: run '{}' is {state}", args.run);
                if state == "finished" {
                    return Ok(());
                }
                if state == "failed" || state == "interrupted" {
                    return Err(anyhow!("run '{}' {state}", args.run));
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if last.elapsed() > timeout {
                    return Err(anyhow!(
                        "nothing heard from run '{}' on {:?} for {} s (is `cosim run` going, with telemetry on?)",
                        args.run,
                        cfg.connect,
                        args.timeout
                    ));
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(()),
        }
    }
}

/// Prints the header line for the chosen signals and returns it with their frame positions.
#[cfg(feature = "zenoh")]
fn print_header(meta: &serde_json::Value, args: &Args) -> Result<(Vec<String>, Vec<usize>)> {
    let all: Vec<(String, String)> = meta["signals"]
        .as_array()
        .map(|signals| {
            signals
                .iter()
                .map(|s| {
                    (
                        s["name"].as_str().unwrap_or("").to_string(),
                        s["unit"].as_str().unwrap_or("").to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let picked: Vec<usize> = if args.signals.is_empty() {
        (0..all.len()).collect()
    } else {
        let mut v = vec![0];
        for name in &args.signals {
            let j = all.iter().position(|(n, _)| n == name).ok_or_else(|| {
                anyhow!(
                    "--signals: run '{}' has no signal '{name}' (it has: {})",
                    args.run,
                    all.iter()
                        .map(|(n, _)| n.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
            v.push(j);
        }
        v
    };
    let header: Vec<String> = picked
        .iter()
        .map(|&j| format!("{} [{}]", all[j].0, all[j].1))
        .collect();
    println!("{}", header.join("  "));
    Ok((header, picked))
}
