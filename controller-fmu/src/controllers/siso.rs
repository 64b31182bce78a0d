//! The variable table every SISO controller shares: inputs `r`, `y` and output `u` first, then
//! the law's own parameters, then the output-limit variables of [`crate::controllers::limits`].
//!
//! One assembly function instead of a hand-written table per controller, so the signals and the
//! limit variables cannot drift apart between the FMUs (same names, same causality, the value
//! references the run-time code reads them at).

use crate::controllers::limits::{self, LimitSpec};
use crate::variables::Variable;

/// Value reference of the reference input `r`.
pub const R: usize = 0;
/// Value reference of the measurement input `y`.
pub const Y: usize = 1;
/// Value reference of the output `u`.
pub const U: usize = 2;
/// Value reference of the first of the law's own parameters.
pub const FIRST_PARAMETER: usize = 3;

/// Units and descriptions of `r`, `y` and `u`: the only part of the signals that differs between
/// the controllers.
#[derive(Debug, Clone, Copy)]
pub struct Signals {
    /// Unit of `r` and `y` (the plant's measured quantity).
    pub unit_in: &'static str,
    /// Description of `r`.
    pub r: &'static str,
    /// Description of `y`.
    pub y: &'static str,
    /// Unit of `u` (the actuator's command).
    pub unit_out: &'static str,
    /// Description of `u`: the law.
    pub u: &'static str,
}

/// Value reference of `limit` in a table made by [`table`]: the limit variables come last.
/// Controllers take their `LIMIT` from here rather than counting, so adding a parameter cannot
/// leave the run-time code reading the wrong variables.
pub const fn first_limit(table: &[Variable]) -> usize {
    table.len() - 3
}

/// The full table `[r, y, u, params.., limit, u_min, u_max]`; `T` must be `P + 6`.
///
/// Evaluated at compile time for the `static` tables, so a parameter whose value reference is not
/// its position, or a table length that does not add up, is a build error rather than a lookup
/// that goes wrong at run time.
pub const fn table<const P: usize, const T: usize>(
    signals: Signals,
    mut params: [Variable; P],
    limit: LimitSpec,
) -> [Variable; T] {
    // `const` code cannot drop a `Variable` (its text fields may own heap memory at run time),
    // so values are moved with `replace` and the emptied arrays are forgotten, not dropped.
    use std::mem::{forget, replace};
    const EMPTY: Variable = Variable::output("", 0, "", "");
    assert!(T == FIRST_PARAMETER + P + 3, "table length must be P + 6");
    let first_limit = FIRST_PARAMETER + P;
    let mut head = [
        Variable::input("r", R as u32, signals.unit_in, signals.r),
        Variable::input("y", Y as u32, signals.unit_in, signals.y),
        Variable::output("u", U as u32, signals.unit_out, signals.u),
    ];
    let mut tail = limits::variables(first_limit, limit);
    let mut out = [EMPTY; T];
    let mut i = 0;
    while i < T {
        let next = if i < FIRST_PARAMETER {
            replace(&mut head[i], EMPTY)
        } else if i < first_limit {
            replace(&mut params[i - FIRST_PARAMETER], EMPTY)
        } else {
            replace(&mut tail[i - first_limit], EMPTY)
        };
        forget(replace(&mut out[i], next));
        assert!(
            out[i].vr as usize == i,
            "value reference must equal the position"
        );
        i += 1;
    }
    forget(head);
    forget(params);
    forget(tail);
    out
}
