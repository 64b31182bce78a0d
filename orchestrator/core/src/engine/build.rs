//! Making a system ready to run: each component loaded (native plants built, FMUs unpacked or
//! taken from the cache, instantiated, set up, their parameters set in initialization mode),
//! the wiring resolved against their interfaces, each bound to the bus, then initialized by
//! the algorithm's rule.

use std::sync::Arc;

use fmi_import::{Fmu, Instance};
use mujoco_plant::Plant;

use super::feed::Feed;
use super::fmu::{
    FmuComponent, FmuSetup, fmu_interface, fmu_text_ports, set_parameter_by_name, text_connection,
};
use super::hosting::{ComponentHosts, HostedFmu};
use super::plant::{PlantComponent, build_plant, plant_interface};
use super::{ComponentInfo, Engine, EngineError, Phase, Result, Unit, fmi, init, plant_err};
use crate::cache::{FmuCache, InstancePool};
use crate::system::model::{
    Algorithm, Component, ComponentKind, Hosting, ParameterValue, PortRef, System,
};
use crate::system::wiring::{self, InputWiring, Interface, Role, Wiring, source_interface};

/// A component while it is being set up.
enum Loaded {
    Source,
    Fmu {
        fmu: Arc<Fmu>,
        instance: Instance,
        multiple: u32,
    },
    /// An FMU to hand to its host once its ports are bound.
    Hosted {
        fmu: Arc<Fmu>,
        hosting: Hosting,
        parameters: Vec<(String, ParameterValue)>,
        multiple: u32,
    },
    Plant(Box<Plant>),
}

impl Engine {
    /// Loads the plants and the FMUs, resolves the wiring, initialises the FMUs. Each FMU file
    /// is unpacked and loaded once for this engine, and instantiated as often as it is used.
    pub fn from_system(system: &System, debug_logging: bool) -> Result<Self> {
        Self::from_system_cached(system, debug_logging, &FmuCache::new())
    }

    /// As [`Engine::from_system`], taking loaded FMUs from `cache` (and leaving the ones it
    /// loads there): a sweep or a repeated run unpacks and loads each FMU once and instantiates
    /// it fresh per run.
    pub fn from_system_cached(
        system: &System,
        debug_logging: bool,
        cache: &FmuCache,
    ) -> Result<Self> {
        Self::build(system, (debug_logging, cache, None), None)
    }

    /// As [`Engine::from_system_cached`], handing every FMU whose `host` is not `local` to
    /// `hosts`; without it, such an FMU is an error that says so.
    pub fn from_system_hosted(
        system: &System,
        debug_logging: bool,
        cache: &FmuCache,
        hosts: Option<&dyn ComponentHosts>,
    ) -> Result<Self> {
        Self::build(system, (debug_logging, cache, None), hosts)
    }

    /// As [`Engine::from_system_cached`], taking the FMU instances from `pool` where it holds
    /// some (reset through `fmi2Reset`, then set up as fresh ones are), instantiating the
    /// others; [`Engine::into_fmu_instances`] gives them back after the run.
    pub fn from_system_reusing(
        system: &System,
        cache: &FmuCache,
        pool: &InstancePool,
    ) -> Result<Self> {
        Self::build(system, (false, cache, Some(pool)), None)
    }

    /// The engine's FMU instances with their FMUs, for [`InstancePool::put`].
    pub fn into_fmu_instances(self) -> Vec<(Arc<Fmu>, Instance)> {
        self.units
            .into_iter()
            .filter_map(|u| u.component.into_fmu_instance())
            .collect()
    }

    fn build(
        system: &System,
        (debug_logging, cache, pool): (bool, &FmuCache, Option<&InstancePool>),
        hosts: Option<&dyn ComponentHosts>,
    ) -> Result<Self> {
        let h = system.experiment.step;
        let mut loaded = Vec::new();
        let mut interfaces = Vec::new();
        let mut components = Vec::new();
        for (i, c) in system.components.iter().enumerate() {
            let (l, iface, info) = load(
                system,
                (i, c, h),
                (debug_logging, cache, pool),
                hosts.is_some(),
            )?;
            loaded.push(l);
            interfaces.push(iface);
            components.push(info);
        }
        let text_ports = text_ports(system, &loaded)?;
        let wiring = wiring::resolve(system, &interfaces)?;
        let units = bind(system, loaded, &interfaces, &wiring, (hosts, debug_logging))?;
        let mut engine = Self::initialized(system, wiring, units, components)?;
        engine.text_ports = text_ports;
        Ok(engine)
    }

