//! The checkpoint format: a job's whole state as bytes and back.
//!
//! Layout: the magic and format version (8 bytes), the BLAKE3 hash of the
//! job's parameters (32 bytes), then the bincode of the [`State`] and, from
//! format 4 on, of the [`Ledger`]. Format 3 (before the ledger) still
//! restores: its ledger then counts from the step of the checkpoint.

use super::{Simulation, State};
use crate::engine::ledger::Ledger;
use crate::engine::schedule::Phase;
use crate::engine::valid::{IntoValid, ValidParams};
use crate::engine::EngineError;

/// Magic bytes and format version at the start of a checkpoint.
const MAGIC: &[u8; 8] = b"SWEEPCK4";
/// The format before the energy ledger: the state only.
const MAGIC_WITHOUT_LEDGER: &[u8; 8] = b"SWEEPCK3";
/// Where the parameters' hash starts and ends, and the body starts.
const HASH_AT: usize = 8;
const BODY_AT: usize = HASH_AT + 32;

impl Simulation {
    /// The whole state as bytes: magic, the hash of the parameters, the
    /// state, the ledger.
    pub fn checkpoint(&self) -> Vec<u8> {
        self.encode(self.params.checkpoint_guard())
    }

    /// The state at the end of the job's shared prefix (its structure and
    /// preliminary relaxation), as bytes that any job of the same prefix
    /// restores ([`Simulation::restore_prefix`]): the checkpoint format with
    /// the prefix's guard. None anywhere else.
    pub fn prefix_checkpoint(&self) -> Option<Vec<u8>> {
        let prefix = self.params.prefix()?;
        self.at_prefix_end().then(|| self.encode(&prefix.guard))
    }

    /// Whether the job stands exactly at the end of its shared prefix: the
    /// last step of the preliminary relaxation is done, and nothing after it.
    pub fn at_prefix_end(&self) -> bool {
        self.params.prefix().is_some()
            && self.state.step == self.plan.pre_relax_steps
            && self.state.phase != Phase::PreRelax
    }

    /// Start a job from the stored end of its shared prefix, made by any job
    /// whose prefix has the same id: the state and the ledger are those that
    /// this job would reach itself, bit for bit, so the rest of its trajectory
    /// is too.
    pub fn restore_prefix<'a>(
        params: impl IntoValid<'a>,
        bytes: &[u8],
    ) -> Result<Self, EngineError> {
        let params = params.into_valid()?;
        let Some(prefix) = params.prefix() else {
            return Err(EngineError::Checkpoint(
                "these parameters have no preliminary relaxation to share".into(),
            ));
        };
        let sim = Self::decode(&params, bytes, &prefix.guard, "prefix")?;
        if !sim.at_prefix_end() {
            return Err(EngineError::Checkpoint(format!(
                "the prefix's state is at step {} ({}), not at the end of the preliminary relaxation (step {})",
                sim.state.step,
                sim.state.phase.name(),
                sim.plan.pre_relax_steps
            )));
        }
        Ok(sim)
    }

    fn encode(&self, guard: &blake3::Hash) -> Vec<u8> {
        let mut out = Vec::with_capacity(64 + 200 * self.state.x.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(guard.as_bytes());
        let config = bincode::config::standard();
        let body = bincode::serde::encode_to_vec(&self.state, config).expect("state serialises");
        out.extend_from_slice(&body);
        let ledger =
            bincode::serde::encode_to_vec(&self.ledger, config).expect("ledger serialises");
        out.extend_from_slice(&ledger);
        out
    }

    /// Continue a job from a checkpoint made with the same parameters (a
    /// [`ValidParams`](crate::engine::ValidParams), or a `&JobParams`
    /// validated here).
    pub fn restore<'a>(params: impl IntoValid<'a>, bytes: &[u8]) -> Result<Self, EngineError> {
        let params = params.into_valid()?;
        Self::decode(&params, bytes, params.checkpoint_guard(), "checkpoint")
    }

    /// The state and ledger of `bytes`, which must carry `guard` (`what`
    /// names them in the errors).
    fn decode(
        params: &ValidParams,
        bytes: &[u8],
        guard: &blake3::Hash,
        what: &str,
    ) -> Result<Self, EngineError> {
        let bad = |why: &str| EngineError::Checkpoint(why.to_string());
        let corrupt = |e: bincode::error::DecodeError| {
            EngineError::Checkpoint(format!("corrupt checkpoint: {e}"))
        };
        if bytes.len() < BODY_AT {
            return Err(bad("not a sweep checkpoint (too short)"));
        }
        let with_ledger = match &bytes[..HASH_AT] {
            m if m == MAGIC => true,
            m if m == MAGIC_WITHOUT_LEDGER => false,
            _ => return Err(bad("not a sweep checkpoint (bad magic)")),
        };
        if bytes[HASH_AT..BODY_AT] != *guard.as_bytes() {
            return Err(bad(&format!("{what} belongs to other parameters")));
        }
        let config = bincode::config::standard();
        let (state, used): (State, usize) =
            bincode::serde::decode_from_slice(&bytes[BODY_AT..], config).map_err(corrupt)?;
        let mut end = BODY_AT + used;
        let ledger = if with_ledger {
            let (ledger, used): (Ledger, usize) =
                bincode::serde::decode_from_slice(&bytes[end..], config).map_err(corrupt)?;
            end += used;
            Some(ledger)
        } else {
            None
        };
        if end != bytes.len() {
            return Err(bad("corrupt checkpoint: trailing bytes"));
        }
        let n = params.particles;
        let lengths = [
            &state.x,
            &state.y,
            &state.vx,
            &state.vy,
            &state.angle,
            &state.omega,
            &state.fx,
            &state.fy,
            &state.torque,
            &state.build_x,
            &state.build_y,
        ];
        if lengths.iter().any(|v| v.len() != n) {
            return Err(bad(
                "corrupt checkpoint: arrays do not match the particle count",
            ));
        }
        let mut sim = Self::assemble(params, state)?;
        sim.ledger = match ledger {
            Some(ledger) => ledger,
            None => {
                // The contact stress of the last step is the virial over L².
                let st = &sim.state;
                let trace = (st.last.stress[0] + st.last.stress[3]) * st.side * st.side;
                Ledger::starting(st.step, sim.held(), trace)
            }
        };
        Ok(sim)
    }

    /// BLAKE3 hash of the serialised state: equal hashes, identical
    /// trajectories. (The ledger, an account of the trajectory, is not in it.)
    pub fn state_hash(&self) -> String {
        let body = bincode::serde::encode_to_vec(&self.state, bincode::config::standard())
            .expect("state serialises");
        blake3::hash(&body).to_hex().to_string()
    }
}
