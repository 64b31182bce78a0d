//! `ssd:Connection`s: which output feeds which input, the types and units on both ends, and the
//! linear transformation.

use roxmltree::Node;

use super::error::SspError;
use super::reader::Reader;
use super::xml::*;
use super::*;
use crate::{Component, Connection, ConnectorKind, ConnectorType, Linear};

impl Reader<'_> {
    pub(super) fn connection(
        &self,
        n: Node,
        components: &[Component],
    ) -> Result<Connection, SspError> {
        let ctx = self.ctx();
        let (Some(se), Some(ee)) = (n.attribute("startElement"), n.attribute("endElement")) else {
            return Err(ctx.unsupported(
                n,
                "a connection to the system's own connectors (no startElement or endElement)",
                "connect two components: give both startElement and endElement",
            ));
        };
        let sc = ctx.required(n, "startConnector")?;
        let ec = ctx.required(n, "endConnector")?;
        let names: Vec<&str> = components.iter().map(|c| c.name.as_str()).collect();
        let find = |attr: &str, elem: &str, cattr: &str, conn: &str| {
            let comp = components.iter().find(|c| c.name == elem).ok_or_else(|| {
                ctx.unknown_ref(
                    n,
                    format!("{attr}={elem:?} names no component"),
                    format!("use one of the components {}", list(&names)),
                )
            })?;
            let connector = comp
                .connectors
                .iter()
                .find(|c| c.name == conn)
                .ok_or_else(|| {
                    let cs: Vec<&str> = comp.connectors.iter().map(|c| c.name.as_str()).collect();
                    ctx.unknown_ref(
                    n,
                    format!("{cattr}={conn:?}: component {elem:?} has no such connector"),
                    format!(
                        "declare {conn:?} in the <ssd:Connectors> of {elem:?}, or use one of {}",
                        list(&cs)
                    ),
                )
                })?;
            Ok::<_, SspError>(connector)
        };
        let start = find("startElement", se, "startConnector", sc)?;
        let end = find("endElement", ee, "endConnector", ec)?;

        let suppress = match n.attribute("suppressUnitConversion") {
            Some(s) => ctx.boolean(n, "suppressUnitConversion", s)?,
            None => false,
        };
        let allowed = [
            "ssc:LinearTransformation",
            "ssd:ConnectionGeometry",
            "ssd:Annotations",
        ];
        let mut linear: Option<Node> = None;
        for c in ctx.kids(n)? {
            if is(c, SSC_NS, "LinearTransformation") {
                ctx.once(&mut linear, c, n)?;
            } else if in_ns(c, SSC_NS)
                && matches!(
                    c.tag_name().name(),
                    "BooleanMappingTransformation"
                        | "IntegerMappingTransformation"
                        | "EnumerationMappingTransformation"
                )
            {
                return Err(ctx.unsupported(
                    c,
                    format!("the transformation {}", qname(c)),
                    "only ssc:LinearTransformation is run; map the values inside an FMU or \
                     remove the transformation",
                ));
            } else if is(c, SSD_NS, "ConnectionGeometry") || is(c, SSD_NS, "Annotations") {
            } else {
                return Err(ctx.unknown_element(c, n, &allowed));
            }
        }

        // SSP's start and end do not say which way data flows; the kinds do.
        use ConnectorKind::*;
        let (from, to, swapped) = match (start.kind, end.kind) {
            (Output, Input) => (start, end, false),
            (Input, Output) => (end, start, true),
            (CalculatedParameter, Parameter) | (Parameter, CalculatedParameter) => {
                return Err(ctx.unsupported(
                    n,
                    "a parameter connection (calculatedParameter to parameter)",
                    "connect an output to an input, or set the parameter with a parameter binding",
                ));
            }
            (a, b) => {
                return Err(ctx.invalid(
                    n,
                    format!(
                        "connects {se}.{sc} ({}) to {ee}.{ec} ({}); a connection joins an output \
                         and an input",
                        a.xml(),
                        b.xml()
                    ),
                    "connect an output connector to an input connector",
                ));
            }
        };
        let (from_el, to_el) = if swapped {
            ((ee, ec), (se, sc))
        } else {
            ((se, sc), (ee, ec))
        };
        match (&from.ty, &to.ty) {
            (ConnectorType::Real { unit: u1 }, ConnectorType::Real { unit: u2 }) => {
                if let (Some(u1), Some(u2)) = (u1, u2)
                    && u1 != u2
                    && !suppress
                {
                    return Err(ctx.invalid(
                        n,
                        format!(
                            "{}.{} is in {u1:?} but {}.{} is in {u2:?}, and units are not \
                             converted",
                            from_el.0, from_el.1, to_el.0, to_el.1
                        ),
                        "make the units equal, or convert with an ssc:LinearTransformation \
                         and write suppressUnitConversion=\"true\"",
                    ));
                }
            }
            (a, b) if std::mem::discriminant(a) == std::mem::discriminant(b) => {}
            (a, b) => {
                return Err(ctx.invalid(
                    n,
                    format!(
                        "connects {}.{} ({}) to {}.{} ({})",
                        from_el.0,
                        from_el.1,
                        type_name(a),
                        to_el.0,
                        to_el.1,
                        type_name(b)
                    ),
                    "connect connectors of the same type",
                ));
            }
        }
        let transform = match linear {
            Some(l) => {
                if !matches!(from.ty, ConnectorType::Real { .. }) {
                    return Err(ctx.invalid(
                        l,
                        format!(
                            "a linear transformation on a {} connection",
                            type_name(&from.ty)
                        ),
                        "use ssc:LinearTransformation only between ssc:Real connectors",
                    ));
                }
                Some(Linear {
                    factor: ctx.opt_real(l, "factor")?.unwrap_or(1.0),
                    offset: ctx.opt_real(l, "offset")?.unwrap_or(0.0),
                })
            }
            None => None,
        };
        Ok(Connection {
            start: (from_el.0.to_string(), from_el.1.to_string()),
            end: (to_el.0.to_string(), to_el.1.to_string()),
            transform,
        })
    }
}

