//! Reading SSP 1.0: an `.ssp` archive, a folder holding `SystemStructure.ssd`, or an `.ssd` file,
//! into a [`SystemFile`].
//!
//! What is read:
//! - `ssd:Component`s of type `application/x-fmu-sharedlibrary` (the default), with their
//!   `source` resolved against the folder of the `.ssd` (the archive root for an archive);
//! - their `ssd:Connectors` (`ssc:Real` with its `unit`, `ssc:Integer`, `ssc:Boolean`);
//! - `ssd:Connections`, with an optional `ssc:LinearTransformation`;
//! - `ssd:ParameterBindings`, inline (`ssd:ParameterValues` holding an `ssv:ParameterSet`) or in
//!   an `.ssv` file (`source`, relative to the `.ssd`'s folder), with their `prefix`; bindings on
//!   the `ssd:System` apply to the component their (prefixed) names start with (`ctrl.Kp`);
//! - `ssd:DefaultExperiment` `startTime`/`stopTime`;
//! - the OSP annotations libcosim writes and reads (namespace [`OSP_NS`], annotation type
//!   [`OSP_ANNOTATION_TYPE`]): `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize` in the
//!   default experiment, and `osp:StepSizeHint value` on a component;
//! - cosim's own hosting annotation on a component ([`HOSTING_ANNOTATION_TYPE`]: where it runs,
//!   its call timeout, what a fault of it does).
//!
//! Everything else SSP 1.0 defines is an error naming the element, its line and what to do
//! instead: nested systems, signal dictionaries, system connectors, parameter mappings,
//! String/Enumeration/Binary types, mapping transformations, other component types, Model
//! Exchange. Nothing is silently dropped, with three deliberate exceptions that carry no
//! simulation semantics:
//! - **annotations of other types** (`ssc:Annotation type="…"` other than
//!   [`OSP_ANNOTATION_TYPE`]), and annotations on elements where OSP defines none of ours: SSP
//!   makes annotations the place for vendor data, which a tool that does not know the vendor
//!   must skip;
//! - **definitions** (`ssc:Units`, `ssc:Enumerations`): they only define names; a connector or
//!   parameter that would need them is checked where it is used;
//! - **graphics** (`ssd:ElementGeometry`, `ssd:ConnectorGeometry`, `ssd:ConnectionGeometry`,
//!   `ssd:SystemGeometry`, `ssd:GraphicalElements`): drawing data of editors.
//!
//! Units are not converted: a connection between `ssc:Real` connectors declaring different units
//! is an error unless it says `suppressUnitConversion="true"`.
//!
//! Every error is one line: `file:line: <element name="…">: problem; fix: what to change`.

mod archive;
mod component;
mod connection;
mod error;
#[cfg(test)]
mod fixtures;
mod parameters;
mod reader;
mod ssd;
mod xml;

use std::path::Path;

use crate::SystemFile;

pub use archive::{Opened, open};
pub use error::{Loc, SspError};

/// `ssd:` — SystemStructureDescription.
pub const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// `ssc:` — SystemStructureCommon.
pub const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// `ssv:` — SystemStructureParameterValues.
pub const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// `ssm:` — SystemStructureParameterMapping (not supported).
pub const SSM_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping";
/// `ssb:` — SystemStructureSignalDictionary (not supported).
pub const SSB_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary";
/// `osp:` — the Open Simulation Platform's SSP annotations, as libcosim spells them.
pub const OSP_NS: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// The `type` of an `ssc:Annotation` holding OSP elements.
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
/// The `type` of an `ssc:Annotation` holding cosim's hosting of a component:
/// `<cosim:Hosting host="process" call_timeout="10" on_fault="restore" snapshot_every="1"/>`,
/// each attribute but `host` optional (the scenario keys and their defaults).
pub const HOSTING_ANNOTATION_TYPE: &str = "org.cosim.hosting";
/// `cosim:` — the namespace of [`HOSTING_ANNOTATION_TYPE`]'s element.
pub const HOSTING_NS: &str = "https://cosim.dev/SSP/hosting";
/// The MIME type of an FMU component (the default of `ssd:Component type`).
pub const FMU_MIME: &str = "application/x-fmu-sharedlibrary";
/// The MIME type of an SSV parameter set (the default of `ssd:ParameterBinding type`).
pub const PARAMETER_SET_MIME: &str = "application/x-ssp-parameter-set";
/// The system file of an archive or folder.
pub const DEFAULT_SSD: &str = "SystemStructure.ssd";

/// Parses the text of an `.ssd`. `file` names it in errors (and its folder names `.ssv` files in
/// errors); `root` is the folder the `.ssd` is in, against which component sources and `.ssv`
/// sources are resolved. Reads the `.ssv` files the bindings name, but does not check that the
/// FMUs exist ([`open`] does); a source becomes `root` joined with the relative path.
pub fn parse_ssd(text: &str, file: &Path, root: &Path) -> Result<SystemFile, SspError> {
    ssd::parse(text, file, root, None, false)
}
