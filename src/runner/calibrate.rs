//! Cost model of a campaign: a quick calibration run measures the engine's
//! speed for the campaign's model at low and high density on this machine.

use std::time::Instant;

use crate::engine::lanes::Backend;
use crate::engine::sim::CHUNK_PARTICLE_STEPS;
use crate::engine::{JobParams, Phase, Simulation};

/// Measured speed, ns per particle-step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// At the initial density (pre-relaxation).
    pub low_density_ns: f64,
    /// At the target density (post-relaxation), after a fast compression.
    pub high_density_ns: f64,
    /// The kernel's lanes it was measured on.
    pub backend: Backend,
}

impl Calibration {
    /// Estimated wall seconds of one job (one worker).
    /// Seconds of the job's preliminary relaxation (its shared prefix).
    pub fn prefix_seconds(&self, params: &JobParams, plan: &crate::engine::PhasePlan) -> f64 {
        1e-9 * params.particles as f64 * plan.pre_relax_steps as f64 * self.low_density_ns
    }

    pub fn job_seconds(&self, params: &JobParams, plan: &crate::engine::PhasePlan) -> f64 {
        let n = params.particles as f64;
        let mid = 0.5 * (self.low_density_ns + self.high_density_ns);
        1e-9 * n
            * (plan.pre_relax_steps as f64 * self.low_density_ns
                + plan.compression.steps as f64 * mid
                + plan.post_relax_steps as f64 * self.high_density_ns)
    }
}

fn time_steps(sim: &mut Simulation, steps: u64) -> Option<f64> {
    let mut samples = Vec::new();
    let t = Instant::now();
    let mut done = 0;
    while done < steps && !sim.is_done() {
        done += sim.run(steps - done, &mut samples).ok()?.steps;
    }
    let per = t.elapsed().as_secs_f64() * 1e9 / (done.max(1) as f64 * sim.state().x.len() as f64);
    Some(per)
}

/// Calibrate with the model and N of `params` (about 1–2 s at N = 1000).
pub fn calibrate(params: &JobParams) -> Result<Calibration, String> {
    let steps = (CHUNK_PARTICLE_STEPS / params.particles.max(1) as u64).clamp(200, 20_000);
    let mut low = params.clone();
    low.protocol.pre_relax_ns = 1e6;
    low.protocol.sampling.pre_relax_interval_ns = 1e4;
    let mut sim = Simulation::new(&low).map_err(|e| e.to_string())?;
    time_steps(&mut sim, steps / 4).ok_or("calibration run failed")?;
    let low_density_ns = time_steps(&mut sim, steps).ok_or("calibration run failed")?;

    let mut high = params.clone();
    high.protocol.pre_relax_ns = 0.0;
    high.protocol.post_relax_ns = 1e6;
    high.strain_per_step = 2e-4;
    let high_density_ns = Simulation::new(&high)
        .ok()
        .and_then(|mut sim| {
            let mut samples = Vec::new();
            while sim.phase() == Phase::Compression {
                sim.run(u64::MAX, &mut samples).ok()?;
            }
            time_steps(&mut sim, steps / 4)?;
            time_steps(&mut sim, steps)
        })
        .unwrap_or(low_density_ns);
    Ok(Calibration {
        low_density_ns,
        high_density_ns,
        backend: sim.backend(),
    })
}
