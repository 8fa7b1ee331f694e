//! The pair kernel's backends (portable lanes; AVX2 and AVX-512 on x86-64,
//! NEON on aarch64, where the CPU has them) give the same bits: every force
//! of a dense packing, and whole trajectories with every law on, with
//! compression, bonds breaking and list rebuilds. On a CPU with none of them
//! only the portable backend runs and these tests check it against itself
//! (still exercising every code path's entry points).

use crate::common;
use crate::common::{same_samples, short_job};
use sweep::engine::contact::Coefficients;
use sweep::engine::forces::{compute_on, Loads, PairStep};
use sweep::engine::lanes::Backend;
use sweep::engine::neighbor::PairList;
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
    let backends = common::every_backend_of_this_cpu("backends");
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

/// 300 particles compressed to 0.9 with every law on, relaxed briefly.
fn dense_packing(seed: u64) -> (sweep::engine::JobParams, Simulation) {
    let mut job = short_job(300, seed);
    job.protocol.target_density = 0.9;
    job.protocol.post_relax_ns = 0.01;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    sim.run_to_end(&mut samples).unwrap();
    (job, sim)
}

#[test]
fn forces_of_a_dense_packing_are_bit_identical_on_every_backend() {
    let (_, mut sim) = dense_packing(3);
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

/// Reverse a list (near and far): the kernel then cannot read the i-side
/// values as windows (the list no longer runs in ascending i) and gathers them.
fn reversed(p: &PairList) -> PairList {
    let mut q = p.clone();
    q.i.reverse();
    q.j.reverse();
    q.image_x.reverse();
    q.image_y.reverse();
    q.tangential.reverse();
    q.bond.reverse();
    q.rotation.reverse();
    q.far.i.reverse();
    q.far.j.reverse();
    q.far.image_x.reverse();
    q.far.image_y.reverse();
    q
}

#[test]
fn forces_do_not_depend_on_how_the_kernel_reads_the_list() {
    // A dense packing with every law on; its list runs in ascending i, so
    // most chunks read i as windows. Reversed, every chunk gathers, and the
    // pairs are summed in the opposite order: the same forces to rounding.
    let (job, sim) = dense_packing(5);
    let st = sim.state();
    assert!(st.pairs.i.windows(2).all(|w| w[0] <= w[1]));
    assert!(st.pairs.far.i.windows(2).all(|w| w[0] <= w[1]));
    assert!(st.pairs.len() > 300 && st.pairs.far.len() > 100);
    let c = Coefficients::new(&job.model);
    let n = st.x.len();
    let kin = st.kinematics();
    for b in Backend::available() {
        let eval = |mut pairs: PairList| {
            let (mut fx, mut fy, mut tq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut loads = Loads {
                fx: &mut fx,
                fy: &mut fy,
                torque: &mut tq,
                sums: &mut Default::default(),
            };
            let stats = compute_on(
                b,
                &c,
                &PairStep {
                    history_dt: sim.dt(),
                    strain_rate: 0.0,
                    side: st.side,
                    bonds_form: true,
                },
                &kin,
                &mut pairs,
                &mut loads,
            );
            (fx, fy, tq, stats, pairs)
        };
        let (fx, fy, tq, s, p) = eval(st.pairs.clone());
        let (gx, gy, gt, t, q) = eval(reversed(&st.pairs));
        let scale = fx.iter().chain(&fy).fold(0.0f64, |m, f| m.max(f.abs()));
        let tscale = tq.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        assert!(scale > 0.0 && tscale > 0.0);
        for k in 0..n {
            // Rounding of sums of a few terms: 1e-12 of the largest force.
            assert!((fx[k] - gx[k]).abs() <= 1e-12 * scale, "{b:?} fx[{k}]");
            assert!((fy[k] - gy[k]).abs() <= 1e-12 * scale, "{b:?} fy[{k}]");
            assert!((tq[k] - gt[k]).abs() <= 1e-12 * tscale, "{b:?} torque[{k}]");
        }
        assert_eq!((s.contacts, s.bonds), (t.contacts, t.bonds), "{b:?}");
        assert_eq!(s.max_overlap, t.max_overlap, "{b:?}");
        for a in 0..4 {
            let v = s.virial[a];
            assert!(
                (v - t.virial[a]).abs() <= 1e-12 * v.abs().max(1e-30),
                "{b:?} virial"
            );
        }
        // The history written back is the same pair by pair.
        assert_eq!(
            reversed(&p).tangential,
            q.tangential,
            "{b:?} tangential history"
        );
        assert_eq!(reversed(&p).bond, q.bond, "{b:?} bond states");
    }
}
