//! The general form's FMUs and connections (`[[fmu]]`, `[[connection]]`, what a system built
//! in code writes) as the controller form the export maps: each `[[fmu]]` becomes a
//! `[[controller]]` whose `inputs` are the connections into it and whose `outputs` are the
//! connections from it onto the plant. The engine builds the same system from both forms (a
//! connection is a connection), so the exported system is the one the scenario runs.

use std::borrow::Cow;

use cosim_scenario::{ControllerSection, Scenario};

use super::{ExportError, PLANT, Result};

/// The scenario in the controller form: itself when it has no `[[fmu]]` and no
/// `[[connection]]`. A connection the controller form cannot hold (a scale or offset, one that
/// neither enters an FMU nor leaves one for the plant, a second feed of one input) is refused,
/// naming it.
pub(super) fn controller_form(scenario: &Scenario) -> Result<Cow<'_, Scenario>> {
    if scenario.fmus.is_empty() && scenario.connections.is_empty() {
        return Ok(Cow::Borrowed(scenario));
    }
    let mut out = scenario.clone();
    out.fmus.clear();
    out.connections.clear();
    for f in &scenario.fmus {
        if out.controllers.iter().any(|c| c.name == f.name) {
            return Err(ExportError::Invalid(format!(
                "fmu '{}': a [[controller]] has that name too; fix: rename one",
                f.name
            )));
        }
        out.controllers.push(ControllerSection {
            name: f.name.clone(),
            fmu: f.path.clone(),
            parameters: f.parameters.clone(),
            inputs: Default::default(),
            outputs: Default::default(),
            step_multiple: f.step_multiple,
            host: f.host.clone(),
            call_timeout: f.call_timeout,
            on_fault: f.on_fault,
            snapshot_every: f.snapshot_every,
        });
    }
    let first_fmu = scenario.controllers.len();
    for (i, c) in scenario.connections.iter().enumerate() {
        let key = format!("connection[{i}] ({} -> {})", c.from, c.to);
        if c.factor.is_some() || c.offset.is_some() {
            return Err(ExportError::Unsupported(format!(
                "{key}: a scaled connection (factor, offset) is not exported yet; fix: scale \
                 inside an FMU, or leave factor and offset out"
            )));
        }
        let component = |name: &str| {
            name.split_once('.')
                .map(|(c, v)| (c.to_owned(), v.to_owned()))
        };
        let fmu_of = |comp: &str| {
            out.controllers[first_fmu..]
                .iter()
                .position(|c| c.name == comp)
                .map(|p| p + first_fmu)
        };
        let to = component(&c.to);
        let from = component(&c.from);
        if let Some((index, var)) = to
            .as_ref()
            .and_then(|(comp, var)| Some((fmu_of(comp)?, var)))
        {
            let inputs = &mut out.controllers[index].inputs;
            if inputs.insert(var.clone(), c.from.clone()).is_some() {
                return Err(ExportError::Unsupported(format!(
                    "{key}: '{}' is fed by another connection too; fix: add the feeds in an \
                     FMU, or feed it once",
                    c.to
                )));
            }
            continue;
        }
        let onto_plant = to.as_ref().is_some_and(|(comp, _)| comp == PLANT);
        match from
            .as_ref()
            .and_then(|(comp, var)| Some((fmu_of(comp)?, var)))
        {
            Some((index, var)) if onto_plant => {
                let outputs = &mut out.controllers[index].outputs;
                if outputs.insert(var.clone(), c.to.clone()).is_some() {
                    return Err(ExportError::Unsupported(format!(
                        "{key}: '{}' feeds another input too; the export maps an FMU output \
                         onto one plant input; fix: connect it once",
                        c.from
                    )));
                }
            }
            _ => {
                return Err(ExportError::Unsupported(format!(
                    "{key}: the export maps connections into an FMU's input, and from an FMU's \
                     output onto the plant's input; fix: route this signal through an FMU"
                )));
            }
        }
    }
    Ok(Cow::Owned(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(connections: &str) -> Scenario {
        let text = format!(
            r#"
            name = "t"
            [run]
            stop_time = 1.0
            step = 0.01
            [plant]
            model = "m.xml"
            [[fmu]]
            name = "pi_x"
            path = "pi.fmu"
            parameters = {{ Kp = 2.0 }}
            [[reference]]
            name = "x"
            signal = {{ kind = "step", time = 0.5, final = 1.0 }}
            {connections}
            "#
        );
        match Scenario::parse(&text) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        }
    }

    const CONNECT: &str = r#"
        [[connection]]
        from = "ref.x"
        to = "pi_x.r"
        [[connection]]
        from = "plant.x"
        to = "pi_x.y"
        [[connection]]
        from = "pi_x.u"
        to = "plant.ux"
    "#;

    #[test]
    fn fmus_and_connections_become_controllers() {
        let s = scenario(CONNECT);
        let Ok(out) = controller_form(&s) else {
            panic!("refused")
        };
        assert!(out.fmus.is_empty() && out.connections.is_empty());
        let [c] = out.controllers.as_slice() else {
            panic!("{:?}", out.controllers)
        };
        assert_eq!((c.name.as_str(), c.fmu.to_str()), ("pi_x", Some("pi.fmu")));
        assert_eq!(c.parameters.len(), 1);
        let inputs: Vec<_> = c
            .inputs
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        assert_eq!(inputs, [("r", "ref.x"), ("y", "plant.x")]);
        let outputs: Vec<_> = c
            .outputs
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        assert_eq!(outputs, [("u", "plant.ux")]);
    }

    #[test]
    fn what_the_controller_form_cannot_hold_is_refused_naming_it() {
        let scaled = format!("{CONNECT}\nfactor = 2.0\n");
        let Err(e) = controller_form(&scenario(&scaled)) else {
            panic!("a scaled connection was exported")
        };
        assert!(
            e.to_string().contains("connection[2] (pi_x.u -> plant.ux)"),
            "{e}"
        );
        let direct = "[[connection]]\nfrom = \"ref.x\"\nto = \"plant.ux\"\n";
        let Err(e) = controller_form(&scenario(direct)) else {
            panic!("a source onto the plant was exported")
        };
        assert!(
            e.to_string().contains("route this signal through an FMU"),
            "{e}"
        );
    }
}
