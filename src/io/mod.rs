//! The run layer: a scene run to a directory of files (run, outputs, checkpoint, rendering).

pub mod checkpoint;
pub mod output;
pub mod run;
pub mod run_dir;
#[cfg(feature = "plot")]
pub mod viz;
