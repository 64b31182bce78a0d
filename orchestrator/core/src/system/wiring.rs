//! Resolving a system's wiring: a pure step over the components' interfaces (their ports with
//! kind, type and unit, and for FMUs the direct feedthrough of `<ModelStructure>`), testable
//! without FMUs or MuJoCo.
//!
//! It checks every connection (the ends exist, an output feeds an input, the types match, the
//! units match when both ends declare one), lays out the signal bus (which is the CSV's column
//! order), lists the inputs left unconnected, and derives the Gauss–Seidel stepping order.
//!
//! **Bus layout.** `time`; then every output of every component, components in declaration
//! order, ports in interface order, named `<component>.<variable>`; then the inputs whose
//! applied value is not already a column: every input of a native plant (as today's
//! `plant.<input>` columns) and every FMU input fed by a sum (two or more connections, a
//! linear transformation or a disturbance), also named `<component>.<variable>`.
//!
//! **Stepping order.** An output *with direct feedthrough* (it depends on an input of its
//! component within the step) is published as soon as its component has stepped, so its
//! readers must step after it: each connection from such an output to another component is an
//! edge writer → reader. An output *without* direct feedthrough (a plant's sensors, a waveform)
//! is a value of the state at the communication point; the engine publishes it only after the
//! row is recorded, so it puts no constraint on the order. The order is a topological sort of
//! those edges; among the components it leaves free, declaration order decides, native plants
//! last. For today's scenarios (references, plant, controllers in file order) this is exactly
//! today's order: controllers in file order, each seeing the outputs of those before it, then
//! the plant. A cycle of direct feedthrough through ports (an algebraic loop) is an error naming
//! the cycle.

use std::collections::BTreeMap;

use super::model::Signal;
use super::model::{ComponentId, ComponentKind, Linear, PortRef, Source, System};
use control_math::waveform::Waveform;

/// The type of a port's values (all travel on the bus as `f64`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortType {
    Real,
    Integer,
    Boolean,
}

impl PortType {
    pub fn name(self) -> &'static str {
        match self {
            PortType::Real => "Real",
            PortType::Integer => "Integer",
            PortType::Boolean => "Boolean",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortKind {
    Input,
    Output,
}

/// One input or output of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct PortInfo {
    pub name: String,
    pub kind: PortKind,
    pub ty: PortType,
    /// Empty when none is declared.
    pub unit: String,
    pub description: String,
    /// For an output: the inputs (by name) it depends on directly within a step; `None`: all
    /// of them (FMI's default when `<ModelStructure>` says nothing).
    pub depends_on: Option<Vec<String>>,
}

impl PortInfo {
    pub fn input(name: &str, ty: PortType, unit: &str) -> Self {
        Self {
            name: name.into(),
            kind: PortKind::Input,
            ty,
            unit: unit.into(),
            description: String::new(),
            depends_on: None,
        }
    }

    pub fn output(name: &str, ty: PortType, unit: &str, depends_on: Option<&[&str]>) -> Self {
        Self {
            name: name.into(),
            kind: PortKind::Output,
            ty,
            unit: unit.into(),
            description: String::new(),
            depends_on: depends_on.map(|d| d.iter().map(|s| s.to_string()).collect()),
        }
    }
}

/// What a component is, as far as wiring is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Sampled at each communication point; does not step.
    Source,
    Fmu,
    NativePlant,
}

/// A component's interface: what the wiring needs to know of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Interface {
    pub role: Role,
    pub ports: Vec<PortInfo>,
}

impl Interface {
    fn port(&self, name: &str) -> Option<usize> {
        self.ports.iter().position(|p| p.name == name)
    }

    fn names(&self, kind: PortKind) -> String {
        let names: Vec<&str> = self
            .ports
            .iter()
            .filter(|p| p.kind == kind)
            .map(|p| p.name.as_str())
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }

    /// Does output `o` depend directly on input `i`?
    fn feeds_through(&self, i: usize, o: usize) -> bool {
        match &self.ports[o].depends_on {
            None => true,
            Some(d) => d.iter().any(|n| *n == self.ports[i].name),
        }
    }

    /// Does output `o` depend directly on any input?
    fn has_feedthrough(&self, o: usize) -> bool {
        (0..self.ports.len())
            .any(|i| self.ports[i].kind == PortKind::Input && self.feeds_through(i, o))
    }
}

