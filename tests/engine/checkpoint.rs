//! Checkpoint/restore and determinism: a job restored from a checkpoint taken
//! at any step continues bit-identically; the same parameters give the same bits.

use crate::common::{run_to_end, same_samples, short_job};
use sweep::engine::{EngineError, Phase, Simulation};

#[test]
fn same_parameters_give_the_same_trajectory() {
    let job = short_job(150, 3);
    let (a, hash_a) = run_to_end(&job);
    let (b, hash_b) = run_to_end(&job);
    assert_eq!(hash_a, hash_b);
    assert!(same_samples(&a, &b));
    // Another seed is another trajectory.
    let (_, hash_c) = run_to_end(&short_job(150, 4));
    assert_ne!(hash_a, hash_c);
}

#[test]
fn restore_at_any_step_continues_bit_identically() {
    let job = short_job(150, 5);
    let (reference, reference_hash) = run_to_end(&job);
    let probe = Simulation::new(&job).unwrap();
    let plan = probe.plan().clone();
    let pre = plan.pre_relax_steps;
    let comp = plan.compression.steps;
    let post = plan.post_relax_steps;
    // Inside each phase, at both phase boundaries, and on the very first step.
    let stops = [
        1,
        pre / 3,
        pre,
        pre + 1,
        pre + comp / 2,
        pre + comp,
        pre + comp + post / 2,
        pre + comp + post - 1,
    ];
    for &stop in &stops {
        let mut first = Simulation::new(&job).unwrap();
        let mut samples = Vec::new();
        while first.state().step < stop {
            first.run(stop - first.state().step, &mut samples).unwrap();
        }
        let bytes = first.checkpoint();
        let mut resumed = Simulation::restore(&job, &bytes).unwrap();
        assert_eq!(resumed.state_hash(), first.state_hash(), "stop {stop}");
        drop(first);
        resumed.run_to_end(&mut samples).unwrap();
        assert_eq!(resumed.state_hash(), reference_hash, "stop {stop}");
        assert!(same_samples(&samples, &reference), "stop {stop}");
    }
}

#[test]
fn checkpoint_of_other_parameters_or_corrupt_bytes_is_refused() {
    let job = short_job(150, 6);
    let mut sim = Simulation::new(&job).unwrap();
    sim.run(50, &mut Vec::new()).unwrap();
    let bytes = sim.checkpoint();
    let mut other = job.clone();
    other.seed = 7;
    assert!(matches!(
        Simulation::restore(&other, &bytes),
        Err(EngineError::Checkpoint(_))
    ));
    assert!(matches!(
        Simulation::restore(&job, &bytes[..bytes.len() / 2]),
        Err(EngineError::Checkpoint(_))
    ));
    assert!(matches!(
        Simulation::restore(&job, b"not a checkpoint at all, just forty-odd bytes"),
        Err(EngineError::Checkpoint(_))
    ));
}

#[test]
fn phases_run_in_order_with_their_step_counts() {
    let job = short_job(150, 8);
    let mut sim = Simulation::new(&job).unwrap();
    let plan = sim.plan().clone();
    let mut samples = Vec::new();
    let mut seen = Vec::new();
    while !sim.is_done() {
        let phase = sim.phase();
        let before = sim.state().step;
        let status = sim.run(u64::MAX, &mut samples).unwrap();
        assert!(status.phase_ended);
        seen.push((phase, sim.state().step - before));
    }
    assert_eq!(
        seen,
        vec![
            (Phase::PreRelax, plan.pre_relax_steps),
            (Phase::Compression, plan.compression.steps),
            (Phase::PostRelax, plan.post_relax_steps),
        ]
    );
    // Every sample point of every phase was taken, each block covering the
    // steps since the previous sample.
    let total: u64 = samples.iter().map(|s| s.block_steps).sum();
    assert_eq!(total, plan.total_steps());
    assert_eq!(
        samples.len(),
        plan.grids.iter().map(|g| g.len()).sum::<usize>()
    );
    let last = samples.last().unwrap();
    assert_eq!(last.phase, Phase::PostRelax);
    assert!((sim.density() - 0.8).abs() < 1e-12);
}
