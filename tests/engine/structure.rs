//! The initial structure of MODEL.md §3.1: connected across the periodic
//! boundaries, uniform, isotropic, and determined by the seed alone.

use sweep::engine::contact::Coefficients;
use sweep::engine::init::{diagnose, grow_tree};
use sweep::engine::params::ModelParams;
use sweep::engine::schedule::{density_of, side_for_density};

const N: usize = 1000;

fn bond_distance() -> f64 {
    1.0 - Coefficients::new(&ModelParams::default()).equilibrium_overlap()
}

fn grown(seed: u64) -> (Vec<f64>, Vec<f64>, f64) {
    let side = side_for_density(N, 0.5);
    let (x, y) = grow_tree(N, side, bond_distance(), seed).expect("tree grows");
    (x, y, side)
}

#[test]
fn structure_has_the_requested_density_and_no_deep_overlap() {
    let (x, y, side) = grown(1);
    assert_eq!(x.len(), N);
    assert!((density_of(N, side) - 0.5).abs() < 1e-15);
    let r_eq = bond_distance();
    // No pair closer than the bond distance (up to the 1e-9 relative tolerance of the growth).
    let close = sweep::engine::init::neighbours_within(&x, &y, side, r_eq * (1.0 - 1e-8));
    assert!(close.is_empty(), "{} pairs closer than r_eq", close.len());
    assert!(x.iter().chain(&y).all(|&v| (0.0..side).contains(&v)));
}

#[test]
fn structure_is_one_cluster_joined_across_the_periodic_boundaries() {
    for seed in [1, 2, 3] {
        let (x, y, side) = grown(seed);
        // Contacts: centres within the bond distance (+1e-9 for rounding of the placement).
        let report = diagnose(&x, &y, side, bond_distance() * (1.0 + 1e-9), 4);
        assert_eq!(report.components, 1, "seed {seed}: {report:?}");
        // A tree of N particles has N − 1 links; the unwrapped cluster spans
        // more than one cell side in both directions, so it is joined to its own
        // periodic images, and links cross both boundaries.
        assert!(
            report.span[0] > 1.0 && report.span[1] > 1.0,
            "seed {seed}: {report:?}"
        );
        assert!(report.boundary_contacts[0] > 0 && report.boundary_contacts[1] > 0);
    }
}

#[test]
fn structure_is_uniform() {
    // Variance of counts in 5×5 boxes (40 particles each) relative to the
    // binomial variance of independent uniform points. Independent uniform
    // points give 1; the grown trees give 0.26–0.44 for seeds 1–4 (hard cores
    // make them more regular than random); a cluster that fills half the cell
    // gives ≈ 40 (checked below), a fractal aggregate several times 1.
    for seed in [1, 2, 3, 4] {
        let (x, y, side) = grown(seed);
        let report = diagnose(&x, &y, side, bond_distance() * (1.0 + 1e-9), 5);
        assert!(report.count_variance_ratio < 1.0, "seed {seed}: {report:?}");
    }
    // Negative control: the same particles squeezed into the left half.
    let (x, y, side) = grown(1);
    let squeezed: Vec<f64> = x.iter().map(|v| 0.5 * v).collect();
    let report = diagnose(&squeezed, &y, side, 0.0, 5);
    assert!(report.count_variance_ratio > 10.0, "{report:?}");
}

#[test]
fn structure_is_isotropic() {
    // Fabric tensor of the ≈ 1000 contact normals: isotropy means ⟨n_x²⟩ =
    // ⟨n_y²⟩ = 1/2 and ⟨n_x n_y⟩ = 0. With 999 independent directions the
    // standard deviation of ⟨n_x²⟩ is 0.35/√999 ≈ 0.011: allow 4σ.
    let mut mean_anisotropy = 0.0;
    for seed in 1..=4 {
        let (x, y, side) = grown(seed);
        let report = diagnose(&x, &y, side, bond_distance() * (1.0 + 1e-9), 4);
        let [xx, xy, yy] = report.fabric;
        assert!((xx + yy - 1.0).abs() < 1e-12);
        assert!((xx - 0.5).abs() < 0.045, "seed {seed}: {:?}", report.fabric);
        assert!(xy.abs() < 0.045, "seed {seed}: {:?}", report.fabric);
        mean_anisotropy += (xx - yy) / 4.0;
    }
    assert!(mean_anisotropy.abs() < 0.045);
}

