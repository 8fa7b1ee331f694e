//! The bond formation rule (`bonds.formation`, MODEL.md §2.5 reconstruction),
//! the state at the end of compression (the one-step block the relaxation
//! is measured from), and the count of contacts sliding at the Coulomb limit.

use crate::common::{run_to_end, short_job};
use sweep::engine::params::BondFormation;
use sweep::engine::{JobParams, Phase, Sample, Simulation};

fn job(formation: BondFormation) -> JobParams {
    let mut job = short_job(100, 3);
    job.model.laws.bonds.formation = formation;
    job
}

fn bonds(samples: &[Sample]) -> Vec<f64> {
    samples.iter().map(|s| s.bonds).collect()
}

/// Bonds of the initial state (after the first force evaluation).
fn initial_bonds(job: &JobParams) -> f64 {
    Simulation::new(job)
        .expect("job starts")
        .last_observables()
        .bonds
}

#[test]
fn never_forms_no_bond() {
    let job = job(BondFormation::Never);
    assert_eq!(initial_bonds(&job), 0.0);
    let (samples, _) = run_to_end(&job);
    assert!(
        bonds(&samples).iter().all(|&b| b == 0.0),
        "{:?}",
        bonds(&samples)
    );
}

#[test]
fn initial_bonds_only_the_contacts_of_the_initial_structure() {
    let job = job(BondFormation::Initial);
    // The grown tree touches at h_eq > 0: every one of its N − 1 links bonds
    // at the start (and any contact the growth closed by chance).
    let start = initial_bonds(&job);
    assert!(start >= 99.0, "{start}");
    let (samples, _) = run_to_end(&job);
    let b = bonds(&samples);
    // No bond forms afterwards: the count (a block mean of a count that
    // cannot grow) never rises.
    assert!(b.iter().all(|&x| x <= start), "{b:?}");
    assert!(b.windows(2).all(|w| w[1] <= w[0]), "{b:?}");
}

#[test]
fn contact_forms_bonds_at_new_contacts() {
    // The rule as written: the same start as `initial`, then more bonds as
    // the compression closes gaps, so at some sample it holds more.
    let contact = run_to_end(&job(BondFormation::Contact)).0;
    let initial = run_to_end(&job(BondFormation::Initial)).0;
    assert_eq!(
        initial_bonds(&job(BondFormation::Contact)),
        initial_bonds(&job(BondFormation::Initial))
    );
    assert_eq!(contact.len(), initial.len());
    let more = contact
        .iter()
        .zip(&initial)
        .filter(|(c, i)| c.bonds > i.bonds)
        .count();
    assert!(
        more > 0,
        "contact {:?}\ninitial {:?}",
        bonds(&contact),
        bonds(&initial)
    );
}

#[test]
fn compression_ends_with_a_sample_of_the_state_at_the_target() {
    let job = short_job(100, 1);
    let mut sim = Simulation::new(&job).expect("job starts");
    let mut samples = Vec::new();
    while sim.phase() != Phase::PostRelax {
        sim.step(&mut samples).expect("step");
    }
    // The state after the last compression step.
    let end = *sim.last_observables();
    let compression: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.phase == Phase::Compression)
        .collect();
    let last = compression.last().expect("compression samples");
    let before = compression[compression.len() - 2];
    assert_eq!(last.block_steps, 1);
    assert_eq!(last.step, before.step + 1);
    assert_eq!(last.step, sim.state().step);
    // Its values are that state's, to the bit (a mean of one value).
    assert_eq!(last.pressure_mpa, sim.units().stress_to_mpa(end.pressure()));
    assert_eq!(last.density, end.density);
    // Exactly the target (the last step is shortened); the block before
    // lags it by up to a density step.
    assert!(
        (last.density - job.protocol.target_density).abs() < 1e-12,
        "{}",
        last.density
    );
    assert!(before.density < last.density && before.pressure_mpa != last.pressure_mpa);
}

/// The last compression sample of `job` run to its end.
fn end_of_compression(job: &JobParams) -> Sample {
    let (samples, _) = run_to_end(job);
    samples
        .into_iter()
        .rfind(|s| s.phase == Phase::Compression)
        .expect("compression samples")
}

#[test]
fn sliding_counts_the_contacts_at_the_coulomb_limit() {
    // Bonds off, so every contact is an ordinary frictional one.
    let with_mu = |mu: f64| {
        let mut job = short_job(100, 2);
        job.model.laws.bonds.enabled = false;
        job.model.material.friction_coefficient = mu;
        job
    };
    // μ = 0: the limit is zero, so every contact whose tangential
    // displacement moved this step slides: the count is the contact count
    // N k_av / 2 (a one-step block: exact numbers, not means).
    let free = end_of_compression(&with_mu(0.0));
    let contacts = free.coordination * 100.0 / 2.0;
    assert!(contacts > 10.0, "{contacts}");
    assert!(
        free.sliding <= contacts && free.sliding >= 0.95 * contacts,
        "sliding {} of {contacts}",
        free.sliding
    );
    // A limit no tangential spring reaches: nothing slides, anywhere. (Its
    // springs only stiffen, and incremental Mindlin's stiffening is energy
    // no force paid for: its books open by 21 % in the relaxation, past the
    // default guard of 20 %, which this scene lifts knowingly;
    // docs/stability.md.)
    let mut never = with_mu(1e6);
    never.protocol.limits.max_ledger_imbalance = 1.0;
    let (stuck, _) = run_to_end(&never);
    assert!(stuck.iter().all(|s| s.sliding == 0.0));
    // Friction off: no Coulomb limit to count.
    let mut off = with_mu(0.5);
    off.model.laws.friction.enabled = false;
    let (off, _) = run_to_end(&off);
    assert!(off.iter().all(|s| s.sliding == 0.0));
}
