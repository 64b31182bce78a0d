//! What the unit tests of the readers share: an `.ssd` around a body, and a two-component system.

use std::path::Path;

use super::{SspError, parse_ssd};
use crate::SystemFile;

pub(super) const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="t"
xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
"#;

pub(super) fn ssd(body: &str) -> String {
    format!("{HEAD}{body}\n</ssd:SystemStructureDescription>\n")
}

pub(super) fn two(connections: &str) -> String {
    ssd(&format!(
        r#"<ssd:System name="s"><ssd:Elements>
<ssd:Component name="a" source="a.fmu"><ssd:Connectors>
  <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
  <ssd:Connector name="n" kind="output"><ssc:Integer/></ssd:Connector>
</ssd:Connectors></ssd:Component>
<ssd:Component name="b" source="b.fmu"><ssd:Connectors>
  <ssd:Connector name="u" kind="input"><ssc:Real unit="mm"/></ssd:Connector>
  <ssd:Connector name="v" kind="input"><ssc:Real unit="m"/></ssd:Connector>
</ssd:Connectors></ssd:Component>
</ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System>"#
    ))
}

pub(super) fn parse_str(text: &str) -> Result<SystemFile, SspError> {
    parse_ssd(text, Path::new("t.ssd"), Path::new("/r"))
}
