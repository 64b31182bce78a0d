//! `cosim design`: from a plant and a specification to controller parameters, the margins they
//! achieve, a Bode plot and (with `--fmu`) a packaged controller FMU.

use anyhow::{Context, bail};
use control_math::Tf;
use control_math::analysis::{LoopReport, analyze};
use control_math::approx::pade_fo_lag;
use control_math::catalog::{Controller, Plant};
use control_math::design::fo_lag::{SoSpec, symmetrical_optimum};
use control_math::design::fopd::fopd_design;
use control_math::design::lambda::lambda_tuning;
use control_math::design::maione::{maione_fopi, maione_fopi_flat};
use control_math::design::optimal_pi::{PiConstraints, PsoOptions, optimal_pi};
use control_math::design::pd::pd_design;
use control_math::freq::{bode, log_grid};
use control_math::margins::Band;
use cosim_outputs::bode::bode_svg;
use serde::Serialize;
use std::path::{Path, PathBuf};

const EXAMPLES: &str = "Examples (one per method):\n  \
    cosim design lambda --lambda 0.5                           # paper 001 eq. 25\n  \
    cosim design fo-lag --plant neuroarm-motor --wgc 10 --pm 45 --b-max 21.7816\n  \
    cosim design fopi --plant crane-y --alpha 0.7 --pm 43      # paper 002 Table 4\n  \
    cosim design optimal-pi --plant crane-y --ms 1.4,1.6 --mp 1.2,1.4 --seed 1\n  \
    cosim design fopd --plant beam --wcg 250 --pm 65           # paper 003 eq. 16\n  \
    cosim design pd --plant beam --wcg 250 --pm 65 --json\n  \
    cosim design fopd --help                                   # each method lists its options\n\n\
    Plants: neuroarm-motor, crane-x, crane-y, beam, double-integrator, integrator-lag:K,T, tf:NUM;DEN\n\
    (coefficients in descending powers, e.g. tf:1.245;1 1.14 9025).\n\
    Without --b-max the symmetrical optimum fails on purpose: problem (12) of paper 000 has no finite\n\
    minimiser (μ3² decreases as b → ∞). Bode plots go to --out-dir (default results/design).";

/// Design a controller by one of the papers' methods.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Design method.
    #[command(subcommand)]
    pub method: Method,
    /// Print the result as JSON on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    /// Directory for the Bode plot SVG.
    #[arg(long, global = true, default_value = "results/design")]
    pub out_dir: PathBuf,
    /// Package the designed controller as an FMU with these parameters as defaults, into DIR.
    #[arg(long, global = true, value_name = "DIR", num_args = 0..=1, default_missing_value = "target/fmu")]
    pub fmu: Option<PathBuf>,
}