pub(super) fn type_name(t: &ConnectorType) -> &'static str {
    match t {
        ConnectorType::Real { .. } => "Real",
        ConnectorType::Integer => "Integer",
        ConnectorType::Boolean => "Boolean",
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::fixtures::*;
    use super::super::*;
    use crate::*;

    #[test]
    fn connection_direction_follows_the_kinds() {
        let s = parse_str(&two(
            r#"<ssd:Connection startElement="b" startConnector="v" endElement="a" endConnector="y"/>"#,
        ))
        .unwrap();
        assert_eq!(s.connections[0].start, ("a".into(), "y".into()));
        assert_eq!(s.connections[0].end, ("b".into(), "v".into()));
    }

    #[test]
    fn units_are_not_converted() {
        let bad = two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>"#,
        );
        let e = parse_str(&bad).unwrap_err().to_string();
        assert!(
            e.contains("\"m\"") && e.contains("\"mm\"") && e.contains("suppressUnitConversion"),
            "{e}"
        );
        let ok = two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u" suppressUnitConversion="true"><ssc:LinearTransformation factor="1000"/></ssd:Connection>"#,
        );
        let s = parse_str(&ok).unwrap();
        assert_eq!(
            s.connections[0].transform,
            Some(Linear {
                factor: 1000.0,
                offset: 0.0
            })
        );
    }

    #[test]
    fn type_mismatch_and_fed_twice() {
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="n" endElement="b" endConnector="v"/>"#,
        ))
        .unwrap_err();
        assert!(e.to_string().contains("(Integer)"), "{e}");
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="v"/>
<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="v"/>"#,
        ))
        .unwrap_err();
        assert!(e.to_string().contains("fed twice"), "{e}");
    }

    #[test]
    fn output_to_output_is_invalid() {
        let e = parse_str(&two(
            r#"<ssd:Connection startElement="a" startConnector="y" endElement="a" endConnector="n"/>"#,
        ))
        .unwrap_err();
        assert!(matches!(e, SspError::Invalid { .. }), "{e}");
    }
}
