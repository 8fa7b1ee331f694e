//! The per-pair forces of `Simulation::pair_forces` (issue 17): summed over
//! each particle's pairs they give the total force of the last evaluation,
//! to 1e-12 of Σ |f| on the particle (the sums' order differs: 1e-16 is
//! seen), at every phase of a compression and at the step that ends it
//! (sliding contacts and bonds included; without the kernel's own test of
//! which pairs slid, 1e-4 is seen with dashpots on; the ends of a
//! bond that broke in the last step excepted, see `engine/sim/contacts.rs`),
//! each pair keeps Newton's third law bit for bit, and asking changes
//! nothing in the state.

use crate::common::short_job;
use std::collections::{BTreeMap, BTreeSet};

use sweep::engine::contact::bond::state;
use sweep::engine::{JobParams, PairForce, Simulation};

/// Σ of the pair forces on each particle against `state().fx, fy`: the
/// largest difference relative to Σ |pair force| on that particle, over the
/// particles that are not an end of a pair in `skip`.
fn worst_relative_residual(
    sim: &Simulation,
    pairs: &[PairForce],
    skip: &BTreeSet<(u32, u32)>,
) -> f64 {
    let st = sim.state();
    let n = st.x.len();
    let (mut sx, mut sy, mut scale) = (vec![0.0; n], vec![0.0; n], vec![0.0f64; n]);
    for p in pairs {
        let [fx, fy] = p.force_on_j;
        sx[p.j] += fx;
        sy[p.j] += fy;
        sx[p.i] += p.force_on_i[0];
        sy[p.i] += p.force_on_i[1];
        let m = fx.hypot(fy);
        scale[p.i] += m;
        scale[p.j] += m;
    }
    let skipped: BTreeSet<usize> = skip
        .iter()
        .flat_map(|&(i, j)| [i as usize, j as usize])
        .collect();
    (0..n)
        .filter(|&k| scale[k] > 0.0 && !skipped.contains(&k))
        .map(|k| (sx[k] - st.fx[k]).hypot(sy[k] - st.fy[k]) / scale[k])
        .fold(0.0, f64::max)
}

/// The bond state of every pair of the list that is not free.
fn bond_states(sim: &Simulation) -> BTreeMap<(u32, u32), u8> {
    let p = &sim.state().pairs;
    (0..p.len())
        .filter(|&k| p.bond[k] != state::FREE)
        .map(|k| ((p.i[k], p.j[k]), p.bond[k]))
        .collect()
}

/// The pairs whose bond broke between two states: bonded before and not
/// after, or free before and broken after (bonded and broken in one step).
fn broken_between(
    before: &BTreeMap<(u32, u32), u8>,
    after: &BTreeMap<(u32, u32), u8>,
) -> BTreeSet<(u32, u32)> {
    let was = |k: &(u32, u32)| before.get(k).copied().unwrap_or(state::FREE);
    let is = |k: &(u32, u32)| after.get(k).copied().unwrap_or(state::FREE);
    before
        .keys()
        .chain(after.keys())
        .filter(|k| {
            (was(k) == state::BONDED && is(k) != state::BONDED)
                || (was(k) == state::FREE && is(k) == state::BROKEN)
        })
        .copied()
        .collect()
}

/// Check the pair forces of `sim`, whose last step broke the bonds `broke`
/// (a bond that broke counted its tension in that step's force, but is
/// stored broken: the ends of those pairs are left out of the sum).
/// Returns the contacts sliding in the last step and the residual.
fn check(sim: &Simulation, broke: &BTreeSet<(u32, u32)>) -> (f64, f64) {
    let before = sim.state_hash();
    let pairs = sim.pair_forces();
    assert_eq!(sim.state_hash(), before, "pair_forces changed the state");
    for p in &pairs {
        assert_eq!(
            p.force_on_i.map(f64::to_bits),
            p.force_on_j.map(|f| (-f).to_bits()),
            "Newton's third law, pair {}-{}",
            p.i,
            p.j
        );
        assert_eq!(p.contact, p.overlap > 0.0 || p.bonded);
        let [fx, fy] = p.force_on_j;
        let (n, t) = (p.normal, p.tangential);
        assert!(((n * n + t * t).sqrt() - fx.hypot(fy)).abs() <= 1e-12 * fx.hypot(fy));
    }
    let worst = worst_relative_residual(sim, &pairs, broke);
    assert!(
        worst <= 1e-12,
        "step {} ({:?}): Σ pair forces differs from the total force by {worst:e} of Σ|f|",
        sim.state().step,
        sim.phase()
    );
    (sim.last_observables().sliding, worst)
}

