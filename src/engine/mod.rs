//! The embedded 2D discrete-element engine of MODEL.md §1–4.
//!
//! Architecture invariant: nothing here does I/O, SQL, threads or argument
//! parsing. A job is a [`Simulation`]: parameters in, samples out, state to
//! bytes and back. Reduced units inside (d, m, T, E); SI at the boundary
//! ([`units::Units`], [`observe::Sample`]).

pub mod contact;
pub mod dashpots;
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
/// - 5: the compression runs in uniform steps (`protocol.compression_steps`,
///   default `uniform`): the whole number of steps nearest to the exact
///   count, each of the same strain, so the last step runs at the full rate
///   instead of a fraction of it. The shortened last step of version 4
///   (`"shortened"`, still reachable from a spec) held only that fraction
///   of the compression's viscous stress in the pressure at the target
///   density, so the relaxation drop of viscous scenes followed the
///   fraction, not the physics (issue 32: 0.24 % instead of 3.4 % at 1 Pa s
///   and dt = 0.01 T). Every trajectory changes from the first compression
///   step (ε' within 1/(2n) of ε).
pub const MODEL_VERSION: u32 = 5;

/// ", particle(s) [..]" naming the particles of an instability, or nothing.
fn particles_text(particles: &[usize]) -> String {
    if particles.is_empty() {
        String::new()
    } else {
        format!(", particle(s) {particles:?}")
    }
}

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
    /// A non-finite value, an overlap beyond the limit, a runaway kinetic
    /// energy or energy books that do not close.
    #[error(
        "instability at step {step} ({phase}): {quantity} = {value:e} (limit {limit:e}){}",
        particles_text(particles)
    )]
    Instability {
        step: u64,
        phase: Phase,
        quantity: &'static str,
        value: f64,
        limit: f64,
        particles: Vec<usize>,
    },
}