#[test]
fn structure_is_determined_by_the_seed() {
    let (a, b, _) = grown(7);
    let (c, d, _) = grown(7);
    assert!(a.iter().zip(&c).all(|(p, q)| p.to_bits() == q.to_bits()));
    assert!(b.iter().zip(&d).all(|(p, q)| p.to_bits() == q.to_bits()));
    let (e, _, _) = grown(8);
    let same = a.iter().zip(&e).filter(|(p, q)| p == q).count();
    assert!(same < 5, "seeds 7 and 8 share {same} coordinates");
}

/// Random sequential addition (issue 13's calibration axis): the requested
/// density, no two disks closer than a diameter, the seed alone decides.
#[test]
fn random_sequential_addition_places_non_overlapping_disks_at_the_density() {
    use sweep::engine::init::random_sequential_addition;
    let side = side_for_density(N, 0.5);
    let (x, y) = random_sequential_addition(N, side, 7).expect("RSA reaches 0.5");
    assert_eq!(x.len(), N);
    assert!(x.iter().chain(&y).all(|&v| (0.0..side).contains(&v)));
    let close = sweep::engine::init::neighbours_within(&x, &y, side, 1.0);
    assert!(close.is_empty(), "{} pairs closer than d", close.len());
    assert_eq!(
        random_sequential_addition(N, side, 7).unwrap(),
        (x.clone(), y.clone())
    );
    assert_ne!(random_sequential_addition(N, side, 8).unwrap().0, x);
    // Uniform and isotropic: counts in 5×5 boxes vary less than for
    // independent points (hard cores) but the deposit does not cluster, and
    // the directions to neighbours within 1.2 d have an isotropic fabric
    // (⟨n_x²⟩ = 1/2 within 0.05 over about 1500 pairs: 4 standard deviations of
    // the mean of cos²θ, whose standard deviation is 0.35/sqrt(1500)).
    let report = diagnose(&x, &y, side, 1.2, 5);
    assert!(
        report.count_variance_ratio > 0.05 && report.count_variance_ratio < 1.0,
        "{report:?}"
    );
    assert!((report.fabric[0] - 0.5).abs() < 0.05, "{report:?}");
    assert!(report.fabric[1].abs() < 0.05, "{report:?}");
    // A deposit has many components (isolated disks), a tree one.
    assert!(report.components > 10, "{report:?}");
}

/// Beyond RSA's jamming limit (0.547) the generator stops with an error that
/// says how far it got, instead of running forever.
#[test]
fn random_sequential_addition_refuses_a_density_beyond_jamming() {
    use sweep::engine::init::random_sequential_addition;
    let n = 200;
    let side = side_for_density(n, 0.6);
    let err = random_sequential_addition(n, side, 1).expect_err("0.6 is beyond jamming");
    let reached = density_of(err.placed, side);
    assert!(
        reached > 0.45 && reached < 0.56,
        "placed {} of {n}, density {reached}: {err}",
        err.placed
    );
    assert!(err.to_string().contains("placed only"), "{err}");
}

/// The generator is part of a job's identity; the study's tree keeps the
/// identity bytes it had before the field entered the parameters.
#[test]
fn the_generator_is_part_of_the_job_identity() {
    use sweep::engine::params::{InitialStructure, JobParams};
    let job_id = |p: &JobParams| {
        sweep::engine::ValidParams::new(p.clone())
            .unwrap()
            .job_id()
            .to_string()
    };
    let tree = JobParams::study(1e-5, 1);
    assert_eq!(tree.protocol.initial_structure, InitialStructure::Tree);
    // The identity of the study's tree job has no `initial_structure` key,
    // as before the field existed.
    let identity = String::from_utf8(tree.identity_bytes()).unwrap();
    assert!(!identity.contains("initial_structure"), "{identity}");
    assert!(
        identity.starts_with(r#"{"model":"#)
            && identity.contains(r#""protocol":{"initial_density":"#),
        "{identity}"
    );
    let mut rsa = tree.clone();
    rsa.protocol.initial_structure = InitialStructure::Rsa;
    assert_ne!(job_id(&rsa), job_id(&tree));
    let json = serde_json::to_string(&rsa).unwrap();
    assert!(json.contains(r#""initial_structure":"rsa""#), "{json}");
    let back: JobParams = serde_json::from_str(&json).unwrap();
    assert_eq!(back, rsa);
}