/// The design methods.
#[derive(Debug, clap::Subcommand)]
pub enum Method {
    /// λ-tuned PID with noise filter for the double integrator (paper 001, eq. 25).
    #[command(after_help = "Example:\n  cosim design lambda --lambda 0.1")]
    Lambda {
        /// Closed-loop time constant λ (s), > 0.
        #[arg(long)]
        lambda: f64,
    },
    /// Fractional lag by the symmetrical optimum (paper 000, eq. 12) and its Padé approximation (eq. 16).
    #[command(
        after_help = "Example:\n  cosim design fo-lag --plant neuroarm-motor --wgc 10 --pm 45 --b-max 21.7816 --pade-center 2"
    )]
    FoLag {
        /// Plant (see `cosim design --help`).
        #[arg(long, default_value = "neuroarm-motor")]
        plant: String,
        /// Gain-crossover frequency (rad/s).
        #[arg(long, default_value_t = 10.0)]
        wgc: f64,
        /// Phase margin (degrees).
        #[arg(long, default_value_t = 45.0)]
        pm: f64,
        /// Largest admissible pole time constant b (s): required, problem (12) has no finite minimiser.
        #[arg(long)]
        b_max: Option<f64>,
        /// Order of the Padé approximation.
        #[arg(long, default_value_t = 4)]
        pade_order: usize,
        /// Expansion point of the Padé approximation (rad/s); default 1/√(ab). Paper 000 used 2.
        #[arg(long)]
        pade_center: Option<f64>,
    },
    /// FOPI by Maione's symmetrical-optimum rules (paper 002, section 3).
    #[command(
        after_help = "Example:\n  cosim design fopi --plant crane-y --alpha 0.7 --pm 43\n  cosim design fopi --plant crane-x --alpha 0.7 --flat"
    )]
    Fopi {
        /// Plant K/(s(Ts+1)) (crane-x, crane-y, neuroarm-motor or integrator-lag:K,T).
        #[arg(long, default_value = "crane-y")]
        plant: String,
        /// Fractional order α, 0 < α < 1.
        #[arg(long, default_value_t = 0.7)]
        alpha: f64,
        /// Phase margin PM_α (degrees); required unless --flat.
        #[arg(long, conflicts_with = "flat")]
        pm: Option<f64>,
        /// Choose a for a flat phase at crossover (largest PM) instead of a given PM.
        #[arg(long)]
        flat: bool,
    },
    /// Optimal PI by particle swarm on the load-disturbance IAE with Q/Ms/Mp limits (paper 002, Table 2).
    #[command(
        after_help = "Example:\n  cosim design optimal-pi --plant crane-y --q-max 1.01 --ms 1.4,1.6 --mp 1.2,1.4 --seed 1"
    )]
    OptimalPi {
        /// Plant (rational).
        #[arg(long, default_value = "crane-y")]
        plant: String,
        /// Q^max.
        #[arg(long, default_value_t = 1.01)]
        q_max: f64,
        /// Ms^min,Ms^max.
        #[arg(long, default_value = "1.4,1.6")]
        ms: String,
        /// Mp^min,Mp^max.
        #[arg(long, default_value = "1.2,1.4")]
        mp: String,
        /// RNG seed (same seed, same design).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Particles.
        #[arg(long, default_value_t = 30)]
        particles: usize,
        /// Iterations.
        #[arg(long, default_value_t = 150)]
        iterations: u64,
        /// Upper bound of the K_p and K_i search box.
        #[arg(long, default_value_t = 100.0)]
        gain_max: f64,
    },
    /// FO-PD k_p(1 + k_d s^μ) from ω_cg, PM and flat phase (paper 003, eqs. 8–9).
    #[command(after_help = "Example:\n  cosim design fopd --plant beam --wcg 250 --pm 65")]
    Fopd {
        /// Plant.
        #[arg(long, default_value = "beam")]
        plant: String,
        /// Gain-crossover frequency (rad/s).
        #[arg(long, default_value_t = 250.0)]
        wcg: f64,
        /// Phase margin (degrees).
        #[arg(long, default_value_t = 65.0)]
        pm: f64,
    },
    /// PD k_p(T_d s + 1)/(T_N s + 1) from ω_cg, PM and flat phase (paper 003, eqs. 12–13, corrected).
    #[command(after_help = "Example:\n  cosim design pd --plant beam --wcg 250 --pm 65")]
    Pd {
        /// Plant.
        #[arg(long, default_value = "beam")]
        plant: String,
        /// Gain-crossover frequency (rad/s).
        #[arg(long, default_value_t = 250.0)]
        wcg: f64,
        /// Phase margin (degrees).
        #[arg(long, default_value_t = 65.0)]
        pm: f64,
    },
}

/// What `--json` prints.
#[derive(Debug, Serialize)]
pub struct DesignOutput {
    /// Method name.
    pub method: &'static str,
    /// Plant spec.
    pub plant: String,
    /// The controller.
    pub controller: Controller,
    /// Parameters under the FMU names.
    pub parameters: serde_json::Map<String, serde_json::Value>,
    /// Achieved loop figures.
    pub achieved: LoopReport,
    /// Method-specific details.
    pub details: serde_json::Value,
    /// Bode plot written.
    pub bode_svg: Option<PathBuf>,
    /// FMU written.
    pub fmu: Option<PathBuf>,
}

