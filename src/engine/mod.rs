//! The embedded 2D discrete-element engine of MODEL.md §1–4.
//!
//! Architecture invariant: nothing here does I/O, SQL, threads or argument
//! parsing. A job is a [`Simulation`]: parameters in, samples out, state to
//! bytes and back. Reduced units inside (d, m, T, E); SI at the boundary
//! ([`units::Units`], [`observe::Sample`]).

pub mod contact;
pub mod forces;
pub mod init;
mod integrate;
pub mod lanes;
pub mod ledger;
pub mod neighbor;
pub mod observe;
pub mod params;
pub mod schedule;
pub mod sim;
pub mod units;
pub mod valid;

pub use observe::Sample;
pub use params::{JobParams, ModelParams, ParamError, Protocol};
pub use schedule::Phase;
pub use sim::{PairForce, PhasePlan, RunStatus, Simulation, State, Structure};
pub use valid::{IntoValid, Prefix, ValidParams};

/// Version of the engine's results: bump it whenever a change makes the same
/// parameters give different trajectories, so that stored jobs are not mixed up.
///
/// - 1: the first engine.
/// - 2: the eight-lane kernel (issue 5). Pair forces are summed into the
///   particles in list order, contacts and near misses first, then the far
///   pairs (attraction only); the virial in eight lanes; torques of a pair
///   summed before they are added; the Coulomb cut-back ξ = μ f_e/(c_m a)
///   in closed form, 2μK_H/c_m · h(1 + c_H h), and the bond's neck stress
///   compared with σ_b multiplied through by π a_e³ (no divisions). Same
///   laws, different rounding in the last bits.
/// - 3: fused multiply-adds in the pair kernel (one rounding for each
///   `a b + c`: separations, r², the approach and slip rates, the history
///   update, the force components, the virial). Same laws, rounding.
/// - 4: the trajectory ends its compression with a block of the last step
///   alone (the state at the target density, from which the relaxation is
///   measured); samples count the contacts sliding at the Coulomb limit; the
///   bond formation rule (`bonds.formation`, default `contact` as before).
///   Same forces and states, one more sample per job: against version 3,
///   every sample of a job is bit-identical but the last block of the
///   compression, which is split in two (measured on `sweep simulate
///   --strain-per-step 1e-4 --particles 100`, 350 samples).
pub const MODEL_VERSION: u32 = 4;

/// Why a job stopped.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("invalid parameter: {0}")]
    Params(#[from] ParamError),
    #[error(transparent)]
    Growth(#[from] init::GrowthError),
    #[error("invalid structure: {0}")]
    Structure(String),
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A non-finite value, an overlap beyond the limit or a runaway kinetic energy.
    #[error("instability at step {step} ({phase}): {quantity} = {value:e} (limit {limit:e}), particle(s) {particles:?}")]
    Instability {
        step: u64,
        phase: Phase,
        quantity: &'static str,
        value: f64,
        limit: f64,
        particles: Vec<usize>,
    },
}
