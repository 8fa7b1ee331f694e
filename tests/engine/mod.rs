//! The engine through the library: every law, the pair kernel and its
//! backends, the integrator's conservation and ledger, neighbour lists,
//! stresses, the protocol's schedule, initial structures, checkpoints; and
//! the agreement with LAMMPS.

mod backends;
mod checkpoint;
mod conservation;
mod contacts;
mod formation;
mod golden;
mod instability;
mod lammps;
mod laws;
mod ledger;
mod neighbor;
mod reference_laws;
mod schedule;
mod small_cells;
mod stress;
mod structure;