pub(crate) fn parse_plant(s: &str) -> anyhow::Result<Plant> {
    s.parse::<Plant>().with_context(|| format!("plant '{s}'"))
}

fn pair(s: &str, what: &str) -> anyhow::Result<(f64, f64)> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("{what} expects MIN,MAX, got '{s}'"))?;
    match v.as_slice() {
        [a, b] if a <= b => Ok((*a, *b)),
        _ => bail!("{what} expects MIN,MAX with MIN ≤ MAX, got '{s}'"),
    }
}

/// Band that brackets the loop's interesting frequencies around a crossover `w`.
pub(crate) fn band_around(w: f64) -> Band {
    Band {
        lo: w * 1e-5,
        hi: w * 1e4,
        per_decade: 200,
    }
}

/// Writes a Bode plot of C, G and L = CG.
pub(crate) fn write_bode(path: &Path, title: &str, c: &Tf, g: &Tf, w: f64) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let grid = log_grid(w * 1e-3, w * 1e3, 100)?;
    let l = c.clone().series(g.clone());
    let curves = vec![
        ("C (controller)".to_string(), bode(c, &grid)),
        ("G (plant)".to_string(), bode(g, &grid)),
        ("L = C·G".to_string(), bode(&l, &grid)),
    ];
    bode_svg(path, title, &curves, Some(-180.0))
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Packages `c` as an FMU with its parameters as start values (through the packager executable,
/// see [`super::package`]).
pub(crate) fn package_fmu(c: &Controller, dir: &Path) -> anyhow::Result<PathBuf> {
    let (id, parameters) = c
        .fmu_parameters()
        .ok_or_else(|| anyhow::anyhow!("a general transfer-function controller has no FMU"))?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    super::package::package_controller(id, &parameters, dir)
        .with_context(|| format!("packaging the `{id}` FMU"))
}

fn print_text(o: &DesignOutput) {
    println!("method: {}   plant: {}", o.method, o.plant);
    println!("parameters:");
    for (k, v) in &o.parameters {
        println!("  {k:<6} = {v}");
    }
    print_report(&o.achieved);
    if !o.details.is_null() {
        println!("details: {}", o.details);
    }
    if let Some(p) = &o.bode_svg {
        println!("bode plot: {}", p.display());
    }
    if let Some(p) = &o.fmu {
        println!("fmu: {}", p.display());
    }
}

/// Prints a loop report as text.
pub(crate) fn print_report(r: &LoopReport) {
    let m = &r.margins;
    let f = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.6}"));
    println!("achieved:");
    println!(
        "  gain margin   {} dB at ω = {} rad/s",
        if m.gain_margin.is_finite() {
            format!("{:.3}", m.gain_margin_db)
        } else {
            "∞".into()
        },
        f(m.phase_crossover)
    );
    println!(
        "  phase margin  {:.4}° at ω_gc = {} rad/s",
        m.phase_margin_deg,
        f(m.gain_crossover)
    );
    match r.delay_margin {
        Some(dm) if dm.is_finite() => println!("  delay margin  {dm:.6} s"),
        Some(_) => println!("  delay margin  ∞ (no gain crossover)"),
        None => println!("  delay margin  none: the closed loop is unstable without added delay"),
    }
    println!(
        "  Ms {:.4} (ω {:.4})   Mp {:.4} (ω {:.4})",
        r.ms.value, r.ms.omega, r.mp.value, r.mp.omega
    );
    if let Some(q) = r.q {
        println!("  Q  {:.4}", q.value);
    }
    if let Some(mn) = r.mn {
        println!("  Mn {mn:.4}");
    }
    println!("  dφ/dω at ω_gc {}", f(r.phase_slope_at_wgc));
    if r.stable {
        println!("  closed loop stable ({})", r.stability_method);
    } else {
        println!(
            "  closed loop UNSTABLE: {} pole(s) in the right half plane ({})",
            r.unstable_poles, r.stability_method
        );
    }
}

