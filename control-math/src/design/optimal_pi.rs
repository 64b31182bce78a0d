//! Optimal PI by particle swarm (paper 002, section 2): minimise the IAE of the load-disturbance
//! response plus penalties `p·max(0, violation)` on Q, Ms and Mp (Table 2), 30 particles,
//! 150 iterations, as the paper. The swarm is argmin's `ParticleSwarm` driven by a seeded ChaCha
//! generator, so a seed reproduces a design bit for bit.
//!
//! The IAE is that of the output after a unit step at the plant input (`r = 0`), computed from the
//! exact discretisation of the closed loop over 12 time constants of its slowest pole. For
//! integral control `∫e dt = 1/K_i` exactly, so IAE ≥ 1/K_i with equality for a non-oscillating
//! response; the Q ≤ 1.01 constraint keeps the optimum near that bound.

use crate::error::{Error, Result, from_argmin};
use crate::margins::{Band, mp, ms, q_measure};
use crate::metrics::iae;
use crate::statespace::{Ss, close_loop, error_feedback};
use crate::tf::Tf;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Table 2's constraints.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PiConstraints {
    /// Q^max.
    pub q_max: f64,
    /// Ms^min.
    pub ms_min: f64,
    /// Ms^max.
    pub ms_max: f64,
    /// Mp^min.
    pub mp_min: f64,
    /// Mp^max.
    pub mp_max: f64,
}

/// Swarm settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PsoOptions {
    /// Particles (paper: 30).
    pub particles: usize,
    /// Iterations (paper: 150).
    pub iterations: u64,
    /// RNG seed.
    pub seed: u64,
    /// Search box for K_p.
    pub kp_bounds: (f64, f64),
    /// Search box for K_i.
    pub ki_bounds: (f64, f64),
    /// Penalty coefficient p_i (paper: "for example 10 million").
    pub penalty: f64,
}

impl Default for PsoOptions {
    fn default() -> Self {
        Self {
            particles: 30,
            iterations: 150,
            seed: 1,
            kp_bounds: (0.0, 100.0),
            ki_bounds: (0.0, 100.0),
            penalty: 1e7,
        }
    }
}

/// Figures of one PI candidate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PiEvaluation {
    /// K_p.
    pub kp: f64,
    /// K_i.
    pub ki: f64,
    /// IAE of the unit load-disturbance response.
    pub iae: f64,
    /// Q.
    pub q: f64,
    /// Ms.
    pub ms: f64,
    /// Mp.
    pub mp: f64,
    /// Sum of constraint violations (0 if feasible).
    pub violation: f64,
}

/// Computes IAE, Q, Ms, Mp of `K_p + K_i/s` on `plant`. Err if the loop is unstable.
pub fn evaluate_pi(
    plant: &Tf,
    plant_ss: &Ss,
    kp: f64,
    ki: f64,
    cons: &PiConstraints,
    band: Band,
) -> Result<PiEvaluation> {
    let c = Tf::rational(&[kp, ki], &[1.0, 0.0])?;
    let cl = close_loop(plant_ss, &error_feedback(&Ss::from_tf(&c)?, None))?;
    let poles = cl.poles();
    let slowest = poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
    if slowest.is_nan() || slowest <= 0.0 {
        return Err(Error::Unstable(format!("PI K_p = {kp}, K_i = {ki}")));
    }
    let t_end = (12.0 / slowest).clamp(1e-3, 1e5);
    let (t, y) = cl.simulate(t_end, t_end / 4000.0, &|_| vec![0.0, 1.0])?;
    let iae_v = iae(&t, &y[0]);
    let l = c.clone().series(plant.clone());
    let q = q_measure(&c, plant, ki, band)?.value;
    let ms_v = ms(&l, band)?.value;
    let mp_v = mp(&l, band)?.value;
    let violation = (q - cons.q_max).max(0.0)
        + (mp_v - cons.mp_max).max(0.0)
        + (cons.mp_min - mp_v).max(0.0)
        + (ms_v - cons.ms_max).max(0.0)
        + (cons.ms_min - ms_v).max(0.0);
    Ok(PiEvaluation {
        kp,
        ki,
        iae: iae_v,
        q,
        ms: ms_v,
        mp: mp_v,
        violation,
    })
}

struct Problem<'a> {
    plant: &'a Tf,
    plant_ss: Ss,
    cons: PiConstraints,
    penalty: f64,
    band: Band,
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let (kp, ki) = (p[0], p[1]);
        Ok(
            match evaluate_pi(self.plant, &self.plant_ss, kp, ki, &self.cons, self.band) {
                Ok(e) => e.iae + self.penalty * e.violation,
                Err(_) => 1e3 * self.penalty, // unstable or not evaluable
            },
        )
    }
}

/// Band used inside the swarm (coarser, still Brent-refined peaks) and for the final report.
fn bands() -> (Band, Band) {
    (
        Band {
            lo: 1e-3,
            hi: 1e4,
            per_decade: 40,
        },
        Band {
            lo: 1e-4,
            hi: 1e5,
            per_decade: 400,
        },
    )
}

/// Runs the swarm on a rational plant. Err(ConstraintNotMet) if the best particle is infeasible.
pub fn optimal_pi(plant: &Tf, cons: &PiConstraints, o: &PsoOptions) -> Result<PiEvaluation> {
    if o.particles < 2 || o.iterations == 0 {
        return Err(Error::InvalidArgument(
            "need ≥ 2 particles and ≥ 1 iteration".into(),
        ));
    }
    let (lo, hi) = (
        vec![o.kp_bounds.0, o.ki_bounds.0],
        vec![o.kp_bounds.1, o.ki_bounds.1],
    );
    if !(lo[0] < hi[0] && lo[1] < hi[1]) {
        return Err(Error::InvalidArgument("empty search box".into()));
    }
    let (coarse, fine) = bands();
    let plant_ss = Ss::from_tf(plant)?;
    let problem = Problem {
        plant,
        plant_ss: plant_ss.clone(),
        cons: *cons,
        penalty: o.penalty,
        band: coarse,
    };
    let solver = ParticleSwarm::new((lo, hi), o.particles)
        .with_rng_generator(ChaCha8Rng::seed_from_u64(o.seed));
    let res = Executor::new(problem, solver)
        .configure(|s| s.max_iters(o.iterations))
        .run()
        .map_err(|e| from_argmin("particle swarm", e))?;
    let best = res
        .state()
        .get_best_param()
        .map(|p| p.position.clone())
        .ok_or_else(|| Error::Numerical("swarm returned no particle".into()))?;
    let e = evaluate_pi(plant, &plant_ss, best[0], best[1], cons, fine)?;
    if e.violation > 1e-6 {
        return Err(Error::ConstraintNotMet(format!(
            "best PI K_p = {:.4}, K_i = {:.4} has Q = {:.4}, Ms = {:.4}, Mp = {:.4} (violation {:.3e})",
            e.kp, e.ki, e.q, e.ms, e.mp, e.violation
        )));
    }
    Ok(e)
}
