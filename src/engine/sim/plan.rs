//! The phase plan of a job: step counts of pre-relaxation, compression and
//! post-relaxation, and the sample points of each (used by the simulation,
//! the campaign planner and the runner).

use crate::engine::contact::Coefficients;
use crate::engine::schedule::{self, CompressionSchedule, Phase};
use crate::engine::valid::ValidParams;
use crate::engine::EngineError;

/// Step counts and sampling grids of the three phases.
#[derive(Clone, Debug, PartialEq)]
pub struct PhasePlan {
    pub pre_relax_steps: u64,
    pub compression: CompressionSchedule,
    pub post_relax_steps: u64,
    /// Sample points (phase steps) of pre-relaxation, compression, post-relaxation.
    pub grids: [Vec<u64>; 3],
}

impl PhasePlan {
    /// The plan of a job of validated parameters starting from a cell of side
    /// `initial_side`; refuses a cell too small for the neighbour search.
    pub fn new(params: &ValidParams, initial_side: f64) -> Result<Self, EngineError> {
        let n = params.particles;
        let coefficients = Coefficients::new(&params.model);
        let p = &params.protocol;
        let dt_ns = params.dt_ns();
        let list_range = coefficients.cutoff + p.skin_d;
        let final_side = schedule::side_for_density(n, p.target_density);
        if final_side >= initial_side {
            return Err(EngineError::Structure(format!(
                "target density {} is not above the structure's density {}",
                p.target_density,
                schedule::density_of(n, initial_side)
            )));
        }
        if final_side <= 2.0 * list_range {
            return Err(EngineError::Structure(format!(
                "cell side {final_side:.3} d at the target density is not above twice the neighbour range ({list_range:.3} d): use more particles or a smaller skin"
            )));
        }
        let compression = CompressionSchedule::new(
            initial_side,
            final_side,
            params.strain_per_step,
            p.compression_steps,
        );
        let pre = schedule::steps_for(p.pre_relax_ns, dt_ns);
        let post = schedule::steps_for(p.post_relax_ns, dt_ns);
        let s = &p.sampling;
        let grids = [
            schedule::linear_grid(
                pre,
                schedule::steps_for(s.pre_relax_interval_ns, dt_ns).max(1),
            ),
            schedule::density_grid(&compression, n, s.density_step),
            schedule::log_grid(post, s.post_relax_first_ns / dt_ns, s.post_relax_per_decade),
        ];
        Ok(PhasePlan {
            pre_relax_steps: pre,
            compression,
            post_relax_steps: post,
            grids,
        })
    }

    /// The plan of a job grown at the protocol's initial density.
    pub fn of(params: &ValidParams) -> Result<Self, EngineError> {
        let side = schedule::side_for_density(params.particles, params.protocol.initial_density);
        Self::new(params, side)
    }

    pub fn steps(&self, phase: Phase) -> u64 {
        match phase {
            Phase::PreRelax => self.pre_relax_steps,
            Phase::Compression => self.compression.steps,
            Phase::PostRelax => self.post_relax_steps,
            Phase::Done => 0,
        }
    }

    pub fn grid(&self, phase: Phase) -> &[u64] {
        match phase {
            Phase::PreRelax => &self.grids[0],
            Phase::Compression => &self.grids[1],
            Phase::PostRelax => &self.grids[2],
            Phase::Done => &[],
        }
    }

    pub fn total_steps(&self) -> u64 {
        self.pre_relax_steps + self.compression.steps + self.post_relax_steps
    }
}