/// Errors of wiring; each names the ports at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WiringError {
    #[error("{context}: no component '{name}' (components: {known})")]
    UnknownComponent {
        context: String,
        name: String,
        known: String,
    },
    #[error("{context}: '{component}' has no {kind} '{variable}' ({kind}s: {known})")]
    UnknownPort {
        context: String,
        component: String,
        kind: &'static str,
        variable: String,
        known: String,
    },
    #[error("connection {from} -> {to}: {from} is {from_ty} but {to} is {to_ty}")]
    TypeMismatch {
        from: String,
        to: String,
        from_ty: &'static str,
        to_ty: &'static str,
    },
    #[error(
        "connection {from} -> {to}: unit mismatch, {from} is in '{from_unit}' but {to} is in '{to_unit}'"
    )]
    UnitMismatch {
        from: String,
        to: String,
        from_unit: String,
        to_unit: String,
    },
    #[error(
        "{to} is {ty}: it takes exactly one connection, without transformation or disturbance (only Real inputs add up)"
    )]
    NotSummable { to: String, ty: &'static str },
    #[error("two signals are named '{0}'")]
    DuplicateSignal(String),
    #[error(
        "algebraic loop (a cycle of direct feedthrough, which gauss-seidel cannot order): {}; break it with a component without feedthrough, or use algorithm = \"jacobi\"",
        cycle.join(" -> ")
    )]
    AlgebraicLoop { cycle: Vec<String> },
}

/// One term of an input's sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    pub slot: usize,
    pub transform: Option<Linear>,
}

/// How an input gets its value each step.
#[derive(Debug, Clone, PartialEq)]
pub struct InputWiring {
    /// The port's index in the component's interface.
    pub port: usize,
    /// Copied from one slot (one plain connection into an FMU input): `Some(slot)`.
    /// Otherwise the sum `0.0 + Σ terms (+ Σ disturbances)`, written to `column`.
    pub direct: Option<usize>,
    pub terms: Vec<Term>,
    pub disturbances: Vec<Waveform>,
    /// The bus slot of the applied value, when it has a column.
    pub column: Option<usize>,
}

/// The wiring of one component.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ComponentWiring {
    /// (port index, bus slot) for every output.
    pub outputs: Vec<(usize, usize)>,
    /// Whether each of `outputs` has direct feedthrough (published at once) or not (published
    /// after the row).
    pub feedthrough: Vec<bool>,
    /// Every connected input (and every native plant input), in interface order.
    pub inputs: Vec<InputWiring>,
}

/// A resolved system: the bus and, per component, where each port's value comes from and goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Wiring {
    /// The bus layout: the CSV's columns.
    pub signals: Vec<Signal>,
    /// Per component, in declaration order.
    pub components: Vec<ComponentWiring>,
    /// The components that step (FMUs and native plants), in Gauss–Seidel order.
    pub order: Vec<usize>,
    /// Inputs no connection feeds: FMU inputs keep their start values, native plant inputs are 0.
    pub unconnected: Vec<PortRef>,
}

