//! The papers' controllers, one file each, plus the shared pieces.

pub mod limits;
pub mod linear;
pub mod siso;

/// Declares each controller's module (a file of this folder that defines `INFO`) and lists them
/// in [`CONTROLLERS`], so that one name on one line registers a controller.
macro_rules! register {
    ($($name:ident),* $(,)?) => {
        $(pub mod $name;)*

        /// Every exported controller, in packaging order.
        pub static CONTROLLERS: &[&crate::controller::ControllerInfo] = &[$(&$name::INFO),*];
    };
}

// The registry line: adding a controller is its file plus its name here (see the README).
#[rustfmt::skip] // one line, however long it gets
register!(pid, computed_torque, fo_lag, pi, fopi, pd, fopd, waveform, sum);
