//! Name lookups in a compiled model that cannot panic.
//!
//! `MjModel::name_to_id` panics on names containing NUL; names come from users (scenario files),
//! so they are screened here first.

use mujoco_rs::prelude::MjModel;
use mujoco_rs::prelude::MjtObjBase as mjtObj;

/// Id of the object of `kind` called `name`, if there is one.
pub(crate) fn id(model: &MjModel, kind: mjtObj, name: &str) -> Option<usize> {
    if name.is_empty() || name.contains('\0') {
        return None;
    }
    model.name_to_id(kind, name)
}

/// All names of objects of `kind`, for error messages.
pub(crate) fn all(model: &MjModel, kind: mjtObj) -> Vec<String> {
    let count = match kind {
        mjtObj::mjOBJ_BODY => model.ffi().nbody,
        mjtObj::mjOBJ_JOINT => model.ffi().njnt,
        mjtObj::mjOBJ_ACTUATOR => model.ffi().nu,
        mjtObj::mjOBJ_SENSOR => model.ffi().nsensor,
        _ => 0,
    };
    (0..count.max(0) as usize)
        .filter_map(|i| model.id_to_name(kind, i))
        .filter(|n| !n.is_empty())
        .map(str::to_owned)
        .collect()
}