/// Runs `cosim design`.
/// The controller of the method asked, with its figures.
fn design(method: &Method) -> anyhow::Result<Designed> {
    match method {
        Method::Lambda { lambda } => lambda_design(*lambda),
        Method::FoLag {
            plant,
            wgc,
            pm,
            b_max,
            pade_order,
            pade_center,
        } => fo_lag_design(plant, *wgc, *pm, *b_max, *pade_order, *pade_center),
        Method::Fopi {
            plant,
            alpha,
            pm,
            flat,
        } => fopi_design(plant, *alpha, *pm, *flat),
        Method::OptimalPi {
            plant,
            q_max,
            ms,
            mp,
            seed,
            particles,
            iterations,
            gain_max,
        } => {
            let g = parse_plant(plant)?;
            let (ms_min, ms_max) = pair(ms, "--ms")?;
            let (mp_min, mp_max) = pair(mp, "--mp")?;
            let cons = PiConstraints {
                q_max: *q_max,
                ms_min,
                ms_max,
                mp_min,
                mp_max,
            };
            let o = PsoOptions {
                particles: *particles,
                iterations: *iterations,
                seed: *seed,
                kp_bounds: (0.0, *gain_max),
                ki_bounds: (0.0, *gain_max),
                ..PsoOptions::default()
            };
            optimal_pi_design(g, &cons, &o)
        }
        Method::Fopd { plant, wcg, pm } => fopd_design_of(plant, *wcg, *pm),
        Method::Pd { plant, wcg, pm } => pd_design_of(plant, *wcg, *pm),
    }
}

/// Paper 001: the λ-tuned PID of the double integrator (closed-loop poles at −1/λ).
fn lambda_design(lambda: f64) -> anyhow::Result<Designed> {
    let p = lambda_tuning(lambda)?;
    let c = Controller::Pid {
        kp: p.kp,
        ki: p.ki,
        kd: p.kd,
        tf: p.tf,
    };
    Ok(Designed {
        method: "lambda",
        plant: parse_plant("double-integrator")?,
        controller: c,
        details: serde_json::json!({ "lambda": p.lambda, "closed_loop_poles": -1.0 / p.lambda, "mn_exact": p.kd / p.tf }),
        w_ref: 1.0 / p.lambda,
    })
}

/// Paper 000: the fractional lag of the symmetrical optimum, with the Padé approximation an
/// FMU implements (its centre, gain, zeros and poles in the details).
fn fo_lag_design(
    plant: &str,
    wgc: f64,
    pm: f64,
    b_max: Option<f64>,
    pade_order: usize,
    pade_center: Option<f64>,
) -> anyhow::Result<Designed> {
    let g = parse_plant(plant)?;
    let d = symmetrical_optimum(
        &g.tf,
        &SoSpec {
            wgc,
            pm_deg: pm,
            b_max,
        },
    )
    .context("symmetrical optimum (paper 000, problem 12)")?;
    let l = d.lag;
    let s0 = pade_center.unwrap_or(1.0 / (l.a * l.b).sqrt());
    let z = pade_fo_lag(l.kc, l.a, l.b, l.alpha, pade_order, s0)?;
    let zeros: Vec<f64> = z.zeros.iter().map(|r| -r.re).collect();
    let poles: Vec<f64> = z.poles.iter().map(|r| -r.re).collect();
    Ok(Designed {
        method: "fo-lag",
        plant: g,
        controller: Controller::FoLag {
            kc: l.kc,
            a: l.a,
            b: l.b,
            alpha: l.alpha,
        },
        details: serde_json::json!({ "mu1": l.mu1, "mu3": l.mu3, "at_bound": d.at_bound, "mu3_limit_b_to_inf": d.mu3_limit,
                "pade": { "order": pade_order, "center": s0, "gain": z.gain, "zeros_neg": zeros, "poles_neg": poles } }),
        w_ref: wgc,
    })
}

