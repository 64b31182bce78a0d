//! Parameter bindings: inline `ssd:ParameterValues`, `.ssv` files and their `ssv:ParameterSet`.

use std::fs;
use std::io;

use roxmltree::Node;

use super::error::{SspError, io_error};
use super::reader::{Param, Reader};
use super::xml::*;
use super::*;
use crate::ParameterValue;

impl Reader<'_> {
    /// The parameters of an `ssd:ParameterBindings`, prefixed, in order.
    pub(super) fn bindings(&self, n: Node) -> Result<Vec<Param>, SspError> {
        let ctx = self.ctx();
        let mut out = Vec::new();
        for b in ctx.kids(n)? {
            if !is(b, SSD_NS, "ParameterBinding") {
                return Err(ctx.unknown_element(b, n, &["ssd:ParameterBinding"]));
            }
            if let Some(ty) = b.attribute("type")
                && ty.trim() != PARAMETER_SET_MIME
            {
                return Err(ctx.unsupported(
                    b,
                    format!("a parameter binding of type {ty:?}"),
                    format!(
                        "give the values as an SSV parameter set (type=\"{PARAMETER_SET_MIME}\" \
                         or no type)"
                    ),
                ));
            }
            match b.attribute("sourceBase").map(str::trim) {
                None | Some("SSD") => {}
                Some("component") => {
                    return Err(ctx.unsupported(
                        b,
                        "sourceBase=\"component\" (a parameter file inside the FMU)",
                        "put the .ssv file beside the .ssd and remove sourceBase",
                    ));
                }
                Some(other) => {
                    return Err(ctx.invalid(
                        b,
                        format!("sourceBase={other:?} is neither \"SSD\" nor \"component\""),
                        "remove sourceBase",
                    ));
                }
            }
            let prefix = b.attribute("prefix").unwrap_or("");
            let allowed = ["ssd:ParameterValues", "ssd:Annotations"];
            let mut values = None;
            for c in ctx.kids(b)? {
                if is(c, SSD_NS, "ParameterValues") {
                    ctx.once(&mut values, c, b)?;
                } else if is(c, SSD_NS, "ParameterMapping") {
                    return Err(ctx.unsupported(
                        c,
                        "a parameter mapping (ssd:ParameterMapping)",
                        "name the parameters in the parameter set by the FMU's variable names \
                         and remove the mapping",
                    ));
                } else if is(c, SSD_NS, "Annotations") {
                } else {
                    return Err(ctx.unknown_element(c, b, &allowed));
                }
            }
            match (b.attribute("source"), values) {
                (Some(_), Some(v)) => {
                    return Err(ctx.invalid(
                        v,
                        "inline values in a binding that also has a source",
                        "remove either the source attribute or the <ssd:ParameterValues>",
                    ));
                }
                (Some(uri), None) => out.extend(self.ssv_file(b, uri, prefix)?),
                (None, Some(v)) => {
                    let mut set = None;
                    for c in ctx.kids(v)? {
                        if is(c, SSV_NS, "ParameterSet") {
                            ctx.once(&mut set, c, v)?;
                        } else if in_ns(c, SSM_NS) {
                            return Err(ctx.unsupported(
                                c,
                                "a parameter mapping (ssm)",
                                "give the values as an <ssv:ParameterSet>",
                            ));
                        } else {
                            return Err(ctx.unknown_element(c, v, &["ssv:ParameterSet"]));
                        }
                    }
                    let Some(set) = set else {
                        return Err(ctx.invalid(
                            v,
                            "holds no ssv:ParameterSet",
                            format!(
                                "put <ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" version=\"1.0\" \
                                 name=\"…\"> inside, or remove the binding"
                            ),
                        ));
                    };
                    out.extend(parameter_set(&ctx, set, prefix)?);
                }
                (None, None) => {
                    return Err(ctx.invalid(
                        b,
                        "has neither a source nor inline ssd:ParameterValues",
                        "add source=\"parameters.ssv\" or an inline <ssd:ParameterValues>",
                    ));
                }
            }
        }
        Ok(out)
    }

    /// The parameters of an `.ssv` file named by a binding.
    pub(super) fn ssv_file(
        &self,
        binding: Node,
        uri: &str,
        prefix: &str,
    ) -> Result<Vec<Param>, SspError> {
        let ctx = self.ctx();
        let rel = ctx.relative_uri(binding, "source", uri)?;
        let path = self.root.join(&rel);
        let shown = match self.file.parent() {
            Some(p) => p.join(&rel),
            None => rel.clone(),
        };
        let text = match fs::read(&path) {
            Ok(bytes) => String::from_utf8(bytes).map_err(|e| SspError::Xml {
                file: shown.clone(),
                line: 1,
                column: 1,
                message: format!("not UTF-8 ({e})"),
                fix: "save the file as UTF-8".into(),
            })?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let place = match self.archive {
                    Some(a) => format!("is not in the archive {}", a.display()),
                    None => format!("not found (no file {})", path.display()),
                };
                return Err(SspError::MissingFile {
                    at: ctx.loc(binding),
                    problem: format!("parameter file {uri:?} {place}"),
                    fix: "add the .ssv file or correct source (it is relative to the .ssd's \
                          folder)"
                        .into(),
                });
            }
            Err(e) => return Err(io_error(&shown, e)),
        };
        let doc = parse_xml(&text, &shown)?;
        let sctx = Ctx { file: &shown };
        let top = doc.root_element();
        if !is(top, SSV_NS, "ParameterSet") {
            return Err(sctx.invalid(
                top,
                "is not an SSV parameter set",
                format!(
                    "the root element must be <ssv:ParameterSet xmlns:ssv=\"{SSV_NS}\" \
                     version=\"1.0\" name=\"…\">"
                ),
            ));
        }
        parameter_set(&sctx, top, prefix)
    }
}

