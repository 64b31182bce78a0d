//! The bodies of the six FMU-state functions, shared by the FMI 2 (`fmi2GetFMUstate` …) and
//! FMI 3 (`fmi3GetFMUState` …) C layers: the handles, the byte format and its checks are the
//! same, the serialized bytes carrying the instance's GUID or token so that neither version's
//! state can be restored into the other's instance. Each runs inside the version's guard
//! (legal-call table, panic containment); the pointers are the master's.

use std::ffi::c_void;

use crate::fmi2::FMI2_OK;
use crate::instance::{Instance, Outcome, fail};
use crate::pointers::{slice, slice_mut};
use crate::snapshot::Snapshot;

/// Get FMU state: a new snapshot, or an update of `*state` if it is one of ours.
///
/// # Safety
/// `state` is NULL or points to a writable handle.
pub(crate) unsafe fn get(inst: &mut Instance, state: *mut *mut c_void) -> Outcome {
    if state.is_null() {
        return fail("FMUState is NULL");
    }
    let snap = inst.snapshot();
    // SAFETY: non-null, per the contract a readable handle.
    let existing = unsafe { *state }.cast::<Snapshot>();
    if !existing.is_null()
        && let Some(slot) = inst.owned_snapshot(existing)
    {
        *slot = snap;
        return Ok(FMI2_OK);
    }
    // SAFETY: as above, writable.
    unsafe { *state = inst.keep_snapshot(snap).cast() };
    Ok(FMI2_OK)
}

/// Set FMU state.
pub(crate) fn set(inst: &mut Instance, state: *mut c_void) -> Outcome {
    let Some(snap) = inst.owned_snapshot(state.cast()).map(|s| s.clone()) else {
        return fail("FMUState is NULL or was not created by this instance");
    };
    inst.restore(&snap)
}

/// Free FMU state: sets `*state` to NULL.
///
/// # Safety
/// `state` is NULL or points to a writable handle.
pub(crate) unsafe fn free(inst: &mut Instance, state: *mut *mut c_void) -> Outcome {
    if state.is_null() {
        return fail("FMUState is NULL");
    }
    // SAFETY: non-null, per the contract a readable and writable handle.
    unsafe {
        if (*state).is_null() {
            return Ok(FMI2_OK);
        }
        if !inst.drop_snapshot((*state).cast()) {
            return fail("FMUState was not created by this instance");
        }
        *state = std::ptr::null_mut();
    }
    Ok(FMI2_OK)
}

/// The serialized size of a state.
///
/// # Safety
/// `size` is NULL or writable.
pub(crate) unsafe fn size(inst: &mut Instance, state: *mut c_void, size: *mut usize) -> Outcome {
    if size.is_null() {
        return fail("size is NULL");
    }
    let guid = inst.guid().to_string();
    let Some(snap) = inst.owned_snapshot(state.cast()) else {
        return fail("FMUState is NULL or was not created by this instance");
    };
    // SAFETY: non-null and writable per the contract.
    unsafe { *size = snap.to_bytes(&guid).len() };
    Ok(FMI2_OK)
}

/// Serializes a state: `size` must be exactly what the size function reported.
///
/// # Safety
/// `bytes` is NULL or holds `size` writable bytes.
pub(crate) unsafe fn serialize(
    inst: &mut Instance,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Outcome {
    let guid = inst.guid().to_string();
    let Some(snap) = inst.owned_snapshot(state.cast()) else {
        return fail("FMUState is NULL or was not created by this instance");
    };
    let data = snap.to_bytes(&guid);
    if size != data.len() {
        return fail(format!(
            "size = {size}, but the state needs {} bytes",
            data.len()
        ));
    }
    // SAFETY: per the contract.
    let out = unsafe { slice_mut(bytes, size, "serializedState") }?;
    out.copy_from_slice(&data);
    Ok(FMI2_OK)
}

/// Deserializes a state: rejects foreign, corrupt and truncated bytes.
///
/// # Safety
/// `bytes` is NULL or holds `size` bytes; `state` is NULL or writable.
pub(crate) unsafe fn deserialize(
    inst: &mut Instance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Outcome {
    if state.is_null() {
        return fail("FMUState is NULL");
    }
    // SAFETY: per the contract.
    let data = unsafe { slice(bytes, size, "serializedState") }?;
    let snap = match Snapshot::from_bytes(data, inst.guid()) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    if snap.values.len() != inst.info.variables.len() {
        return fail("the serialized state has the wrong number of values");
    }
    // SAFETY: non-null and writable per the contract.
    unsafe { *state = inst.keep_snapshot(snap).cast() };
    Ok(FMI2_OK)
}