/// Maione's FOPI rules for a plant K/(s(Ts+1)): a phase margin, or a flat phase.
fn fopi_design(plant: &str, alpha: f64, pm: Option<f64>, flat: bool) -> anyhow::Result<Designed> {
    let g = parse_plant(plant)?;
    let (k, t) = g
        .integrator_lag
        .ok_or_else(|| anyhow::anyhow!("Maione's rules need a plant K/(s(Ts+1))"))?;
    let d = match (pm, flat) {
        (_, true) => maione_fopi_flat(k, t, alpha)?,
        (Some(pm), false) => maione_fopi(k, t, alpha, pm)?,
        (None, false) => bail!("give --pm DEG or --flat"),
    };
    let w = d.wgc;
    Ok(Designed {
        method: "fopi",
        plant: g,
        controller: Controller::Fopi {
            kp: d.kp,
            ki: d.ki,
            alpha: d.alpha,
        },
        details: serde_json::to_value(d)?,
        w_ref: w,
    })
}

/// Paper 002: the PI of least IAE under the robustness constraints, found by the swarm.
fn optimal_pi_design(g: Plant, cons: &PiConstraints, o: &PsoOptions) -> anyhow::Result<Designed> {
    let e = optimal_pi(&g.tf, cons, o).context("optimal PI (paper 002)")?;
    let w = (e.ki / e.kp).max(1e-3) * 10.0;
    Ok(Designed {
        method: "optimal-pi",
        plant: g,
        controller: Controller::Pi { kp: e.kp, ki: e.ki },
        details: serde_json::json!({ "iae": e.iae, "constraints": cons, "pso": o }),
        w_ref: w,
    })
}

/// Paper 003: the FO-PD of the crossover and phase margin (the first solution; all in the
/// details).
fn fopd_design_of(plant: &str, wcg: f64, pm: f64) -> anyhow::Result<Designed> {
    let g = parse_plant(plant)?;
    let sols = fopd_design(&g.tf, wcg, pm).context("FO-PD design (paper 003)")?;
    let f = sols[0];
    Ok(Designed {
        method: "fopd",
        plant: g,
        controller: Controller::Fopd {
            kp: f.kp,
            kd: f.kd,
            mu: f.mu,
        },
        details: serde_json::json!({ "all_solutions": sols }),
        w_ref: wcg,
    })
}

/// Paper 003: the integer-order PD of the same specification, for comparison.
fn pd_design_of(plant: &str, wcg: f64, pm: f64) -> anyhow::Result<Designed> {
    let g = parse_plant(plant)?;
    let sols = pd_design(&g.tf, wcg, pm).context("PD design (paper 003)")?;
    let p = sols[0];
    Ok(Designed {
        method: "pd",
        plant: g,
        controller: Controller::Pd {
            kp: p.kp,
            td: p.td,
            tn: p.tn,
        },
        details: serde_json::json!({ "all_solutions": sols }),
        w_ref: wcg,
    })
}

/// A design: what `run` analyses, plots, packages and prints.
struct Designed {
    method: &'static str,
    plant: Plant,
    controller: Controller,
    /// The method's own figures (`details` in the JSON output).
    details: serde_json::Value,
    /// Where the Bode plot centres when the loop has no gain crossover.
    w_ref: f64,
}

/// Designs by the method asked, then writes its Bode plot (and FMU) and prints the result.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Designed {
        method,
        plant,
        controller,
        details,
        w_ref,
    } = design(&args.method)?;
    let ct = controller.tf()?;
    let achieved = analyze(&controller, &plant.tf, band_around(w_ref), None)?;
    let w_plot = achieved.margins.gain_crossover.unwrap_or(w_ref);
    let svg = args.out_dir.join(format!("{method}_bode.svg"));
    write_bode(
        &svg,
        &format!("{method} on {}", plant.name),
        &ct,
        &plant.tf,
        w_plot,
    )?;
    let fmu = match &args.fmu {
        Some(dir) => Some(package_fmu(&controller, dir)?),
        None => None,
    };
    let parameters = controller
        .parameters()
        .into_iter()
        .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
        .collect();
    let out = DesignOutput {
        method,
        plant: plant.name.clone(),
        controller,
        parameters,
        achieved,
        details,
        bode_svg: Some(svg),
        fmu,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_text(&out);
    }
    Ok(())
}
