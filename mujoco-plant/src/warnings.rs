//! MuJoCo's default log handler appends every warning to `MUJOCO_LOG.TXT` in the process's
//! working directory (besides printing it). A plant reports every warning anyway, as a
//! [`PlantError::Simulation`](crate::PlantError::Simulation) naming it, read from MuJoCo's
//! warning counters; inside someone else's process (a plant FMU in a simulator) a file in the
//! host's working directory is litter.

use std::sync::Once;

use mujoco_rs::wrappers::mj_logging::{log_config, set_log_config};

/// Stops MuJoCo's default log handler from writing `MUJOCO_LOG.TXT`, unless the process has
/// configured it otherwise already (the MuJoCo library may be shared with the host, whose own
/// choice is then left alone). Messages still go to the console, and warnings still count in
/// `mjData.warning`, which is how a plant detects them. Idempotent.
pub fn keep_mujoco_log_out_of_the_working_directory() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let config = log_config();
        if config.logto_file() && config.logfile() == "MUJOCO_LOG.TXT" {
            // SAFETY: runs once, before this process's plants are built or stepped (callers
            // call it before building a plant), under `Once`.
            unsafe { set_log_config(config.with_logto_file(false)) };
        }
    });
}
