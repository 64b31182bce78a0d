//! The papers' plants and controllers as values, with a compact text form for command lines:
//! `pi:25.32,31.1`, `fopi:6.0389,11.9823,0.7`, `pid:4,2,3,0.125` (k_p, k_i, k_d, T_f),
//! `fo-lag:6.6517,0.0114243,21.7816,0.503186` (K_c, a, b, α), `pd:9727.8,0.0177,8.7029e-4`
//! (k_p, T_d, T_N), `fopd:465.9,1.65,0.728` (k_p, k_d, μ), `tf:1 2;1 3 5` (num; den, descending).
//! Plants: `neuroarm-motor`, `crane-x`, `crane-y`, `beam`, `double-integrator`,
//! `integrator-lag:K,T` (= K/(s(Ts+1))), `tf:num;den`.

use crate::error::{Error, Result};
use crate::tf::Tf;
use serde::Serialize;

/// `K_c((a s + 1)/(b s + 1))^α`.
pub fn fo_lag(kc: f64, a: f64, b: f64, alpha: f64) -> Tf {
    Tf::gain(kc).series(
        Tf::Rational {
            num: vec![a, 1.0],
            den: vec![b, 1.0],
        }
        .powf(alpha),
    )
}

/// `K/(s(T s + 1))`.
pub fn integrator_lag(k: f64, t: f64) -> Tf {
    Tf::Rational {
        num: vec![k],
        den: vec![t, 1.0, 0.0],
    }
}

/// A controller of the papers, with the parameter names of the FMUs.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Controller {
    /// Paper 001: `(k_d s² + k_p s + k_i)/(s(T_f s + 1))` (eq. 15; eq. 13 structure in time).
    Pid {
        /// k_p.
        kp: f64,
        /// k_i.
        ki: f64,
        /// k_d.
        kd: f64,
        /// T_f.
        tf: f64,
    },
    /// Paper 002: `K_p + K_i/s`.
    Pi {
        /// K_p.
        kp: f64,
        /// K_i.
        ki: f64,
    },
    /// Paper 002: `K_p + K_i/s^α`.
    Fopi {
        /// K_p.
        kp: f64,
        /// K_i.
        ki: f64,
        /// α.
        alpha: f64,
    },
    /// Paper 000: `K_c((a s+1)/(b s+1))^α`.
    FoLag {
        /// K_c.
        kc: f64,
        /// a.
        a: f64,
        /// b.
        b: f64,
        /// α.
        alpha: f64,
    },
    /// Paper 003: `k_p(T_d s + 1)/(T_N s + 1)`.
    Pd {
        /// k_p.
        kp: f64,
        /// T_d.
        td: f64,
        /// T_N.
        tn: f64,
    },
    /// Paper 003: `k_p(1 + k_d s^μ)`.
    Fopd {
        /// k_p.
        kp: f64,
        /// k_d.
        kd: f64,
        /// μ.
        mu: f64,
    },
    /// Any rational controller.
    Tf {
        /// Numerator (descending).
        num: Vec<f64>,
        /// Denominator (descending).
        den: Vec<f64>,
    },
}

impl Controller {
    /// Transfer function of the feedback path.
    pub fn tf(&self) -> Result<Tf> {
        Ok(match self {
            Controller::Pid { kp, ki, kd, tf } => Tf::rational(&[*kd, *kp, *ki], &[*tf, 1.0, 0.0])?,
            Controller::Pi { kp, ki } => Tf::rational(&[*kp, *ki], &[1.0, 0.0])?,
            Controller::Fopi { kp, ki, alpha } => {
                Tf::gain(*kp).parallel(Tf::gain(*ki).series(Tf::s_pow(-alpha)))
            }
            Controller::FoLag { kc, a, b, alpha } => fo_lag(*kc, *a, *b, *alpha),
            Controller::Pd { kp, td, tn } => Tf::rational(&[kp * td, *kp], &[*tn, 1.0])?,
            Controller::Fopd { kp, kd, mu } => {
                Tf::gain(*kp).series(Tf::gain(1.0).parallel(Tf::gain(*kd).series(Tf::s_pow(*mu))))
            }
            Controller::Tf { num, den } => Tf::rational(num, den)?,
        })
    }

