//! How a [`Key`] (a GUID or an instantiation token) is matched against a description: apart
//! from [`crate::model`], which declares it, because computing a key renders a description.

use crate::model::{FmiVersion, Key, ModelInfo};

impl Key<'_> {
    /// The key of `info`'s description for this version with the start values `starts`.
    pub fn of(&self, info: &ModelInfo, starts: &[f64]) -> String {
        match self.fmi {
            FmiVersion::Fmi2 => crate::description::guid_for(info, starts),
            FmiVersion::Fmi3 => crate::fmi3::description::token_for(info, starts),
        }
    }

    /// The key of `info`'s description with its declared start values (cached).
    pub fn default_of<'i>(&self, info: &'i ModelInfo) -> &'i str {
        match self.fmi {
            FmiVersion::Fmi2 => crate::description::default_guid(info),
            FmiVersion::Fmi3 => crate::fmi3::description::default_token(info),
        }
    }

    /// Whether the master asks for `info` with `starts`; `overridden` says whether `starts`
    /// differ from the declared ones (then the key is computed, else the cached one is used).
    pub fn matches(&self, info: &ModelInfo, starts: &[f64], overridden: bool) -> bool {
        if overridden {
            self.of(info, starts) == self.value
        } else {
            self.default_of(info) == self.value
        }
    }
}
