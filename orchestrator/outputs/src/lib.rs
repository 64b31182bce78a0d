//! What a run writes, each as an [`cosim_core::observer::Observer`] fed row by row:
//! [`csv`] (`signals.csv`), [`metrics`] (step and disturbance figures), [`plot`] (SVG),
//! [`bode`] (a controller design's Bode plot, SVG), [`mcap`] (`run.mcap`, on the channels of [`channels`], in the
//! protobuf messages of [`proto`] and the ROS 2 message of [`ros2`]). [`rows`] hands rows to an output's own
//! thread in blocks; [`spill`] keeps per-run values on disk instead of in memory.

pub mod bode;
pub mod channels;
pub mod csv;
pub mod mcap;
pub mod metrics;
pub mod plot;
pub mod proto;
pub mod ros2;
pub mod rows;
pub mod spill;