/// The parameters of an `ssv:ParameterSet`, each name prefixed with `prefix`.
pub(super) fn parameter_set(ctx: &Ctx, n: Node, prefix: &str) -> Result<Vec<Param>, SspError> {
    ctx.version(n, "SSV")?;
    ctx.required(n, "name")?;
    let allowed = [
        "ssv:Parameters",
        "ssv:Enumerations",
        "ssv:Units",
        "ssv:Annotations",
    ];
    let (mut params, mut enums, mut units, mut notes) = (None, None, None, None);
    for c in ctx.kids(n)? {
        let slot = match (in_ns(c, SSV_NS), c.tag_name().name()) {
            (true, "Parameters") => &mut params,
            (true, "Enumerations") => &mut enums,
            (true, "Units") => &mut units,
            (true, "Annotations") => &mut notes,
            _ => return Err(ctx.unknown_element(c, n, &allowed)),
        };
        ctx.once(slot, c, n)?;
    }
    let Some(params) = params else {
        return Err(ctx.invalid(
            n,
            "holds no ssv:Parameters",
            "add <ssv:Parameters> with the <ssv:Parameter name=\"…\"> entries",
        ));
    };
    let mut out = Vec::new();
    for p in ctx.kids(params)? {
        if !is(p, SSV_NS, "Parameter") {
            return Err(ctx.unknown_element(p, params, &["ssv:Parameter"]));
        }
        let name = ctx.required(p, "name")?;
        let allowed = ["ssv:Real", "ssv:Integer", "ssv:Boolean", "ssv:Annotations"];
        let mut value: Option<(ParameterValue, Node)> = None;
        for c in ctx.kids(p)? {
            let v = if in_ns(c, SSV_NS) {
                match c.tag_name().name() {
                    // The unit of a Real value is taken to be the FMU variable's: not converted.
                    "Real" => {
                        ParameterValue::Real(ctx.real(c, "value", ctx.required(c, "value")?)?)
                    }
                    "Integer" => ParameterValue::Integer(ctx.integer(
                        c,
                        "value",
                        ctx.required(c, "value")?,
                    )?),
                    "Boolean" => {
                        ParameterValue::Bool(ctx.boolean(c, "value", ctx.required(c, "value")?)?)
                    }
                    "Annotations" => continue,
                    t @ ("String" | "Enumeration" | "Binary") => {
                        return Err(ctx.unsupported(
                            c,
                            format!("parameter {name:?} of type ssv:{t}"),
                            "give Real, Integer or Boolean parameter values only; remove this \
                             parameter",
                        ));
                    }
                    _ => return Err(ctx.unknown_element(c, p, &allowed)),
                }
            } else {
                return Err(ctx.unknown_element(c, p, &allowed));
            };
            if let Some((_, first)) = value {
                let line = first.document().text_pos_at(first.range().start).row;
                return Err(ctx.invalid(
                    c,
                    format!("a second value for parameter {name:?} (the first is on line {line})"),
                    "give the parameter one value",
                ));
            }
            value = Some((v, c));
        }
        let Some((value, _)) = value else {
            return Err(ctx.invalid(
                p,
                "has no value",
                "add <ssv:Real value=\"…\"/>, <ssv:Integer value=\"…\"/> or \
                 <ssv:Boolean value=\"…\"/> inside the parameter",
            ));
        };
        out.push(Param {
            name: format!("{prefix}{name}"),
            value,
            at: ctx.loc(p),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::super::fixtures::*;
    use super::super::*;
    use crate::*;

    #[test]
    fn system_level_bindings_target_components() {
        let s = parse_str(&ssd(r#"<ssd:System name="s">
<ssd:ParameterBindings><ssd:ParameterBinding prefix="a."><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
<ssd:Elements><ssd:Component name="a" source="a.fmu">
<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="q"><ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="3"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
</ssd:Component></ssd:Elements></ssd:System>"#))
        .unwrap();
        assert_eq!(
            s.components[0].parameters,
            vec![
                ("k".to_string(), ParameterValue::Real(2.0)),
                ("k".to_string(), ParameterValue::Real(3.0))
            ]
        );
        let e = parse_str(&ssd(r#"<ssd:System name="s">
<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
  <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
    <ssv:Parameter name="zz.k"><ssv:Real value="2"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>
</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
<ssd:Elements><ssd:Component name="a" source="a.fmu"/></ssd:Elements></ssd:System>"#))
        .unwrap_err();
        assert!(matches!(e, SspError::UnknownReference { .. }), "{e}");
        assert_eq!(e.loc().unwrap().line, 10);
    }
}
