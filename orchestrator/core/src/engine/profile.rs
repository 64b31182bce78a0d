//! Profiling a run: where the time of each component's steps and of the recording went.

#[derive(Debug)]
pub(crate) struct Profiling {
    /// Per unit, in stepping order.
    pub(crate) do_step: Vec<StepTime>,
    pub(crate) recording: std::time::Duration,
    pub(crate) clock_overhead: std::time::Duration,
}

/// What timing nothing measures (the least of 1000 tries): each timed call includes about this.
pub(crate) fn clock_overhead() -> std::time::Duration {
    (0..1000)
        .map(|_| std::time::Instant::now().elapsed())
        .min()
        .unwrap_or_default()
}

/// Where a profiled run's time went ([`Engine::set_profiling`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Profile {
    /// Each FMU's `fmi2DoStep` calls, by name in stepping order.
    #[serde(serialize_with = "by_name")]
    pub do_step: Vec<(String, StepTime)>,
    /// Their sum: no master can step faster than this.
    #[serde(serialize_with = "as_secs", rename = "do_step_total_s")]
    pub do_step_total: std::time::Duration,
    /// Handing the rows to the observers (CSV, metrics, plot, telemetry, progress, pacing).
    #[serde(serialize_with = "as_secs", rename = "recording_s")]
    pub recording: std::time::Duration,
    /// What timing an empty interval measures: each timed `fmi2DoStep` call includes about
    /// this much of the clock's own cost (subtract `calls ×` it for cheap FMUs).
    #[serde(serialize_with = "as_secs", rename = "clock_overhead_s")]
    pub clock_overhead: std::time::Duration,
}

/// `[{"name", "total_s", "calls"}, …]`, in stepping order.
fn by_name<S: serde::Serializer>(v: &[(String, StepTime)], s: S) -> Result<S::Ok, S::Error> {
    #[derive(serde::Serialize)]
    struct Entry<'a> {
        name: &'a str,
        #[serde(flatten)]
        time: &'a StepTime,
    }
    s.collect_seq(v.iter().map(|(name, time)| Entry { name, time }))
}

/// The wall time spent in one component's `fmi2DoStep` calls.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTime {
    #[serde(serialize_with = "as_secs", rename = "total_s")]
    pub total: std::time::Duration,
    pub calls: u64,
}

fn as_secs<S: serde::Serializer>(d: &std::time::Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}
