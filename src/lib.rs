//! sweep: a parameter-sweep ensemble orchestrator with an embedded 2D
//! discrete-element engine for the high-speed compaction of nanopowders.
//!
//! Modules: [`engine`] (the physics, no I/O), [`cli`] (the command line).

pub mod analysis;
pub mod cli;
pub mod engine;
pub mod plot;
pub mod provenance;
pub mod report;
pub mod runner;
pub mod slurm;
pub mod snapshot;
pub mod store;
pub mod structure_io;
pub mod sweep;
pub mod uncertainty;

/// The message of a caught panic (`catch_unwind`'s payload).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "(no message)".into())
}
