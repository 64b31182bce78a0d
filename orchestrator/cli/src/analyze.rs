//! `cosim analyze`: margins and sensitivity figures of a controller–plant pair, nominal and with
//! an added delay or a plant-gain error, with a Bode plot.

use super::design::{band_around, parse_plant, print_report, write_bode};
use anyhow::Context;
use control_math::Tf;
use control_math::analysis::{LoopReport, StepReport, analyze, step_report};
use control_math::approx::ApproxOptions;
use control_math::catalog::Controller;
use serde::Serialize;
use std::path::PathBuf;

const EXAMPLES: &str = "Examples:\n  \
    cosim analyze --controller pi:25.32,31.1 --plant crane-x\n  \
    cosim analyze --controller fopi:6.0389,11.9823,0.7 --plant integrator-lag:0.26819,0.1042 --oustaloup 4,0.1,100\n  \
    cosim analyze --controller pi:31.45,28 --plant crane-y --delay 0.05,0.1 --gain 2,4,8 --json\n  \
    cosim analyze --controller fopd:465.9,1.65,0.728 --plant beam --bode results/beam.svg\n  \
    cosim analyze --controller pid:4,2,3,0.125 --plant double-integrator --step\n\n\
    Controllers: pid:kp,ki,kd,Tf  pi:Kp,Ki  fopi:Kp,Ki,alpha  fo-lag:Kc,a,b,alpha  pd:kp,Td,TN\n\
    fopd:kp,kd,mu  tf:NUM;DEN.  Plants as in `cosim design --help`.\n\
    Each --delay τ adds e^(-τs) to the loop; each --gain k multiplies the plant gain (one case each,\n\
    after the nominal one). Fractional operators are evaluated exactly on jω unless --oustaloup.";

/// Analyse a controller–plant pair.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Controller, KIND:PARAMS (see below).
    #[arg(long)]
    pub controller: String,
    /// Plant name or spec.
    #[arg(long)]
    pub plant: String,
    /// Added loop delays τ (s), comma-separated; one case each.
    #[arg(long, value_delimiter = ',')]
    pub delay: Vec<f64>,
    /// Plant-gain factors k, comma-separated; one case each.
    #[arg(long, value_delimiter = ',')]
    pub gain: Vec<f64>,
    /// Evaluate s^α through Oustaloup N,ω_l,ω_h (what an implementation runs) instead of exactly.
    #[arg(long)]
    pub oustaloup: Option<String>,
    /// Also simulate a unit reference step and a unit load step (metrics per case).
    #[arg(long)]
    pub step: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Bode plot of the nominal loop (SVG).
    #[arg(long, default_value = "results/analyze/bode.svg")]
    pub bode: PathBuf,
}

/// One analysed case.
#[derive(Debug, Serialize)]
pub struct Case {
    /// Added delay (s).
    pub delay: f64,
    /// Plant-gain factor.
    pub gain: f64,
    /// Figures.
    pub report: LoopReport,
    /// Time-domain figures (with `--step`; absent if the closed loop is unstable).
    pub step: Option<StepReport>,
}

/// What `--json` prints.
#[derive(Debug, Serialize)]
pub struct AnalyzeOutput {
    /// Controller.
    pub controller: Controller,
    /// Plant spec.
    pub plant: String,
    /// Nominal first, then each delay, then each gain.
    pub cases: Vec<Case>,
    /// Bode plot written.
    pub bode_svg: PathBuf,
}

fn approx(spec: &str) -> anyhow::Result<ApproxOptions> {
    let v: Vec<&str> = spec.split(',').collect();
    let bad = || anyhow::anyhow!("--oustaloup expects N,WL,WH, got '{spec}'");
    if v.len() != 3 {
        return Err(bad());
    }
    Ok(ApproxOptions {
        oustaloup_n: v[0].trim().parse().map_err(|_| bad())?,
        w_l: v[1].trim().parse().map_err(|_| bad())?,
        w_h: v[2].trim().parse().map_err(|_| bad())?,
        ..ApproxOptions::papers()
    })
}

/// Runs `cosim analyze`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let c: Controller = args
        .controller
        .parse()
        .with_context(|| format!("controller '{}'", args.controller))?;
    let plant = parse_plant(&args.plant)?;
    let o = args.oustaloup.as_deref().map(approx).transpose()?;
    let nominal_probe = analyze(&c, &plant.tf, band_around(1.0), o.as_ref())?;
    let w = nominal_probe.margins.gain_crossover.unwrap_or(1.0);
    let band = band_around(w);
    let mut cases = Vec::new();
    let mut variants: Vec<(f64, f64)> = vec![(0.0, 1.0)];
    variants.extend(args.delay.iter().map(|&d| (d, 1.0)));
    variants.extend(args.gain.iter().map(|&k| (0.0, k)));
    for (d, k) in variants {
        if !(k.is_finite() && k > 0.0) {
            anyhow::bail!("--gain factors must be > 0, got {k}");
        }
        let mut g = Tf::gain(k).series(plant.tf.clone());
        if d != 0.0 {
            g = g.series(Tf::delay(d)?);
        }
        let report = analyze(&c, &g, band, o.as_ref())
            .with_context(|| format!("case delay {d} s, gain ×{k}"))?;
        let step = if args.step {
            let wgc = report.margins.gain_crossover.unwrap_or(w);
            match step_report(&c, &g, wgc) {
                // an unstable case has margins but no step response to measure
                Err(control_math::Error::Unstable(_)) => None,
                other => {
                    Some(other.with_context(|| format!("step responses, delay {d} s, gain ×{k}"))?)
                }
            }
        } else {
            None
        };
        cases.push(Case {
            delay: d,
            gain: k,
            report,
            step,
        });
    }
    let ct = match &o {
        Some(o) => control_math::approx::rationalize(&c.tf()?, o)?,
        None => c.tf()?,
    };
    write_bode(
        &args.bode,
        &format!("{} on {}", args.controller, plant.name),
        &ct,
        &plant.tf,
        w,
    )?;
    let out = AnalyzeOutput {
        controller: c,
        plant: plant.name.clone(),
        cases,
        bode_svg: args.bode.clone(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        for case in &out.cases {
            println!("case: delay {} s, plant gain ×{}", case.delay, case.gain);
            print_report(&case.report);
            if let Some(st) = &case.step {
                let r = &st.reference;
                println!(
                    "  reference step: overshoot {:.3} %, rise (10–90 %) {:.5} s, settling (2 %) {:.5} s, IAE {:.6}, ISE {:.6}",
                    r.overshoot, r.rise_time, r.settling_time, st.iae, st.ise
                );
                println!(
                    "  load step: IAE {:.6}, peak {:.6}",
                    st.load_iae, st.load_peak
                );
            }
        }
        println!("bode plot: {}", out.bode_svg.display());
    }
    Ok(())
}