    /// The engine at its start: the bus at t = start (sources, native plants' outputs), the
    /// components initialized, the units in stepping order.
    fn initialized(
        system: &System,
        wiring: Wiring,
        mut units: Vec<Option<Unit>>,
        components: Vec<ComponentInfo>,
    ) -> Result<Self> {
        let exp = system.experiment;
        let h = exp.step;
        let mut sources = Vec::new();
        for (c, comp) in system.components.iter().enumerate() {
            if let ComponentKind::Source(signals) = &comp.kind {
                for (&(p, slot), _) in wiring.components[c].outputs.iter().zip(signals) {
                    sources.push((slot, signals[p].signal));
                }
            }
        }
        let applied_inputs = wiring
            .components
            .iter()
            .flat_map(|c| c.inputs.iter().filter_map(|w| w.column))
            .collect();
        let steps = ((exp.stop - exp.start) / h).round() as u64;
        let mut bus = vec![0.0; wiring.signals.len()];
        // Inputs at t = 0 are set during initialisation, as FMI 2.0 intends.
        bus[0] = exp.start;
        for (slot, w) in &sources {
            bus[*slot] = w.value(exp.start);
        }
        for u in units.iter_mut().flatten().filter(|u| !u.init_mode) {
            let name = u.name.clone();
            u.publish(super::Group::Delayed, &mut bus)
                .map_err(super::at(|| format!("component '{name}'")))?;
        }
        match exp.algorithm {
            Algorithm::GaussSeidel => init::in_passes(&mut units, &mut bus, exp.start)?,
            Algorithm::Jacobi => init::like_libcosim(&mut units, &mut bus, exp.start)?,
        }
        let mut ordered = Vec::new();
        let calls = super::CallTracker::default();
        for &c in &wiring.order {
            if let Some(mut u) = units[c].take() {
                u.id = ordered.len();
                u.calls = calls.clone();
                ordered.push(u);
            }
        }
        Ok(Self {
            bus,
            signals: wiring.signals,
            sources,
            unit_names: ordered.iter().map(|u| u.name.clone()).collect(),
            units: ordered,
            algorithm: exp.algorithm,
            clock: super::Clock::new(exp.algorithm, exp.start, h),
            step: h,
            steps,
            k: 0,
            phase: Phase::Ready,
            unconnected: wiring.unconnected,
            applied_inputs,
            components,
            profile: None,
            drawing: Vec::new(),
            scene_unit: None,
            pose: None,
            held: Vec::new(),
            calls,
            terminated: None,
            text_ports: Vec::new(),
        })
    }
}

