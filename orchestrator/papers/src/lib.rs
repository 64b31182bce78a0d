//! The four papers in one home. [`design`] checks each paper's printed design results (tuning,
//! margins, approximations) with control-math's methods; [`reproduce`] reruns its experiments
//! as co-simulations beside the linear model, claim by claim, and draws its figures.

pub mod design;
pub mod reproduce;
