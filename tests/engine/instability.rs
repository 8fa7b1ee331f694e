//! Instability is caught, never propagated: a typed error naming the step, the
//! particle(s) and the quantity, and no non-finite sample before it.

use crate::common::short_job;
use sweep::engine::{EngineError, Simulation};

#[test]
fn oversized_time_step_gives_the_typed_error() {
    // The stiffest mode is the bonded tangential spring with rotation, k_t =
    // c_m a_b ≈ 0.09 E d, effective mass m/7: Verlet is stable below
    // dt ≈ 2/√(7 k_t) ≈ 2.5 T. At dt = 1 T this small job still runs (it is
    // the accuracy, not the stability, that suffers); dt = 4 T must blow up.
    let mut job = short_job(150, 1);
    job.protocol.dt_factor = 4.0;
    job.protocol.pre_relax_ns = 0.0;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    let err = sim.run_to_end(&mut samples).unwrap_err();
    match &err {
        EngineError::Instability {
            step,
            quantity,
            particles,
            ..
        } => {
            assert!(*step > 0);
            assert!(!particles.is_empty(), "{err}");
            assert!(particles.iter().all(|&p| p < 150));
            assert!(!quantity.is_empty());
        }
        other => panic!("expected an instability, got {other}"),
    }
    let text = err.to_string();
    assert!(text.contains("step") && text.contains("particle"), "{text}");
    for s in &samples {
        assert!(s.pressure_mpa.is_finite() && s.kinetic_energy_zj.is_finite());
    }
}

#[test]
fn overlap_limit_is_enforced() {
    // A limit below the overlaps of the compression: stops with the overlap named.
    let mut job = short_job(150, 2);
    job.protocol.limits.max_overlap_d = 0.002;
    let mut sim = Simulation::new(&job).unwrap();
    let err = sim.run_to_end(&mut Vec::new()).unwrap_err();
    match err {
        EngineError::Instability {
            quantity,
            value,
            particles,
            ..
        } => {
            assert!(quantity.contains("overlap"));
            assert!(value > 0.002);
            assert_eq!(particles.len(), 2);
        }
        other => panic!("expected an instability, got {other}"),
    }
}

#[test]
fn default_time_step_is_stable_at_the_fastest_rate_and_highest_density() {
    // ε = 1e−4 per step (10 × v1) to 0.95: stable at dt = 0.04 T, overlaps
    // well inside the limit. (At 1e−3 per step the affine squeeze outruns
    // any rearrangement and overlaps reach the 0.25 d limit: that is the
    // model's physics at an absurd rate, and the limit catches it.)
    let mut job = short_job(150, 3);
    job.protocol.target_density = 0.95;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).unwrap();
    let deepest = samples.iter().map(|s| s.max_overlap).fold(0.0, f64::max);
    assert!(deepest > 0.01 && deepest < 0.2, "largest overlap {deepest}");
    assert!(samples.iter().all(|s| s.pressure_mpa.is_finite()));
}
