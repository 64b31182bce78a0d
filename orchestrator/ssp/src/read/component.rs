//! `ssd:Component`s: their FMU source, OSP step size hint, connectors and bindings.

use std::fs;
use std::path::PathBuf;

use roxmltree::Node;

use super::error::SspError;
use super::reader::Reader;
use super::xml::*;
use super::*;
use crate::{Component, Connector, ConnectorKind, ConnectorType, Experiment};

impl Reader<'_> {
    pub(super) fn component(
        &self,
        n: Node,
        experiment: &Experiment,
    ) -> Result<Component, SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        if let Some(ty) = n.attribute("type")
            && ty.trim() != FMU_MIME
        {
            let what = match ty.trim() {
                "application/x-ssp-definition" | "application/x-ssp-package" => {
                    format!("a component of type {ty:?} (a nested system)")
                }
                _ => format!("a component of type {ty:?}"),
            };
            return Err(ctx.unsupported(
                n,
                what,
                format!(
                    "components must be FMUs: export the part as an FMI 2.0 co-simulation \
                     FMU and write type=\"{FMU_MIME}\" (or leave type out)"
                ),
            ));
        }
        match n.attribute("implementation").map(str::trim) {
            None | Some("any") | Some("CoSimulation") => {}
            Some("ModelExchange") => {
                return Err(ctx.unsupported(
                    n,
                    "implementation=\"ModelExchange\"",
                    "use an FMU with a co-simulation implementation and write \
                     implementation=\"CoSimulation\" (or leave it out)",
                ));
            }
            Some(other) => {
                return Err(ctx.invalid(
                    n,
                    format!("implementation={other:?} is not an FMU implementation"),
                    "write implementation=\"CoSimulation\" (or leave it out)",
                ));
            }
        }
        let uri = ctx.required(n, "source")?;
        let source = self.fmu_source(n, uri)?;

        let allowed = [
            "ssd:Connectors",
            "ssd:ElementGeometry",
            "ssd:ParameterBindings",
            "ssd:Annotations",
        ];
        let (mut connectors_node, mut bindings, mut notes) = (None, None, None);
        for c in ctx.kids(n)? {
            match (in_ns(c, SSD_NS), c.tag_name().name()) {
                (true, "Connectors") => ctx.once(&mut connectors_node, c, n)?,
                (true, "ParameterBindings") => ctx.once(&mut bindings, c, n)?,
                (true, "Annotations") => ctx.once(&mut notes, c, n)?,
                (true, "ElementGeometry") => {}
                _ => return Err(ctx.unknown_element(c, n, &allowed)),
            }
        }

        let mut connectors: Vec<Connector> = Vec::new();
        if let Some(cs) = connectors_node {
            let mut lines: Vec<u32> = Vec::new();
            for c in ctx.kids(cs)? {
                if !is(c, SSD_NS, "Connector") {
                    return Err(ctx.unknown_element(c, cs, &["ssd:Connector"]));
                }
                let conn = self.connector(c)?;
                if let Some(i) = connectors.iter().position(|o| o.name == conn.name) {
                    return Err(ctx.invalid(
                        c,
                        format!(
                            "a second connector {:?} in component {name:?} (the first is on \
                             line {})",
                            conn.name, lines[i]
                        ),
                        "declare each connector once",
                    ));
                }
                lines.push(ctx.loc(c).line);
                connectors.push(conn);
            }
        }

        let parameters = match bindings {
            Some(b) => self
                .bindings(b)?
                .into_iter()
                .map(|p| (p.name, p.value))
                .collect(),
            None => Vec::new(),
        };

        let hosting = match notes {
            Some(notes) => self.hosting(notes, &name)?,
            None => None,
        };
        let mut hint: Option<f64> = None;
        if let Some(notes) = notes {
            for body in self.osp_annotations(notes)? {
                if is(body, OSP_NS, "StepSizeHint") {
                    if hint.is_some() {
                        return Err(ctx.invalid(
                            body,
                            format!("a second step size hint for component {name:?}"),
                            "keep one osp:StepSizeHint",
                        ));
                    }
                    let h = ctx.positive(body, "value")?;
                    if let Some(base) = experiment.base_step {
                        let ratio = h / base;
                        let whole = ratio.round();
                        if whole < 1.0 || (ratio - whole).abs() > 1e-9 * ratio.max(1.0) {
                            return Err(ctx.invalid(
                                body,
                                format!(
                                    "step size hint {h} s of component {name:?} is not a whole \
                                     multiple of the base step {base} s"
                                ),
                                format!(
                                    "give a multiple of {base}, e.g. value=\"{}\"",
                                    (base * whole.max(1.0) * 1e12).round() / 1e12
                                ),
                            ));
                        }
                    }
                    hint = Some(h);
                } else if in_ns(body, OSP_NS) {
                    return Err(ctx.unsupported(
                        body,
                        format!("the OSP component annotation {}", qname(body)),
                        "use <osp:StepSizeHint value=\"…\"/> or remove it",
                    ));
                } else {
                    return Err(ctx.unknown_element(
                        body,
                        body.parent().unwrap_or(body),
                        &["osp:StepSizeHint"],
                    ));
                }
            }
        }

        Ok(Component {
            name,
            source,
            connectors,
            parameters,
            step_size_hint: hint,
            hosting,
        })
    }

    /// The component's hosting annotation, if it has one.
    fn hosting(
        &self,
        notes: Node,
        name: &str,
    ) -> Result<Option<cosim_scenario::Hosting>, SspError> {
        let ctx = self.ctx();
        let mut found = None;
        for a in ctx.kids(notes)? {
            if a.attribute("type").map(str::trim) != Some(HOSTING_ANNOTATION_TYPE) {
                continue;
            }
            for h in ctx.kids(a)? {
                if !is(h, HOSTING_NS, "Hosting") || found.is_some() {
                    return Err(ctx.invalid(
                        h,
                        format!("the hosting annotation of component {name:?} holds {}", qname(h)),
                        format!("hold one <cosim:Hosting host=\"process\"/> (xmlns:cosim=\"{HOSTING_NS}\")"),
                    ));
                }
                found = Some(self.hosting_element(h)?);
            }
        }
        Ok(found)
    }

    fn hosting_element(&self, h: Node) -> Result<cosim_scenario::Hosting, SspError> {
        let ctx = self.ctx();
        let mut hosting = cosim_scenario::Hosting {
            host: ctx.required(h, "host")?.trim().to_string(),
            ..Default::default()
        };
        if !cosim_scenario::HOSTS.contains(&hosting.host.as_str()) {
            return Err(ctx.invalid(
                h,
                format!("host={:?} is not a host of this build", hosting.host),
                "write host=\"local\" (in the cosim process) or host=\"process\" (a child \
                 process of its own)",
            ));
        }
        if h.attribute("call_timeout").is_some() {
            hosting.call_timeout = ctx.positive(h, "call_timeout")?;
        }
        if h.attribute("snapshot_every").is_some() {
            hosting.snapshot_every = ctx.positive(h, "snapshot_every")?;
        }
        if let Some(v) = h.attribute("on_fault") {
            hosting.on_fault = cosim_scenario::OnFault::parse(v.trim()).ok_or_else(|| {
                ctx.invalid(
                    h,
                    format!("on_fault={v:?} is not a way to handle a fault"),
                    "write on_fault=\"fail\" or on_fault=\"restore\"",
                )
            })?;
        }
        Ok(hosting)
    }

    /// Resolves a component's `source`; with `check_sources`, the file must exist.
    pub(super) fn fmu_source(&self, n: Node, uri: &str) -> Result<PathBuf, SspError> {
        let ctx = self.ctx();
        let rel = ctx.relative_uri(n, "source", uri)?;
        let path = self.root.join(&rel);
        if !self.check_sources {
            return Ok(path);
        }
        let missing = |problem: String, fix: String| SspError::MissingFile {
            at: ctx.loc(n),
            problem,
            fix,
        };
        match self.archive {
            Some(archive) => {
                let inside = fs::canonicalize(&path)
                    .ok()
                    .filter(|p| p.starts_with(self.root) && p.is_file());
                inside.ok_or_else(|| {
                    missing(
                        format!("FMU {uri:?} is not in the archive {}", archive.display()),
                        format!(
                            "add the FMU to the archive as {} or correct source",
                            rel.display()
                        ),
                    )
                })
            }
            None => match fs::canonicalize(&path) {
                Ok(p) if p.is_file() => Ok(p),
                Ok(p) => Err(missing(
                    format!("source {uri:?} is not a file ({})", p.display()),
                    "point source at the .fmu file (a zip archive), not a folder".into(),
                )),
                Err(_) => Err(missing(
                    format!("FMU {uri:?} not found (no file {})", path.display()),
                    "put the FMU there or correct source (it is relative to the .ssd's folder)"
                        .into(),
                )),
            },
        }
    }

    pub(super) fn connector(&self, n: Node) -> Result<Connector, SspError> {
        let ctx = self.ctx();
        let name = ctx.required(n, "name")?.to_string();
        let kind_s = ctx.required(n, "kind")?;
        let kind =
            match kind_s.trim() {
                "input" => ConnectorKind::Input,
                "output" => ConnectorKind::Output,
                "parameter" => ConnectorKind::Parameter,
                "calculatedParameter" => ConnectorKind::CalculatedParameter,
                "inout" => {
                    return Err(ctx.unsupported(
                        n,
                        "kind=\"inout\" (a signal dictionary connector)",
                        "give an FMU connector its variable's causality: kind=\"input\" or \
                     kind=\"output\"",
                    ));
                }
                other => return Err(ctx.invalid(
                    n,
                    format!("kind={other:?} is not a connector kind"),
                    "write kind=\"input\", \"output\", \"parameter\" or \"calculatedParameter\"",
                )),
            };
        let allowed = [
            "ssc:Real",
            "ssc:Integer",
            "ssc:Boolean",
            "ssd:ConnectorGeometry",
            "ssd:Annotations",
        ];
        let mut ty: Option<(ConnectorType, Node)> = None;
        for c in ctx.kids(n)? {
            let t = if in_ns(c, SSC_NS) {
                match c.tag_name().name() {
                    "Real" => ConnectorType::Real {
                        unit: c.attribute("unit").map(str::to_string),
                    },
                    "Integer" => ConnectorType::Integer,
                    "Boolean" => ConnectorType::Boolean,
                    t @ ("String" | "Enumeration" | "Binary") => {
                        return Err(ctx.unsupported(
                            c,
                            format!("connector {name:?} of type ssc:{t}"),
                            "connect only Real, Integer and Boolean variables; remove this \
                             connector and its connections",
                        ));
                    }
                    _ => return Err(ctx.unknown_element(c, n, &allowed)),
                }
            } else if is(c, SSD_NS, "ConnectorGeometry") || is(c, SSD_NS, "Annotations") {
                continue;
            } else {
                return Err(ctx.unknown_element(c, n, &allowed));
            };
            if let Some((_, first)) = ty {
                let line = first.document().text_pos_at(first.range().start).row;
                return Err(ctx.invalid(
                    c,
                    format!("a second type for connector {name:?} (the first is on line {line})"),
                    "give the connector one type",
                ));
            }
            ty = Some((t, c));
        }
        let Some((ty, _)) = ty else {
            return Err(ctx.invalid(
                n,
                "declares no type",
                "add the FMU variable's type inside the connector: <ssc:Real/> (with unit=\"…\" \
                 if it has one), <ssc:Integer/> or <ssc:Boolean/>",
            ));
        };
        Ok(Connector { name, kind, ty })
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::super::*;
    use cosim_scenario::{Hosting, OnFault};

    fn component(annotations: &str) -> Result<crate::SystemFile, SspError> {
        parse_str(&ssd(&format!(
            r#"<ssd:System name="s"><ssd:Elements><ssd:Component name="a" source="a.fmu">
<ssd:Annotations>{annotations}</ssd:Annotations></ssd:Component></ssd:Elements></ssd:System>"#
        )))
    }

    fn hosting(attributes: &str) -> String {
        format!(
            r#"<ssc:Annotation type="{HOSTING_ANNOTATION_TYPE}"><cosim:Hosting xmlns:cosim="{HOSTING_NS}" {attributes}/></ssc:Annotation>"#
        )
    }

    #[test]
    fn the_hosting_annotation_gives_the_component_its_host() {
        let s = component(&hosting(
            r#"host="process" call_timeout="2.5" on_fault="restore" snapshot_every="0.5""#,
        ))
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            s.components[0].hosting,
            Some(Hosting {
                host: "process".into(),
                call_timeout: 2.5,
                on_fault: OnFault::Restore,
                snapshot_every: 0.5,
            })
        );
        // Only `host` is required; the rest keeps the scenario's defaults.
        let s = component(&hosting(r#"host="process""#)).unwrap_or_else(|e| panic!("{e}"));
        let h = s.components[0].hosting.clone().unwrap_or_default();
        assert_eq!((h.call_timeout, h.on_fault), (60.0, OnFault::Fail));
        // Without the annotation: in-process.
        let s = component("").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.components[0].hosting, None);
    }

    #[test]
    fn a_bad_hosting_annotation_is_an_error_naming_the_attribute() {
        for (attributes, says) in [
            (r#"host="lab-pc""#, "host=\"lab-pc\" is not a host"),
            (r#"host="process" on_fault="retry""#, "on_fault=\"retry\""),
            (
                r#"host="process" call_timeout="0""#,
                "call_timeout=\"0\" is not positive",
            ),
            (r#"call_timeout="1""#, "has no host attribute"),
        ] {
            let Err(e) = component(&hosting(attributes)) else {
                panic!("{attributes} was accepted")
            };
            assert!(e.to_string().contains(says), "{attributes}: {e}");
        }
    }
}
