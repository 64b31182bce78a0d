//! The Monte Carlo studies of `docs/monte-carlo.md`: each a `cosim sweep` of a paper's scenario,
//! defined once here, so the command that regenerates the page, the page's own description of
//! each study and the staleness test all run the same plan.

use std::path::Path;

use cosim_study::StudyError;
use cosim_study::design::Design;
use cosim_study::plan::Plan;

/// One study: the arguments of a `cosim sweep` and what the page says about them.
#[derive(Debug, Clone, Copy)]
pub struct Study {
    /// The folder of its files under `docs/monte-carlo/`.
    pub name: &'static str,
    /// The scenario, relative to the repository root.
    pub scenario: &'static str,
    /// `--set KEY=VALUE`: one value each, applied to every run.
    pub set: &'static [&'static str],
    /// `--sample KEY=DISTRIBUTION`.
    pub sample: &'static [&'static str],
    pub runs: usize,
    pub seed: u64,
    pub lhs: bool,
}

/// Paper 001: the three link masses (and inertias) uniform within ±30 %, a Latin hypercube.
/// The runs stop at 9.99 s, before the scenario's load step at 10 s, so the metrics are those
/// of the reference step.
pub const NEUROARM_MASSES: Study = Study {
    name: "neuroarm_pid_masses",
    scenario: "scenarios/neuroarm_pid.toml",
    set: &["run.stop_time=9.99"],
    sample: &[
        "plant.mass_scale.link1=uniform(0.7,1.3)",
        "plant.mass_scale.link2=uniform(0.7,1.3)",
        "plant.mass_scale.link3=uniform(0.7,1.3)",
    ],
    runs: 200,
    seed: 1,
    lhs: true,
};

/// Paper 002: the x drive's gain ×[1, 8] log-uniform and an input delay of 0…20 communication
/// steps of 10 ms. The input disturbance at 5 s is switched off, so the metrics are those of
/// the reference step, as in the paper's Fig. 5. The PI and the FOPI face the same plants
/// (same seed).
const fn crane(name: &'static str, scenario: &'static str) -> Study {
    Study {
        name,
        scenario,
        set: &["disturbance.0.signal.final=0.0"],
        sample: &[
            "plant.gain_scale.ux=loguniform(1,8)",
            "plant.input_delay.ux=randint(0,20)",
        ],
        runs: 200,
        seed: 1,
        lhs: false,
    }
}

pub const CRANE_PI: Study = crane("crane_pi_gain_delay", "scenarios/crane_pi.toml");
pub const CRANE_FOPI: Study = crane("crane_fopi_gain_delay", "scenarios/crane_fopi.toml");

/// Every study, in the page's order.
pub const STUDIES: [Study; 3] = [NEUROARM_MASSES, CRANE_PI, CRANE_FOPI];

impl Study {
    fn strings(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    /// The sweep's design.
    pub fn design(&self) -> Result<Design, StudyError> {
        Ok(Design::parse(
            &Self::strings(self.set),
            &Self::strings(self.sample),
            Some(self.runs),
            self.seed,
            self.lhs,
        )?)
    }

    /// The plan, made from the scenario in the repository at `repo` as it is now.
    pub fn plan(&self, repo: &Path) -> Result<Plan, StudyError> {
        Plan::make(&repo.join(self.scenario), self.design()?)
    }

    /// The same sweep as a `cosim sweep` command line, from the repository root.
    pub fn command(&self) -> String {
        let mut c = format!("cosim sweep {}", self.scenario);
        for s in self.set {
            c += &format!(" --set {s}");
        }
        for s in self.sample {
            c += &format!(" --sample '{s}'");
        }
        c += &format!(" --runs {} --seed {}", self.runs, self.seed);
        if self.lhs {
            c += " --lhs";
        }
        c
    }
}
