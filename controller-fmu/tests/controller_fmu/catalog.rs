//! The design tools' names for the controller FMUs against the FMUs' own declarations.
//!
//! `control_math::catalog::Controller::fmu_parameters` is what `cosim design --fmu` packages a
//! designed controller with: a modelIdentifier and parameter names. They are plain strings in
//! control-math, which cannot see this crate, so a renamed FMU or variable on either side would
//! only show up as a packaging failure at run time. Here every catalog variant's names must be a
//! registered controller and parameters of it that accept the designed values.

use control_math::catalog::Controller;
use controller_fmu::registry;
use controller_fmu::variables::Causality;

/// One value of every catalog variant, in the catalog's command-line form (the papers' values,
/// as in `control_math::catalog`'s documentation).
const EXAMPLES: &[&str] = &[
    "pid:4,2,3,0.125",
    "pi:25.32,31.1",
    "fopi:6.0389,11.9823,0.7",
    "fo-lag:6.6517,0.0114243,21.7816,0.503186",
    "pd:9727.8,0.0177,8.7029e-4",
    "fopd:465.9,1.65,0.728",
    "tf:1 2;1 3 5",
];

/// Position of `c`'s variant. Exhaustive on purpose: a new catalog variant does not compile here
/// until it is given an example above.
fn variant(c: &Controller) -> usize {
    match c {
        Controller::Pid { .. } => 0,
        Controller::Pi { .. } => 1,
        Controller::Fopi { .. } => 2,
        Controller::FoLag { .. } => 3,
        Controller::Pd { .. } => 4,
        Controller::Fopd { .. } => 5,
        Controller::Tf { .. } => 6,
    }
}

fn every_variant() -> Vec<Controller> {
    let all: Vec<Controller> = EXAMPLES
        .iter()
        .map(|s| {
            s.parse()
                .unwrap_or_else(|e| panic!("catalog example {s}: {e}"))
        })
        .collect();
    let mut seen: Vec<usize> = all.iter().map(variant).collect();
    seen.sort_unstable();
    assert_eq!(
        seen,
        (0..EXAMPLES.len()).collect::<Vec<_>>(),
        "one example per catalog variant"
    );
    all
}

#[test]
fn catalog_names_are_the_controller_fmus_parameters() {
    let mut packaged = 0;
    for c in every_variant() {
        let Some((id, parameters)) = c.fmu_parameters() else {
            assert!(
                matches!(c, Controller::Tf { .. }),
                "{c:?}: only a general transfer function has no FMU"
            );
            continue;
        };
        packaged += 1;
        let known: Vec<&str> = registry::CONTROLLERS
            .iter()
            .map(|i| i.model_identifier.as_ref())
            .collect();
        let info = registry::find(id).unwrap_or_else(|| {
            panic!("{c:?}: the catalog packages FMU `{id}`, which is not registered ({known:?})")
        });
        assert!(!parameters.is_empty(), "{c:?}: no parameters for `{id}`");
        let parameters_of_id: Vec<&str> = info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .map(|v| v.name.as_ref())
            .collect();
        let mut names = std::collections::HashSet::new();
        for &(name, value) in &parameters {
            assert!(names.insert(name), "{c:?}: `{name}` given twice");
            let v = info.variable(name).unwrap_or_else(|| {
                panic!(
                    "{c:?}: FMU `{id}` has no variable `{name}` (its parameters: {parameters_of_id:?})"
                )
            });
            assert_eq!(
                v.causality,
                Causality::Parameter,
                "{c:?}: `{id}.{name}` is not a parameter (its parameters: {parameters_of_id:?})"
            );
            let starts = info
                .apply_overrides(&[(name.to_string(), value)])
                .unwrap_or_else(|e| panic!("{c:?}: `{id}` rejects {name} = {value}: {e}"));
            assert_eq!(starts[v.vr as usize], value, "{c:?}: `{id}.{name}`");
        }
        // All at once, as the packager applies them.
        let overrides: Vec<(String, f64)> = parameters
            .iter()
            .map(|&(n, v)| (n.to_string(), v))
            .collect();
        info.apply_overrides(&overrides)
            .unwrap_or_else(|e| panic!("{c:?}: `{id}` rejects {overrides:?}: {e}"));
        // The parts agree with the whole.
        assert_eq!(c.model_identifier(), Some(id));
        assert_eq!(c.parameters(), parameters);
    }
    assert_eq!(packaged, EXAMPLES.len() - 1);
}

/// The check above bites: a drifted name is not a parameter of the FMU.
#[test]
fn a_drifted_name_is_caught() {
    let pi = registry::find("pi").unwrap();
    assert!(pi.variable("Kp").is_some());
    assert!(pi.variable("kp").is_none());
    assert!(pi.apply_overrides(&[("kp".into(), 1.0)]).is_err());
    assert!(registry::find("fo-lag").is_none());
}
