//! The `.ssd` document: its root, `ssd:DefaultExperiment` with the OSP algorithm, the OSP
//! annotations, and the `ssd:System` with its elements and connections.

use std::collections::HashMap;
use std::path::Path;

use roxmltree::{Document, Node};

use super::error::SspError;
use super::reader::Reader;
use super::xml::*;
use super::*;
use crate::{Component, Connection, Experiment, ParameterValue, SystemFile};

pub(super) fn parse(
    text: &str,
    file: &Path,
    root: &Path,
    archive: Option<&Path>,
    check_sources: bool,
) -> Result<SystemFile, SspError> {
    let doc = parse_xml(text, file)?;
    let reader = Reader {
        file,
        root,
        archive,
        check_sources,
    };
    reader.document(&doc)
}

impl Reader<'_> {
    pub(super) fn document(&self, doc: &Document) -> Result<SystemFile, SspError> {
        let ctx = self.ctx();
        let top = doc.root_element();
        if !is(top, SSD_NS, "SystemStructureDescription") {
            return Err(ctx.invalid(
                top,
                "is not an SSP system structure description",
                format!(
                    "the root element must be <ssd:SystemStructureDescription \
                     xmlns:ssd=\"{SSD_NS}\" version=\"1.0\" name=\"…\">"
                ),
            ));
        }
        ctx.version(top, "SSD")?;
        let name = ctx.required(top, "name")?.to_string();
        let allowed = [
            "ssd:System",
            "ssd:Enumerations",
            "ssd:Units",
            "ssd:DefaultExperiment",
            "ssd:Annotations",
        ];
        let (mut system, mut experiment, mut enums, mut units, mut notes) =
            (None, None, None, None, None);
        for c in ctx.kids(top)? {
            let slot = match (in_ns(c, SSD_NS), c.tag_name().name()) {
                (true, "System") => &mut system,
                (true, "DefaultExperiment") => &mut experiment,
                (true, "Enumerations") => &mut enums,
                (true, "Units") => &mut units,
                (true, "Annotations") => &mut notes,
                _ => return Err(ctx.unknown_element(c, top, &allowed)),
            };
            ctx.once(slot, c, top)?;
        }
        let experiment = match experiment {
            Some(e) => self.experiment(e)?,
            None => Experiment {
                start: 0.0,
                stop: None,
                base_step: None,
            },
        };
        let Some(system) = system else {
            return Err(ctx.invalid(
                top,
                "holds no ssd:System",
                "add <ssd:System name=\"…\"> with the components in <ssd:Elements>",
            ));
        };
        let (sys_name, components, connections) = self.system(system, &experiment)?;
        Ok(SystemFile {
            name,
            system: sys_name,
            components,
            connections,
            experiment,
        })
    }

    pub(super) fn experiment(&self, n: Node) -> Result<Experiment, SspError> {
        let ctx = self.ctx();
        let start = ctx.opt_real(n, "startTime")?.unwrap_or(0.0);
        let stop = ctx.opt_real(n, "stopTime")?;
        if let Some(stop) = stop
            && stop <= start
        {
            return Err(ctx.invalid(
                n,
                format!("stopTime {stop} is not after startTime {start}"),
                "give a stopTime greater than startTime",
            ));
        }
        let mut base: Option<(f64, Node)> = None;
        for c in ctx.kids(n)? {
            if !is(c, SSD_NS, "Annotations") {
                return Err(ctx.unknown_element(c, n, &["ssd:Annotations"]));
            }
            for body in self.osp_annotations(c)? {
                // libcosim writes <osp:Algorithm><osp:FixedStepAlgorithm …/></osp:Algorithm>;
                // a bare <osp:FixedStepAlgorithm> is read too.
                let algorithms = if is(body, OSP_NS, "Algorithm") {
                    ctx.kids(body)?
                } else {
                    vec![body]
                };
                for a in algorithms {
                    if is(a, OSP_NS, "FixedStepAlgorithm") {
                        if let Some((_, first)) = base {
                            let line = first.document().text_pos_at(first.range().start).row;
                            return Err(ctx.invalid(
                                a,
                                format!("a second base step (the first is on line {line})"),
                                "keep one osp:FixedStepAlgorithm",
                            ));
                        }
                        // numWorkerThreads is a threading hint of libcosim's: no effect here.
                        base = Some((ctx.positive(a, "baseStepSize")?, a));
                    } else if in_ns(a, OSP_NS) {
                        return Err(ctx.unsupported(
                            a,
                            format!("the OSP algorithm {}", qname(a)),
                            "use <osp:FixedStepAlgorithm baseStepSize=\"…\"/>",
                        ));
                    } else {
                        return Err(ctx.unknown_element(
                            a,
                            a.parent().unwrap_or(a),
                            &["osp:Algorithm", "osp:FixedStepAlgorithm"],
                        ));
                    }
                }
            }
        }
        Ok(Experiment {
            start,
            stop,
            base_step: base.map(|(x, _)| x),
        })
    }

    /// The contents of the OSP annotations (`ssc:Annotation type="com.opensimulationplatform"`)
    /// in an `ssd:Annotations`; annotations of other types are vendor data and skipped.
    pub(super) fn osp_annotations<'a, 'i>(
        &self,
        n: Node<'a, 'i>,
    ) -> Result<Vec<Node<'a, 'i>>, SspError> {
        let ctx = self.ctx();
        let mut out = Vec::new();
        for a in ctx.kids(n)? {
            if !is(a, SSC_NS, "Annotation") {
                return Err(ctx.unknown_element(a, n, &["ssc:Annotation"]));
            }
            let ty = ctx.required(a, "type")?;
            if ty.trim() != OSP_ANNOTATION_TYPE {
                continue;
            }
            out.extend(ctx.kids(a)?);
        }
        Ok(out)
    }

    pub(super) fn system(
        &self,
        n: Node,
        experiment: &Experiment,
    ) -> Result<(String, Vec<Component>, Vec<Connection>), SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        let allowed = [
            "ssd:Elements",
            "ssd:Connections",
            "ssd:ParameterBindings",
            "ssd:ElementGeometry",
            "ssd:SystemGeometry",
            "ssd:GraphicalElements",
            "ssd:Annotations",
        ];
        let (mut elements, mut connections, mut bindings) = (None, None, None);
        for c in ctx.kids(n)? {
            if !in_ns(c, SSD_NS) {
                return Err(ctx.unknown_element(c, n, &allowed));
            }
            match c.tag_name().name() {
                "Elements" => ctx.once(&mut elements, c, n)?,
                "Connections" => ctx.once(&mut connections, c, n)?,
                "ParameterBindings" => ctx.once(&mut bindings, c, n)?,
                "Connectors" => {
                    return Err(ctx.unsupported(
                        c,
                        "connectors of the system itself (an outer interface)",
                        "remove the system's <ssd:Connectors> and connect the components' \
                         connectors to each other",
                    ));
                }
                "SignalDictionaries" => {
                    return Err(ctx.unsupported(
                        c,
                        "signal dictionaries (ssb)",
                        "remove <ssd:SignalDictionaries> and connect the components' connectors \
                         directly",
                    ));
                }
                "ElementGeometry" | "SystemGeometry" | "GraphicalElements" | "Annotations" => {}
                _ => return Err(ctx.unknown_element(c, n, &allowed)),
            }
        }

        let mut components: Vec<Component> = Vec::new();
        let mut lines: Vec<u32> = Vec::new();
        if let Some(elements) = elements {
            for c in ctx.kids(elements)? {
                if is(c, SSD_NS, "Component") {
                    let comp = self.component(c, experiment)?;
                    if let Some(i) = components.iter().position(|o| o.name == comp.name) {
                        return Err(ctx.invalid(
                            c,
                            format!(
                                "a second component named {:?} (the first is on line {})",
                                comp.name, lines[i]
                            ),
                            "give every component a unique name",
                        ));
                    }
                    lines.push(ctx.loc(c).line);
                    components.push(comp);
                } else if is(c, SSD_NS, "System") {
                    return Err(ctx.unsupported(
                        c,
                        "a nested ssd:System",
                        "flatten the system: put its components into the outer <ssd:Elements> \
                         and its connections into the outer <ssd:Connections>",
                    ));
                } else if is(c, SSD_NS, "SignalDictionaryReference") {
                    return Err(ctx.unsupported(
                        c,
                        "a signal dictionary reference",
                        "replace the dictionary's signals by direct connections between the \
                         components' connectors",
                    ));
                } else {
                    return Err(ctx.unknown_element(c, elements, &["ssd:Component"]));
                }
            }
        }

        // System-level bindings come first: a component's own bindings take priority (SSP 1.0,
        // 5.3.5), and later entries in `Component::parameters` win.
        if let Some(b) = bindings {
            let mut system_params: Vec<Vec<(String, ParameterValue)>> =
                vec![Vec::new(); components.len()];
            for p in self.bindings(b)? {
                let target = components
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| {
                        p.name.len() > c.name.len() + 1
                            && p.name.starts_with(&c.name)
                            && p.name.as_bytes()[c.name.len()] == b'.'
                    })
                    .max_by_key(|(_, c)| c.name.len());
                let Some((i, c)) = target else {
                    let names: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
                    return Err(SspError::UnknownReference {
                        at: p.at,
                        problem: format!("system-level parameter {:?} names no component", p.name),
                        fix: format!(
                            "name it <component>.<variable> (or give the binding \
                             prefix=\"<component>.\") with a component among {}, or move the \
                             binding into the component",
                            list(&names)
                        ),
                    });
                };
                let var = p.name[c.name.len() + 1..].to_string();
                system_params[i].push((var, p.value));
            }
            for (c, mut params) in components.iter_mut().zip(system_params) {
                params.append(&mut c.parameters);
                c.parameters = params;
            }
        }

        let mut conns = Vec::new();
        if let Some(connections) = connections {
            let mut fed: HashMap<(String, String), u32> = HashMap::new();
            for c in ctx.kids(connections)? {
                if !is(c, SSD_NS, "Connection") {
                    return Err(ctx.unknown_element(c, connections, &["ssd:Connection"]));
                }
                let conn = self.connection(c, &components)?;
                let line = ctx.loc(c).line;
                if let Some(first) = fed.insert(conn.end.clone(), line) {
                    return Err(ctx.invalid(
                        c,
                        format!(
                            "input {}.{} is fed twice (also by the connection on line {first})",
                            conn.end.0, conn.end.1
                        ),
                        "remove one of the connections; an input takes one source",
                    ));
                }
                conns.push(conn);
            }
        }
        Ok((name, components, conns))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::fixtures::*;
    use super::super::*;
    use crate::*;

    #[test]
    fn minimal_system_and_defaults() {
        let s = parse_str(&ssd(
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="sub/a%20b.fmu"/></ssd:Elements></ssd:System>"#,
        ))
        .unwrap();
        assert_eq!(s.name, "t");
        assert_eq!(s.system, "s");
        assert_eq!(s.components[0].source, Path::new("/r/sub/a b.fmu"));
        assert_eq!(
            s.experiment,
            Experiment {
                start: 0.0,
                stop: None,
                base_step: None
            }
        );
    }

    #[test]
    fn other_annotation_types_are_skipped() {
        let s = parse_str(&ssd(
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="a.fmu">
<ssd:Annotations><ssc:Annotation type="org.example"><x:Y xmlns:x="urn:x"/></ssc:Annotation></ssd:Annotations>
</ssd:Component></ssd:Elements></ssd:System>
<ssd:DefaultExperiment startTime="1" stopTime="2"><ssd:Annotations>
<ssc:Annotation type="com.opensimulationplatform"><osp:FixedStepAlgorithm baseStepSize="0.5"/></ssc:Annotation>
</ssd:Annotations></ssd:DefaultExperiment>"#,
        ))
        .unwrap();
        assert_eq!(s.components[0].step_size_hint, None);
        assert_eq!(
            s.experiment,
            Experiment {
                start: 1.0,
                stop: Some(2.0),
                base_step: Some(0.5)
            }
        );
    }
}
