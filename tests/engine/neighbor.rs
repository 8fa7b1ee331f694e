//! Neighbour search: the Verlet list with skin gives exactly the forces of an
//! all-pairs search throughout a compression, for every scene.

use crate::common::short_job;
use sweep::engine::Simulation;

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn compare_through_compression(mut job: sweep::engine::JobParams) {
    // Fast compression all the way to 0.95 so that the affine shrink, not
    // the thermal motion, drives the rebuilds.
    job.protocol.target_density = 0.95;
    job.protocol.post_relax_ns = 0.0;
    let mut sim = Simulation::new(&job).unwrap();
    let mut samples = Vec::new();
    let mut checks = 0;
    let mut last_rebuilds = sim.state().rebuilds;
    while !sim.is_done() {
        sim.run(97, &mut samples).unwrap();
        let (fx, fy, tq) = sim.forces_with(false);
        let (ax, ay, at) = sim.forces_with(true);
        let scale = max_abs(&ax).max(max_abs(&ay)).max(1e-300);
        let tscale = max_abs(&at).max(1e-300);
        // Summation order differs between the two lists: rounding only (1e−12).
        for k in 0..fx.len() {
            assert!(
                (fx[k] - ax[k]).abs() <= 1e-12 * scale,
                "step {} fx[{k}]",
                sim.state().step
            );
            assert!(
                (fy[k] - ay[k]).abs() <= 1e-12 * scale,
                "step {} fy[{k}]",
                sim.state().step
            );
            assert!(
                (tq[k] - at[k]).abs() <= 1e-12 * tscale,
                "step {} torque[{k}]",
                sim.state().step
            );
        }
        checks += 1;
        last_rebuilds = last_rebuilds.max(sim.state().rebuilds);
    }
    assert!(checks > 30);
    // The list was rebuilt during the compression (the check is not vacuous).
    assert!(last_rebuilds > 3, "{last_rebuilds} rebuilds");
}

#[test]
fn verlet_list_matches_all_pairs_full_model() {
    compare_through_compression(short_job(200, 11));
}

#[test]
fn verlet_list_matches_all_pairs_contact_only_scene() {
    // Without attraction the cutoff is the contact distance: the tightest list.
    let mut job = short_job(200, 12);
    job.model.laws.hamaker.enabled = false;
    job.model.laws.bonds.enabled = false;
    compare_through_compression(job);
}
