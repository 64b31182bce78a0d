//! The state of reading one `.ssd`, shared by the element readers (`ssd`, `component`,
//! `connection`, `parameters`), and a parameter value with where it was set.

use std::path::Path;

use super::error::Loc;
use super::xml::Ctx;
use crate::ParameterValue;

pub(super) struct Reader<'a> {
    /// The `.ssd` as errors name it.
    pub(super) file: &'a Path,
    /// The folder the `.ssd` is in.
    pub(super) root: &'a Path,
    /// The archive the root was extracted from.
    pub(super) archive: Option<&'a Path>,
    /// Whether component sources must exist (and are made canonical).
    pub(super) check_sources: bool,
}

/// A parameter value with where it was set.
pub(super) struct Param {
    pub(super) name: String,
    pub(super) value: ParameterValue,
    pub(super) at: Loc,
}

impl Reader<'_> {
    /// The error constructors for this `.ssd`.
    pub(super) fn ctx(&self) -> Ctx<'_> {
        Ctx { file: self.file }
    }
}