/// Check the pair forces at the first state, every 131 steps and at the
/// last step of every phase (the one that ends the compression included).
/// Returns the checks and the contacts sliding at them.
fn check_job(job: JobParams) -> (usize, f64) {
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    let (mut sliding, mut worst) = check(&sim, &BTreeSet::new());
    let mut checks = 1;
    while !sim.is_done() {
        let left = sim.plan().steps(sim.phase()) - sim.state().phase_step;
        let k = left.min(131);
        if k > 1 {
            sim.run(k - 1, &mut samples).unwrap();
        }
        let before = bond_states(&sim);
        sim.run(1, &mut samples).unwrap();
        let broke = broken_between(&before, &bond_states(&sim));
        let (s, w) = check(&sim, &broke);
        (sliding, worst) = (sliding + s, worst.max(w));
        checks += 1;
    }
    assert!(checks > 20, "{checks} checks");
    eprintln!("{checks} checks, largest residual {worst:e} of Σ|f|, {sliding} sliding contacts");
    (checks, sliding)
}

#[test]
fn pair_forces_sum_to_the_total_force_full_model() {
    let (_, sliding) = check_job(short_job(200, 21));
    assert!(
        sliding > 0.0,
        "no contact slid: the sliding case went untested"
    );
}

#[test]
fn pair_forces_sum_to_the_total_force_without_bonds() {
    // Frictional contacts with attraction: many slide.
    let mut job = short_job(200, 22);
    job.model.laws.bonds.enabled = false;
    let (_, sliding) = check_job(job);
    assert!(
        sliding > 0.0,
        "no contact slid: the sliding case went untested"
    );
}

#[test]
fn pair_forces_sum_to_the_total_force_without_dashpots() {
    let mut job = short_job(200, 23);
    job.model.laws.viscous.enabled = false;
    check_job(job);
}

#[test]
fn snapshot_contacts_join_the_right_images_in_wrapped_coordinates() {
    // Mid-compression, far from the last rebuild: unwrapped positions and
    // pairs that reach across the boundary.
    let mut job = short_job(200, 24);
    job.protocol.pre_relax_ns = 0.0;
    let mut sim = Simulation::new(&job).unwrap();
    sim.run(1500, &mut Vec::new()).unwrap();
    let s = sweep::snapshot::Snapshot::of(&sim, "test");
    let contacts = sim.pair_forces().iter().filter(|p| p.contact).count();
    assert_eq!(s.contacts.len(), contacts);
    assert!(s.contacts.iter().any(|c| c.shift_x != 0 || c.shift_y != 0));
    let d = s.diameter_m;
    for c in &s.contacts {
        let (pi, pj) = (&s.particles[c.i], &s.particles[c.j]);
        let dx = pj.x_m + c.shift_x as f64 * s.side_m - pi.x_m;
        let dy = pj.y_m + c.shift_y as f64 * s.side_m - pi.y_m;
        let r = dx.hypot(dy);
        assert!(
            (r - (d - c.overlap_m)).abs() <= 1e-9 * d,
            "contact {}-{}: {r:e} m apart, overlap {:e} m",
            c.i,
            c.j,
            c.overlap_m
        );
    }
    // The contacts' pressure: Σ p_i A_i / L² = (1/(2 d L²)) Σ_c r_c f_n,c.
    let area = std::f64::consts::FRAC_PI_4 * d * d;
    let l2 = s.side_m * s.side_m;
    let from_particles: f64 = s.pressure_pa().iter().sum::<f64>() * area / l2;
    let from_contacts: f64 = s
        .contacts
        .iter()
        .map(|c| (d - c.overlap_m) * c.normal_n)
        .sum::<f64>()
        / (2.0 * d * l2);
    assert!((from_particles - from_contacts).abs() <= 1e-12 * from_contacts.abs());
    assert!(from_contacts > 0.0, "a compressed packing pushes");
}
