//! The integration tests: one test binary, a module per subsystem, as
//! ripgrep's `tests/tests.rs` (Cargo.toml: `autotests = false` and this one
//! `[[test]]`). A file of its own under `tests/` would be a binary of its
//! own, linking the library, bundled SQLite, plotters and nalgebra again
//! with thin LTO; one binary links them once.
//!
//! The tests run as threads of one process: none may change what the
//! others see of it (the environment, the working directory, signal
//! handlers, the preferred kernel backend, rayon's global pool);
//! `house::the_tests_leave_the_state_of_their_process_alone` checks it.
//!
//! - `engine`: the physics and the kernel through the library (laws against
//!   closed forms and the scalar reference, backends, golden hashes,
//!   conservation, the ledger, checkpoints) and against LAMMPS.
//! - `campaign`: campaigns through the real binary on real databases (plan,
//!   run, interruptions and resume, failures, variants, the trail) and on a
//!   real Slurm cluster.
//! - `cli`: the single-job commands (`simulate`, `structure` and imports,
//!   `snapshot` and its pictures) and the spec's error messages.
//! - `analysis`: the fits, `sweep plot`'s figures and `sweep report`'s page.
//! - `house`: ARCHITECTURE.md's rules, checked on the sources and the docs.

mod common;

mod analysis;
mod campaign;
mod cli;
mod engine;
mod house;
