//! The commands of one job or one file, through the real binary: `sweep
//! simulate`, the spec's error messages, initial structures written and read
//! back, `sweep snapshot`'s exports and pictures.

mod import;
mod picture;
mod simulate;
mod snapshot;
mod spec_errors;
