//! The run layer: a scene run to a directory of files (run, outputs, checkpoint, rendering), and studies of many runs.

pub mod checkpoint;
pub mod output;
pub mod run;
pub mod run_dir;
pub mod study;
#[cfg(feature = "plot")]
pub mod viz;