fn known_components(system: &System) -> String {
    system
        .components
        .iter()
        .map(|c| c.id.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Finds `(component index, port index)` of a port of the given kind.
fn find(
    system: &System,
    interfaces: &[Interface],
    port: &PortRef,
    kind: PortKind,
    context: &str,
) -> Result<(usize, usize), WiringError> {
    let c = system
        .components
        .iter()
        .position(|c| c.id == port.component)
        .ok_or_else(|| WiringError::UnknownComponent {
            context: context.into(),
            name: port.component.to_string(),
            known: known_components(system),
        })?;
    let iface = &interfaces[c];
    match iface.port(&port.variable) {
        Some(p) if iface.ports[p].kind == kind => Ok((c, p)),
        _ => Err(WiringError::UnknownPort {
            context: context.into(),
            component: port.component.to_string(),
            kind: match kind {
                PortKind::Input => "input",
                PortKind::Output => "output",
            },
            variable: port.variable.clone(),
            known: iface.names(kind),
        }),
    }
}

/// What feeds each input (component, port): its connections' sources and transforms.
type Feeds = BTreeMap<(usize, usize), Vec<(Source, Option<Linear>)>>;
/// The bus column of each summed input, by (component, port).
type Columns = BTreeMap<(usize, usize), usize>;

/// Resolves the system against its components' interfaces (one per component, same order).
pub fn resolve(system: &System, interfaces: &[Interface]) -> Result<Wiring, WiringError> {
    assert_eq!(system.components.len(), interfaces.len());
    let mut bus = Bus::new();
    let mut components = outputs(system, interfaces, &mut bus)?;
    let mut feeds = connections(system, interfaces)?;
    let mut disturbances = disturbances(system, interfaces)?;
    let (input_column, unconnected) =
        input_columns(system, interfaces, &feeds, &disturbances, &mut bus)?;
    for (c, iface) in interfaces.iter().enumerate() {
        for (p, port) in iface.ports.iter().enumerate() {
            if port.kind != PortKind::Input {
                continue;
            }
            let column = input_column.get(&(c, p)).copied();
            let terms: Vec<Term> = feeds
                .remove(&(c, p))
                .unwrap_or_default()
                .into_iter()
                .map(|(s, transform)| Term {
                    slot: bus.slot_of(&s),
                    transform,
                })
                .collect();
            if column.is_none() && terms.is_empty() {
                continue;
            }
            components[c].inputs.push(InputWiring {
                port: p,
                direct: if column.is_none() {
                    Some(terms[0].slot)
                } else {
                    None
                },
                terms,
                disturbances: disturbances.remove(&(c, p)).unwrap_or_default(),
                column,
            });
        }
    }
    let order = match system.experiment.algorithm {
        super::model::Algorithm::GaussSeidel => {
            check_algebraic_loops(system, interfaces)?;
            order(system, interfaces)
        }
        super::model::Algorithm::Jacobi => stepping(interfaces),
    };
    Ok(Wiring {
        signals: bus.signals,
        components,
        order,
        unconnected,
    })
}

/// The bus being laid out: its signals in column order, and each name's column.
struct Bus {
    signals: Vec<Signal>,
    names: BTreeMap<String, usize>,
}

impl Bus {
    /// `time` in column 0.
    fn new() -> Self {
        let mut names = BTreeMap::new();
        names.insert("time".to_string(), 0usize);
        Self {
            signals: vec![Signal {
                name: "time".into(),
                unit: "s".into(),
                description: "simulation time".into(),
            }],
            names,
        }
    }

    /// Adds the column of `<id>.<port>`; a name taken twice is an error.
    fn add(&mut self, id: &ComponentId, p: &PortInfo) -> Result<usize, WiringError> {
        let s = Signal {
            name: format!("{id}.{}", p.name),
            unit: p.unit.clone(),
            description: p.description.clone(),
        };
        if self.names.contains_key(&s.name) {
            return Err(WiringError::DuplicateSignal(s.name));
        }
        self.names.insert(s.name.clone(), self.signals.len());
        self.signals.push(s);
        Ok(self.signals.len() - 1)
    }

    /// The column a connection reads.
    fn slot_of(&self, source: &Source) -> usize {
        match source {
            Source::Time => 0,
            // Checked when the connections were resolved: the port exists and has a column.
            Source::Port(port) => self.names.get(&port.to_string()).copied().unwrap_or(0),
        }
    }
}

/// Every component's outputs on the bus, in declaration order, with their feedthrough.
fn outputs(
    system: &System,
    interfaces: &[Interface],
    bus: &mut Bus,
) -> Result<Vec<ComponentWiring>, WiringError> {
    let mut components = vec![ComponentWiring::default(); system.components.len()];
    for (c, (comp, iface)) in system.components.iter().zip(interfaces).enumerate() {
        for (p, port) in iface.ports.iter().enumerate() {
            if port.kind == PortKind::Output {
                let slot = bus.add(&comp.id, port)?;
                components[c].outputs.push((p, slot));
                components[c]
                    .feedthrough
                    .push(iface.role != Role::Source && iface.has_feedthrough(p));
            }
        }
    }
    Ok(components)
}

/// What feeds each input: (source, transform) in connection order, each connection's ports
/// found and its types and units checked.
fn connections(system: &System, interfaces: &[Interface]) -> Result<Feeds, WiringError> {
    let mut feeds: Feeds = BTreeMap::new();
    for conn in &system.connections {
        let context = format!("connection {} -> {}", conn.from, conn.to);
        let (tc, tp) = find(system, interfaces, &conn.to, PortKind::Input, &context)?;
        let to_port = &interfaces[tc].ports[tp];
        let (from_ty, from_unit) = match &conn.from {
            Source::Time => (PortType::Real, "s".to_string()),
            Source::Port(from) => {
                // An output, or a native plant's input as applied (today's `plant.<input>`).
                let (fc, fp) = match find(system, interfaces, from, PortKind::Output, &context) {
                    Ok(found) => found,
                    Err(e) => match find(system, interfaces, from, PortKind::Input, &context) {
                        Ok(found) if interfaces[found.0].role == Role::NativePlant => found,
                        _ => return Err(e),
                    },
                };
                let p = &interfaces[fc].ports[fp];
                (p.ty, p.unit.clone())
            }
        };
        if from_ty != to_port.ty {
            return Err(WiringError::TypeMismatch {
                from: conn.from.to_string(),
                to: conn.to.to_string(),
                from_ty: from_ty.name(),
                to_ty: to_port.ty.name(),
            });
        }
        if conn.check_units
            && !from_unit.is_empty()
            && !to_port.unit.is_empty()
            && !same_unit(&from_unit, &to_port.unit)
        {
            return Err(WiringError::UnitMismatch {
                from: conn.from.to_string(),
                to: conn.to.to_string(),
                from_unit,
                to_unit: to_port.unit.clone(),
            });
        }
        feeds
            .entry((tc, tp))
            .or_default()
            .push((conn.from.clone(), conn.transform));
    }
    Ok(feeds)
}

/// The disturbances added onto each input.
fn disturbances(
    system: &System,
    interfaces: &[Interface],
) -> Result<BTreeMap<(usize, usize), Vec<Waveform>>, WiringError> {
    let mut disturbances: BTreeMap<(usize, usize), Vec<Waveform>> = BTreeMap::new();
    for (i, d) in system.disturbances.iter().enumerate() {
        let context = format!("disturbance[{i}] onto {}", d.to);
        let (tc, tp) = find(system, interfaces, &d.to, PortKind::Input, &context)?;
        disturbances.entry((tc, tp)).or_default().push(d.signal);
    }
    Ok(disturbances)
}

/// Inputs: a column for each summed one (every native plant input, every FMU input fed by
/// more than one plain connection), in declaration order; the unconnected ones noted.
fn input_columns(
    system: &System,
    interfaces: &[Interface],
    feeds: &Feeds,
    disturbances: &BTreeMap<(usize, usize), Vec<Waveform>>,
    bus: &mut Bus,
) -> Result<(Columns, Vec<PortRef>), WiringError> {
    let mut unconnected = Vec::new();
    let mut input_column = BTreeMap::new();
    for (c, (comp, iface)) in system.components.iter().zip(interfaces).enumerate() {
        for (p, port) in iface.ports.iter().enumerate() {
            if port.kind != PortKind::Input {
                continue;
            }
            let fed = feeds.get(&(c, p)).map_or(0, Vec::len);
            let disturbed = disturbances.contains_key(&(c, p));
            if fed == 0 && !disturbed {
                unconnected.push(PortRef::new(comp.id.as_str(), port.name.as_str()));
            }
            let plain = fed == 1 && !disturbed && feeds[&(c, p)][0].1.is_none();
            let summed = iface.role == Role::NativePlant || (!plain && (fed > 0 || disturbed));
            if summed && port.ty != PortType::Real {
                return Err(WiringError::NotSummable {
                    to: format!("{}.{}", comp.id, port.name),
                    ty: port.ty.name(),
                });
            }
            if summed {
                input_column.insert((c, p), bus.add(&comp.id, port)?);
            }
        }
    }
    Ok((input_column, unconnected))
}

/// Unit names compare after normalising the spellings of a product (`N.m`, `N*m`, `N·m`) and
/// of a power (`s2`, `s^2`).
pub fn same_unit(a: &str, b: &str) -> bool {
    let norm = |u: &str| -> String {
        u.chars()
            .filter(|c| *c != '^' && !c.is_whitespace())
            .map(|c| if c == '*' || c == '·' { '.' } else { c })
            .collect()
    };
    a == b || norm(a) == norm(b)
}

/// The components that step, in declaration order.
fn stepping(interfaces: &[Interface]) -> Vec<usize> {
    (0..interfaces.len())
        .filter(|&c| interfaces[c].role != Role::Source)
        .collect()
}

/// The connections as (from component, from port, to component, to port), outputs only.
fn port_edges(system: &System, interfaces: &[Interface]) -> Vec<(usize, usize, usize, usize)> {
    let index = |id: &ComponentId| system.components.iter().position(|c| &c.id == id);
    system
        .connections
        .iter()
        .filter_map(|conn| {
            let Source::Port(from) = &conn.from else {
                return None;
            };
            let fc = index(&from.component)?;
            let fp = interfaces[fc].port(&from.variable)?;
            let tc = index(&conn.to.component)?;
            let tp = interfaces[tc].port(&conn.to.variable)?;
            (interfaces[fc].ports[fp].kind == PortKind::Output).then_some((fc, fp, tc, tp))
        })
        .collect()
}

/// Topological order of the stepping components over writer → reader edges of direct
/// feedthrough outputs; ties by declaration order, native plants last.
fn order(system: &System, interfaces: &[Interface]) -> Vec<usize> {
    let n = interfaces.len();
    let mut successors = vec![Vec::new(); n];
    let mut indegree = vec![0usize; n];
    for (fc, fp, tc, _) in port_edges(system, interfaces) {
        if fc != tc
            && interfaces[fc].role != Role::Source
            && interfaces[tc].role != Role::Source
            && interfaces[fc].has_feedthrough(fp)
            && !successors[fc].contains(&tc)
        {
            successors[fc].push(tc);
            indegree[tc] += 1;
        }
    }
    let key = |c: usize| (interfaces[c].role == Role::NativePlant, c);
    let mut ready: Vec<usize> = stepping(interfaces)
        .into_iter()
        .filter(|&c| indegree[c] == 0)
        .collect();
    let mut order = Vec::new();
    while let Some(pos) = (0..ready.len()).min_by_key(|&i| key(ready[i])) {
        let c = ready.swap_remove(pos);
        order.push(c);
        for &s in &successors[c] {
            indegree[s] -= 1;
            if indegree[s] == 0 {
                ready.push(s);
            }
        }
    }
    // A cycle among components that is not one through ports (checked before) cannot
    // happen with per-output edges unless feedthrough runs through different ports; step the
    // rest in declaration order.
    for c in stepping(interfaces) {
        if !order.contains(&c) {
            order.push(c);
        }
    }
    order
}

/// A cycle through connections and direct feedthrough is an error naming its ports.
fn check_algebraic_loops(system: &System, interfaces: &[Interface]) -> Result<(), WiringError> {
    // Nodes: (component, port). Edges: output -> input (connections), input -> output
    // (feedthrough inside a component).
    let mut ids = BTreeMap::new();
    let mut nodes = Vec::new();
    for (c, iface) in interfaces.iter().enumerate() {
        for p in 0..iface.ports.len() {
            ids.insert((c, p), nodes.len());
            nodes.push((c, p));
        }
    }
    let mut adj = vec![Vec::new(); nodes.len()];
    for (fc, fp, tc, tp) in port_edges(system, interfaces) {
        adj[ids[&(fc, fp)]].push(ids[&(tc, tp)]);
    }
    for (c, iface) in interfaces.iter().enumerate() {
        if iface.role == Role::Source {
            continue;
        }
        for (i, port) in iface.ports.iter().enumerate() {
            if port.kind != PortKind::Input {
                continue;
            }
            for (o, out) in iface.ports.iter().enumerate() {
                if out.kind == PortKind::Output && iface.feeds_through(i, o) {
                    adj[ids[&(c, i)]].push(ids[&(c, o)]);
                }
            }
        }
    }
    // Iterative DFS with colours; the grey path is the stack.
    let mut colour = vec![0u8; nodes.len()];
    for start in 0..nodes.len() {
        if colour[start] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
        colour[start] = 1;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if let Some(&w) = adj[v].get(*next) {
                *next += 1;
                match colour[w] {
                    0 => {
                        colour[w] = 1;
                        stack.push((w, 0));
                    }
                    1 => {
                        let from = stack.iter().position(|&(x, _)| x == w).unwrap_or(0);
                        let mut cycle: Vec<String> = stack[from..]
                            .iter()
                            .map(|&(x, _)| {
                                let (c, p) = nodes[x];
                                format!(
                                    "{}.{}",
                                    system.components[c].id, interfaces[c].ports[p].name
                                )
                            })
                            .collect();
                        cycle.push(cycle[0].clone());
                        return Err(WiringError::AlgebraicLoop { cycle });
                    }
                    _ => {}
                }
            } else {
                colour[v] = 2;
                stack.pop();
            }
        }
    }
    Ok(())
}

/// The interface of a source component (no inputs; its outputs have no feedthrough).
pub fn source_interface(kind: &ComponentKind) -> Option<Interface> {
    match kind {
        ComponentKind::Source(signals) => Some(Interface {
            role: Role::Source,
            ports: signals
                .iter()
                .map(|s| PortInfo {
                    name: s.name.clone(),
                    kind: PortKind::Output,
                    ty: PortType::Real,
                    unit: s.unit.clone(),
                    description: "reference".into(),
                    depends_on: Some(Vec::new()),
                })
                .collect(),
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::model::{
        Algorithm, Component, ComponentKind, Connection, Experiment, SourceSignal,
    };
    use std::path::PathBuf;

    fn fmu(name: &str) -> Component {
        Component {
            id: ComponentId::new(name),
            kind: ComponentKind::Fmu {
                path: PathBuf::from(format!("{name}.fmu")),
                parameters: Vec::new(),
                step_multiple: 1,
                hosting: Default::default(),
            },
        }
    }

    fn plant() -> (Component, Interface) {
        let section: crate::system::plant::PlantSection =
            toml::from_str("model = \"m.xml\"").unwrap_or_else(|e| panic!("{e}"));
        (
            Component {
                id: ComponentId::new("plant"),
                kind: ComponentKind::NativePlant(Box::new(section)),
            },
            Interface {
                role: Role::NativePlant,
                ports: vec![
                    PortInfo::output("x", PortType::Real, "m", Some(&[])),
                    PortInfo::input("ux", PortType::Real, "1"),
                    PortInfo::input("uy", PortType::Real, "1"),
                ],
            },
        )
    }

    /// A controller: inputs r, y [m], output u [1] depending on both.
    fn controller() -> Interface {
        Interface {
            role: Role::Fmu,
            ports: vec![
                PortInfo::input("r", PortType::Real, "m"),
                PortInfo::input("y", PortType::Real, "m"),
                PortInfo::output("u", PortType::Real, "1", Some(&["r", "y"])),
            ],
        }
    }

    /// The sum FMU: y = a + b, direct feedthrough.
    fn sum() -> Interface {
        Interface {
            role: Role::Fmu,
            ports: vec![
                PortInfo::input("a", PortType::Real, "1"),
                PortInfo::input("b", PortType::Real, "1"),
                PortInfo::output("y", PortType::Real, "1", None),
            ],
        }
    }

    fn references() -> (Component, Interface) {
        let kind = ComponentKind::Source(vec![SourceSignal {
            name: "x".into(),
            unit: "m".into(),
            signal: Waveform::Constant { value: 1.0 },
        }]);
        let iface = source_interface(&kind).unwrap_or_else(|| panic!("a source"));
        (
            Component {
                id: ComponentId::new("ref"),
                kind,
            },
            iface,
        )
    }

    fn connect(from: &str, to: &str) -> Connection {
        Connection {
            from: if from == "time" {
                Source::Time
            } else {
                Source::Port(PortRef::parse(from).unwrap_or_else(|| panic!("{from}")))
            },
            to: PortRef::parse(to).unwrap_or_else(|| panic!("{to}")),
            transform: None,
            check_units: true,
        }
    }

    fn system(components: Vec<Component>, connections: Vec<Connection>) -> System {
        System {
            components,
            connections,
            disturbances: Vec::new(),
            experiment: Experiment {
                start: 0.0,
                stop: 1.0,
                step: 0.1,
                algorithm: Algorithm::GaussSeidel,
            },
        }
    }

    /// Today's layout: references, plant, controllers; the controllers step in file order
    /// (a later one after an earlier one it reads), the plant last.
    #[test]
    fn legacy_layout_and_order() {
        let (r, ri) = references();
        let (p, pi) = plant();
        // c2 reads c1.u through its r input: c1 before c2 whatever the file order.
        let s = system(
            vec![r, p, fmu("c2"), fmu("c1")],
            vec![
                connect("c1.u", "c2.r"),
                connect("plant.x", "c2.y"),
                connect("c2.u", "plant.ux"),
                connect("ref.x", "c1.r"),
                connect("plant.x", "c1.y"),
                connect("c1.u", "plant.ux"),
            ],
        );
        let mut c2 = controller();
        c2.ports[0].unit = "1".into();
        let w = resolve(&s, &[ri, pi, c2, controller()]).unwrap_or_else(|e| panic!("{e}"));
        let names: Vec<&str> = w.signals.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time", "ref.x", "plant.x", "c2.u", "c1.u", "plant.ux", "plant.uy"
            ]
        );
        assert_eq!(w.order, [3, 2, 1]);
        assert_eq!(w.unconnected, [PortRef::new("plant", "uy")]);
        // plant.ux is the sum of c2.u and c1.u in connection order, into its own column.
        let ux = &w.components[1].inputs[0];
        assert_eq!((ux.direct, ux.column), (None, Some(5)));
        assert_eq!(ux.terms.iter().map(|t| t.slot).collect::<Vec<_>>(), [3, 4]);
        // A plain connection into an FMU input is a copy, without a column.
        assert_eq!(w.components[3].inputs[0].direct, Some(1));
    }

    #[test]
    fn algebraic_loop_names_the_cycle_and_jacobi_accepts_it() {
        let mut s = system(
            vec![fmu("s1"), fmu("s2")],
            vec![connect("s1.y", "s2.a"), connect("s2.y", "s1.a")],
        );
        let e = resolve(&s, &[sum(), sum()]).unwrap_err().to_string();
        assert!(
            e.contains("algebraic loop") && e.contains("s1.a -> s1.y -> s2.a -> s2.y -> s1.a"),
            "{e}"
        );
        s.experiment.algorithm = Algorithm::Jacobi;
        assert!(resolve(&s, &[sum(), sum()]).is_ok());
    }

    #[test]
    fn no_loop_through_an_output_without_feedthrough() {
        let (p, pi) = plant();
        let s = system(
            vec![p, fmu("c")],
            vec![connect("plant.x", "c.y"), connect("c.u", "plant.ux")],
        );
        let w = resolve(&s, &[pi, controller()]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.order, [1, 0]);
    }

    #[test]
    fn type_and_unit_mismatches_are_errors_naming_both_ends() {
        let s = system(vec![fmu("c"), fmu("s")], vec![connect("s.y", "c.r")]);
        let e = resolve(&s, &[controller(), sum()]).unwrap_err().to_string();
        assert!(
            e.contains("unit mismatch") && e.contains("s.y") && e.contains("'m'"),
            "{e}"
        );

        let mut boolean = sum();
        boolean.ports[0].ty = PortType::Boolean;
        let s = system(vec![fmu("s"), fmu("b")], vec![connect("s.y", "b.a")]);
        let e = resolve(&s, &[sum(), boolean]).unwrap_err().to_string();
        assert!(e.contains("s.y is Real but b.a is Boolean"), "{e}");

        // Undeclared units and spellings of the same unit are no mismatch.
        let mut free = sum();
        free.ports[2].unit.clear();
        let s = system(vec![fmu("c"), fmu("s")], vec![connect("s.y", "c.r")]);
        assert!(resolve(&s, &[controller(), free]).is_ok());
        assert!(same_unit("N.m", "N*m") && same_unit("rad/s2", "rad/s^2"));
        assert!(!same_unit("m", "mm"));
    }

    #[test]
    fn unknown_ports_list_the_valid_ones_and_unconnected_inputs_are_listed() {
        let s = system(vec![fmu("s")], vec![connect("s.y", "s.c")]);
        let e = resolve(&s, &[sum()]).unwrap_err().to_string();
        assert!(e.contains("no input 'c'") && e.contains("a, b"), "{e}");
        let s = system(vec![fmu("s")], vec![connect("time", "s.a")]);
        let e = resolve(&s, &[sum()]).unwrap_err().to_string();
        assert!(e.contains("time -> s.a") && e.contains("'s'"), "{e}");
        let mut free = sum();
        free.ports[0].unit.clear();
        let w = resolve(&s, &[free]).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(w.unconnected, [PortRef::new("s", "b")]);
        assert_eq!(w.components[0].inputs[0].direct, Some(0));
    }
}