/// Loads component `i`: its interface for the wiring and its line of `run.json`.
fn load(
    system: &System,
    (i, c, h): (usize, &Component, f64),
    (debug_logging, cache, pool): (bool, &FmuCache, Option<&InstancePool>),
    hosted: bool,
) -> Result<(Loaded, Interface, ComponentInfo)> {
    let info = |kind, path, step_multiple, substeps| ComponentInfo {
        name: c.id.to_string(),
        kind,
        path,
        step_multiple,
        substeps,
    };
    Ok(match &c.kind {
        ComponentKind::Source(_) => (
            Loaded::Source,
            source_interface(&c.kind).unwrap_or(Interface {
                role: Role::Source,
                ports: Vec::new(),
            }),
            info("source", None, None, None),
        ),
        ComponentKind::NativePlant(section) => {
            let plant = build_plant(section, h)?;
            let iface = plant_interface(&plant);
            let about = info(
                "plant",
                Some(section.model.display().to_string()),
                None,
                Some(plant.substeps()),
            );
            (Loaded::Plant(Box::new(plant)), iface, about)
        }
        ComponentKind::Fmu {
            path,
            parameters,
            step_multiple,
            hosting,
        } => {
            let fmu = cache
                .get(path)
                .map_err(fmi(|| format!("component[{i}] '{}'", c.id)))?;
            let multiple = (*step_multiple).max(1);
            let iface = fmu_interface(fmu.model_description());
            let about = info(
                "fmu",
                Some(path.display().to_string()),
                Some(u64::from(*step_multiple)),
                None,
            );
            if !hosting.is_local() {
                if !hosted {
                    return Err(EngineError::Invalid {
                        context: format!("component '{}' ('{}')", c.id, path.display()),
                        message: format!(
                            "host = \"{}\": this program runs FMUs in-process only; run it \
                             with `cosim run`, or set host = \"local\"",
                            hosting.host
                        ),
                    });
                }
                let hosted = Loaded::Hosted {
                    fmu,
                    hosting: hosting.clone(),
                    parameters: parameters.clone(),
                    multiple,
                };
                return Ok((hosted, iface, about));
            }
            let exp = system.experiment;
            let setup = FmuSetup {
                instance: c.id.as_str(),
                start: exp.start,
                stop: exp.stop,
                debug_logging,
                parameters,
                inputs: &[],
                outputs: &[],
            };
            let instance = match pool {
                Some(pool) => reuse(&fmu, &setup, pool)?,
                None => instantiate(&fmu, &setup)?,
            };
            (
                Loaded::Fmu {
                    fmu,
                    instance,
                    multiple,
                },
                iface,
                about,
            )
        }
    })
}

/// The FMUs' String ports, which the bus does not carry; a connection to one is refused here,
/// before the wiring, which would only say that the component has no such port.
fn text_ports(system: &System, loaded: &[Loaded]) -> Result<Vec<PortRef>> {
    let mut all = Vec::new();
    for (c, l) in system.components.iter().zip(loaded) {
        if let Loaded::Fmu { fmu, .. } | Loaded::Hosted { fmu, .. } = l {
            let text = fmu_text_ports(fmu.model_description());
            if let Some(message) = text_connection(system, c.id.as_str(), &text) {
                return Err(EngineError::Invalid {
                    context: format!("component '{}' ('{}')", c.id, fmu.path().display()),
                    message,
                });
            }
            all.extend(text.into_iter().map(|v| PortRef::new(c.id.as_str(), v)));
        }
    }
    Ok(all)
}

/// An instance from the pool, reset, then set up as [`instantiate`] sets up a fresh one; a
/// fresh one when the pool has none, or when the set-up of the reset one fails (an FMU whose
/// reset leaves it unusable, FMPy #182: it is refused from then on).
fn reuse(fmu: &Fmu, setup: &FmuSetup<'_>, pool: &InstancePool) -> Result<Instance> {
    if let Some(instance) = pool.take(fmu, setup.instance) {
        match set_up(fmu, setup, instance) {
            Ok(instance) => return Ok(instance),
            Err(e) => pool.refuse(
                fmu.path(),
                &format!("the set-up after fmi2Reset failed ({e})"),
            ),
        }
    }
    instantiate(fmu, setup)
}

/// Instantiates an FMU, sets up its experiment and, in initialization mode, its parameters.
pub(super) fn instantiate(fmu: &Fmu, setup: &FmuSetup<'_>) -> Result<Instance> {
    let instance = fmu
        .instantiate(setup.instance, setup.debug_logging)
        .map_err(fmi(|| format!("component '{}'", setup.instance)))?;
    set_up(fmu, setup, instance)
}

/// Sets up an instantiated (or reset) FMU's experiment and, in initialization mode, its
/// parameters.
fn set_up(fmu: &Fmu, setup: &FmuSetup<'_>, mut instance: Instance) -> Result<Instance> {
    let md = fmu.model_description();
    let ctx = || format!("component '{}'", setup.instance);
    instance
        .setup_experiment(setup.start, Some(setup.stop))
        .map_err(fmi(ctx))?;
    instance.enter_initialization_mode().map_err(fmi(ctx))?;
    for (name, value) in setup.parameters {
        set_parameter_by_name(&mut instance, md, name, *value).map_err(|error| {
            EngineError::Parameter {
                context: format!(
                    "component '{}' ('{}'): parameters.{name} = {value}",
                    setup.instance,
                    fmu.path().display()
                ),
                error,
            }
        })?;
    }
    Ok(instance)
}