    /// Integral gain `lim_{s→0} s·C(s)` where the controller has one.
    pub fn integral_gain(&self) -> Option<f64> {
        match self {
            Controller::Pid { ki, .. }
            | Controller::Pi { ki, .. }
            | Controller::Fopi { ki, .. } => Some(*ki),
            _ => None,
        }
    }

    /// FMU model identifier (the architecture's contract), if the controller has an FMU.
    pub fn model_identifier(&self) -> Option<&'static str> {
        Some(match self {
            Controller::Pid { .. } => "pid",
            Controller::Pi { .. } => "pi",
            Controller::Fopi { .. } => "fopi",
            Controller::FoLag { .. } => "fo_lag",
            Controller::Pd { .. } => "pd",
            Controller::Fopd { .. } => "fopd",
            Controller::Tf { .. } => return None,
        })
    }

    /// What packaging this controller as an FMU takes: the FMU's model identifier and the
    /// parameter start values under the FMU's variable names, or `None` for a general transfer
    /// function (no FMU). The one mapping from a catalog value to a controller FMU: `cosim design
    /// --fmu` packages with it, and `controller-fmu/tests/catalog.rs` checks every name against
    /// the FMUs' own declarations.
    pub fn fmu_parameters(&self) -> Option<(&'static str, Vec<(&'static str, f64)>)> {
        Some((self.model_identifier()?, self.parameters()))
    }

    /// Parameters under the FMUs' names (the papers' symbols).
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match self {
            Controller::Pid { kp, ki, kd, tf } => {
                vec![("kp", *kp), ("ki", *ki), ("kd", *kd), ("Tf", *tf)]
            }
            Controller::Pi { kp, ki } => vec![("Kp", *kp), ("Ki", *ki)],
            Controller::Fopi { kp, ki, alpha } => vec![("Kp", *kp), ("Ki", *ki), ("alpha", *alpha)],
            Controller::FoLag { kc, a, b, alpha } => {
                vec![("Kc", *kc), ("a", *a), ("b", *b), ("alpha", *alpha)]
            }
            Controller::Pd { kp, td, tn } => vec![("kp", *kp), ("Td", *td), ("TN", *tn)],
            Controller::Fopd { kp, kd, mu } => vec![("kp", *kp), ("kd", *kd), ("mu", *mu)],
            Controller::Tf { .. } => Vec::new(),
        }
    }
}

fn numbers(s: &str, n: Option<usize>, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| Error::InvalidArgument(format!("{what}: '{t}' is not a number")))
        })
        .collect::<Result<_>>()?;
    if let Some(n) = n
        && v.len() != n
    {
        return Err(Error::InvalidArgument(format!(
            "{what} takes {n} numbers, got {}",
            v.len()
        )));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::InvalidArgument(format!(
            "{what}: numbers must be finite"
        )));
    }
    Ok(v)
}

fn tf_parts(body: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let (n, d) = body.split_once(';').ok_or_else(|| {
        Error::InvalidArgument("tf:NUM;DEN expects a ';' between numerator and denominator".into())
    })?;
    Ok((
        numbers(n, None, "numerator")?,
        numbers(d, None, "denominator")?,
    ))
}

