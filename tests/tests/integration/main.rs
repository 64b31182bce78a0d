//! The integration tests of this crate, in one test binary (one link instead of 7): one
//! module per concern.

mod architecture;
mod e2e_crane_pi;
mod failure_containment;
mod paper_scenarios;
mod scenario_digests;
mod session;
mod systems;
mod test_rules;
mod unified_features;