/// How an input gets its value, from its resolved wiring.
fn feed(w: &InputWiring) -> Feed {
    match w.direct {
        Some(slot) => Feed::Direct(slot),
        None => Feed::Sum {
            terms: w.terms.iter().map(|t| (t.slot, t.transform)).collect(),
            disturbances: w.disturbances.clone(),
            column: w.column,
        },
    }
}

/// Binds each loaded component to the bus (declaration order; `None` for sources).
fn bind(
    system: &System,
    loaded: Vec<Loaded>,
    interfaces: &[Interface],
    wiring: &Wiring,
    (hosts, debug_logging): (Option<&dyn ComponentHosts>, bool),
) -> Result<Vec<Option<Unit>>> {
    let mut units = Vec::new();
    for (c, l) in loaded.into_iter().enumerate() {
        let cw = &wiring.components[c];
        let iface = &interfaces[c];
        let inputs: Vec<(String, Feed)> = cw
            .inputs
            .iter()
            .map(|w| (iface.ports[w.port].name.clone(), feed(w)))
            .collect();
        let slots = |ft: bool| -> Vec<usize> {
            cw.outputs
                .iter()
                .zip(&cw.feedthrough)
                .filter(|(_, f)| **f == ft)
                .map(|(&(_, s), _)| s)
                .collect()
        };
        let name = system.components[c].id.to_string();
        let ins = || cw.inputs.iter().map(|w| &iface.ports[w.port]);
        let outs = || {
            cw.outputs
                .iter()
                .zip(&cw.feedthrough)
                .map(|(&(p, _), &ft)| (&iface.ports[p], ft))
        };
        let unit = match l {
            Loaded::Source => None,
            Loaded::Plant(plant) => {
                let indices = inputs
                    .iter()
                    .map(|(name, _)| {
                        plant
                            .input_index(name)
                            .map_err(plant_err(|| format!("plant input '{name}'")))
                    })
                    .collect::<Result<Vec<_>>>()?;
                let outputs = cw.outputs.iter().map(|&(p, _)| p).collect();
                let component = PlantComponent::new(*plant, indices, outputs);
                Some(Unit::new(
                    name,
                    Box::new(component),
                    1,
                    inputs,
                    slots(true),
                    slots(false),
                ))
            }
            Loaded::Fmu {
                fmu,
                instance,
                multiple,
            } => {
                let ins: Vec<_> = ins().collect();
                let outs: Vec<_> = outs().collect();
                let component = FmuComponent::new(fmu, instance, &ins, &outs);
                Some(Unit::new(
                    name,
                    Box::new(component),
                    u64::from(multiple),
                    inputs,
                    slots(true),
                    slots(false),
                ))
            }
            Loaded::Hosted {
                fmu,
                hosting,
                parameters,
                multiple,
            } => {
                let in_names: Vec<String> = ins().map(|p| p.name.clone()).collect();
                let out_names: Vec<(String, bool)> =
                    outs().map(|(p, ft)| (p.name.clone(), ft)).collect();
                let exp = system.experiment;
                let hosted = HostedFmu {
                    fmu: &fmu,
                    hosting: &hosting,
                    setup: FmuSetup {
                        instance: &name,
                        start: exp.start,
                        stop: exp.stop,
                        debug_logging,
                        parameters: &parameters,
                        inputs: &in_names,
                        outputs: &out_names,
                    },
                };
                // `load` refused hosted FMUs without hosts.
                let component = match hosts {
                    Some(h) => h
                        .host(&hosted)
                        .map_err(super::at(|| format!("component '{name}'")))?,
                    None => unreachable_hosts(&name)?,
                };
                Some(Unit::new(
                    name,
                    component,
                    u64::from(multiple),
                    inputs,
                    slots(true),
                    slots(false),
                ))
            }
        };
        units.push(unit);
    }
    Ok(units)
}

/// `load` refuses a hosted FMU when the engine has no hosts; should that ever change, this is
/// the same error instead of a panic.
fn unreachable_hosts(name: &str) -> Result<Box<dyn super::Component>> {
    Err(EngineError::Invalid {
        context: format!("component '{name}'"),
        message: "its host is not `local`, and this program runs FMUs in-process only".into(),
    })
}