impl std::str::FromStr for Controller {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let (kind, body) = s.split_once(':').ok_or_else(|| {
            Error::InvalidArgument(format!(
                "controller '{s}' must look like KIND:PARAMS, e.g. pi:25.32,31.1"
            ))
        })?;
        Ok(match kind {
            "pid" => {
                let v = numbers(body, Some(4), "pid:kp,ki,kd,Tf")?;
                Controller::Pid {
                    kp: v[0],
                    ki: v[1],
                    kd: v[2],
                    tf: v[3],
                }
            }
            "pi" => {
                let v = numbers(body, Some(2), "pi:Kp,Ki")?;
                Controller::Pi { kp: v[0], ki: v[1] }
            }
            "fopi" => {
                let v = numbers(body, Some(3), "fopi:Kp,Ki,alpha")?;
                Controller::Fopi {
                    kp: v[0],
                    ki: v[1],
                    alpha: v[2],
                }
            }
            "fo-lag" => {
                let v = numbers(body, Some(4), "fo-lag:Kc,a,b,alpha")?;
                Controller::FoLag {
                    kc: v[0],
                    a: v[1],
                    b: v[2],
                    alpha: v[3],
                }
            }
            "pd" => {
                let v = numbers(body, Some(3), "pd:kp,Td,TN")?;
                Controller::Pd {
                    kp: v[0],
                    td: v[1],
                    tn: v[2],
                }
            }
            "fopd" => {
                let v = numbers(body, Some(3), "fopd:kp,kd,mu")?;
                Controller::Fopd {
                    kp: v[0],
                    kd: v[1],
                    mu: v[2],
                }
            }
            "tf" => {
                let (num, den) = tf_parts(body)?;
                Tf::rational(&num, &den)?;
                Controller::Tf { num, den }
            }
            other => {
                return Err(Error::InvalidArgument(format!(
                    "unknown controller kind '{other}' (pid, pi, fopi, fo-lag, pd, fopd, tf)"
                )));
            }
        })
    }
}

/// A named plant of the papers, or a user transfer function.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plant {
    /// Name or spec it was built from.
    pub name: String,
    /// Its transfer function.
    pub tf: Tf,
    /// `(K, T)` if the plant is `K/(s(Ts+1))` (what Maione's rules need).
    pub integrator_lag: Option<(f64, f64)>,
}

/// Paper 000 eq. 7–8 from the RE 36 data sheet: `K = 1/k_e`, `T = j_m r/(k_m k_e)` with
/// `k_e = 215 rpm/V` as speed constant, i.e. `1/k_e = 215·2π/60` (rad/s)/V.
pub fn neuroarm_motor_from_datasheet() -> (f64, f64) {
    let jm = 65.2e-7; // 65.2 g·cm² in kg·m²
    let r = 1.71;
    let km = 44.5e-3;
    let k = 215.0 * 2.0 * std::f64::consts::PI / 60.0;
    let ke = 1.0 / k;
    (k, jm * r / (km * ke))
}

impl std::str::FromStr for Plant {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let il = |k: f64, t: f64| Plant {
            name: s.to_string(),
            tf: integrator_lag(k, t),
            integrator_lag: Some((k, t)),
        };
        Ok(match s.split_once(':') {
            None => match s {
                "neuroarm-motor" => il(22.515, 0.0056409),
                "crane-x" => il(0.3075, 0.1906),
                "crane-y" => il(0.3176, 0.1066),
                "beam" => Plant {
                    name: s.into(),
                    tf: Tf::rational(&[1.245], &[1.0, 1.14, 9025.0])?,
                    integrator_lag: None,
                },
                "double-integrator" => Plant {
                    name: s.into(),
                    tf: Tf::rational(&[1.0], &[1.0, 0.0, 0.0])?,
                    integrator_lag: None,
                },
                other => {
                    return Err(Error::InvalidArgument(format!(
                        "unknown plant '{other}' (neuroarm-motor, crane-x, crane-y, beam, double-integrator, \
                         integrator-lag:K,T, tf:NUM;DEN)"
                    )));
                }
            },
            Some(("integrator-lag", body)) => {
                let v = numbers(body, Some(2), "integrator-lag:K,T")?;
                il(v[0], v[1])
            }
            Some(("tf", body)) => {
                let (num, den) = tf_parts(body)?;
                Plant {
                    name: s.into(),
                    tf: Tf::rational(&num, &den)?,
                    integrator_lag: None,
                }
            }
            Some((k, _)) => {
                return Err(Error::InvalidArgument(format!("unknown plant kind '{k}'")));
            }
        })
    }
}
