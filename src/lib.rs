//! sweep: a parameter-sweep ensemble orchestrator with an embedded 2D
//! discrete-element engine for the high-speed compaction of nanopowders.
//!
//! Modules: [`engine`] (the physics, no I/O), [`cli`] (the command line).

pub mod analysis;
pub mod cli;
pub mod engine;
pub mod plot;
pub mod runner;
pub mod store;
pub mod sweep;
