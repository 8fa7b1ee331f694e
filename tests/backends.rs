//! The pair kernel's backends (portable lanes, AVX-512 where the CPU has it)
//! give the same bits: every force of a dense packing, and whole trajectories
//! with every law on, with compression, bonds breaking and list rebuilds.
//! On a CPU without AVX-512 only the portable backend runs and these tests
//! check it against itself (still exercising both code paths' entry points).

mod common;

use common::{same_samples, short_job};
use sweep::engine::lanes::Backend;
use sweep::engine::params::Laws;
use sweep::engine::{Sample, Simulation};

fn run_on(backend: Backend, job: &sweep::engine::JobParams) -> (Vec<Sample>, String, u64) {
    let mut sim = Simulation::new(job).expect("job starts");
    sim.set_backend(backend);
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).expect("job runs");
    (samples, sim.state_hash(), sim.state().rebuilds)
}

#[test]
fn whole_trajectories_are_bit_identical_on_every_backend() {
    let backends = Backend::available();
    eprintln!("backends: {backends:?}");
    for (seed, laws) in [
        (1, Laws::default()),
        (2, {
            let mut l = Laws::default();
            l.hamaker.enabled = false;
            l.viscous.enabled = false;
            l.bonds.enabled = false;
            l
        }),
    ] {
        let mut job = short_job(150, seed);
        job.model.laws = laws;
        let (want_samples, want_hash, rebuilds) = run_on(Backend::Portable, &job);
        assert!(rebuilds > 3, "the job rebuilds its list ({rebuilds})");
        assert!(want_samples.len() > 30);
        for &b in &backends {
            let (samples, hash, _) = run_on(b, &job);
            assert_eq!(hash, want_hash, "{b:?}, seed {seed}: final state");
            assert!(same_samples(&samples, &want_samples), "{b:?}: samples");
        }
    }
}

#[test]
fn forces_of_a_dense_packing_are_bit_identical_on_every_backend() {
    let mut job = short_job(300, 3);
    job.protocol.target_density = 0.9;
    job.protocol.post_relax_ns = 0.01;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).unwrap();
    let (fx, fy, tq) = sim.forces_with(false);
    assert!(fx.iter().any(|&f| f != 0.0));
    for b in Backend::available() {
        sim.set_backend(b);
        let (gx, gy, gt) = sim.forces_with(false);
        for k in 0..fx.len() {
            assert_eq!(gx[k].to_bits(), fx[k].to_bits(), "{b:?} fx[{k}]");
            assert_eq!(gy[k].to_bits(), fy[k].to_bits(), "{b:?} fy[{k}]");
            assert_eq!(gt[k].to_bits(), tq[k].to_bits(), "{b:?} torque[{k}]");
        }
    }
}
