//! The analysis of MODEL.md §5: each fit recovers known parameters from
//! synthetic data with noise, and its stated 1σ covers the truth at about
//! 68 % over repeated noise seeds; degenerate inputs give the documented
//! fallback or a clear error; `sweep analyze` end to end on a real database.

use sweep::analysis::asymptote;
use sweep::analysis::data::{CampaignData, JobCurves, RateData};
use sweep::analysis::ensemble;
use sweep::analysis::ratelaw::{fit_coefficients, fit_power, Series};
use sweep::analysis::relaxation::{self, RelaxationModel};
use sweep::analysis::stats::Resampler;
use sweep::analysis::{analyze, AnalysisOptions};
use sweep::engine::contact::Coefficients;
use sweep::engine::params::ModelParams;

/// Fraction of trials whose |estimate − truth| ≤ stated 1σ must be 0.68 ± 0.1
/// (200 trials: the binomial spread of the fraction is 0.033, so ±3σ).
fn assert_coverage(name: &str, hits: usize, trials: usize) {
    let f = hits as f64 / trials as f64;
    eprintln!("coverage of {name}: {f:.3} over {trials} trials");
    assert!(
        (0.58..=0.78).contains(&f),
        "{name}: 1σ covers the truth in {f:.3} of {trials} trials"
    );
}

fn log_times() -> Vec<f64> {
    (0..90)
        .map(|k| 0.001 * 10f64.powf(k as f64 / 20.0))
        .collect()
}

#[test]
fn relaxation_fit_recovers_two_exponentials_with_honest_errors() {
    let t = log_times();
    let truth = [1000.0, 300.0, 0.05, 200.0, 5.0];
    let sigma = 2.0;
    let trials = 200;
    let mut rs = Resampler::new(7);
    let mut hits = [0usize; 5];
    for _ in 0..trials {
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                truth[0]
                    + truth[1] * (-t / truth[2]).exp()
                    + truth[3] * (-t / truth[4]).exp()
                    + sigma * rs.normal()
            })
            .collect();
        let s = vec![sigma; t.len()];
        let f = relaxation::fit(&t, &y, Some(&s), None, None).unwrap();
        assert_eq!(f.model, RelaxationModel::TwoExponentials);
        let est = [f.p0, f.p1, f.tau1_ns, f.p2, f.tau2_ns];
        let err = [f.p0_err, f.p1_err, f.tau1_err, f.p2_err, f.tau2_err];
        for k in 0..5 {
            // Every estimate within 5σ of the truth, every time.
            assert!(
                (est[k] - truth[k]).abs() < 5.0 * err[k],
                "param {k}: {} ± {}",
                est[k],
                err[k]
            );
            if (est[k] - truth[k]).abs() <= err[k] {
                hits[k] += 1;
            }
        }
        assert!((0.5..2.0).contains(&f.reduced_chi2), "{}", f.reduced_chi2);
    }
    for (k, name) in ["p0", "p1", "tau1", "p2", "tau2"].iter().enumerate() {
        assert_coverage(name, hits[k], trials);
    }
}

#[test]
fn the_relaxation_curve_and_its_fit_start_from_the_end_of_compression() {
    // A fast stage (τ₁ = 0.002 ns) that the first block means (t ≥ 0.001 ns)
    // only half see: p(0) = 1000 + 300 + 200 is the end of compression.
    let p = |t: f64| 1000.0 + 300.0 * (-t / 0.002).exp() + 200.0 * (-t / 5.0).exp();
    let job = |seed: u64, with_start: bool| JobCurves {
        seed,
        relaxation: with_start
            .then_some((0.0, p(0.0)))
            .into_iter()
            .chain(log_times().into_iter().map(|t| (t, p(t))))
            .collect(),
        ..Default::default()
    };
    let (a, b, c) = (job(1, true), job(2, true), job(3, false));
    let curve = ensemble::relaxation("v1", &[&a, &b]);
    assert_eq!(curve.x[0], 0.0);
    assert_eq!(curve.mean[0], 1500.0);
    assert_eq!(curve.x.len(), log_times().len() + 1);
    // Without it for every job there is no t = 0 point to average.
    let mixed = ensemble::relaxation("v1", &[&a, &c]);
    assert!(mixed.x[0] > 0.0);
    // The fit passes through it: p₀ + p₁ + p₂ = p(0) within 0.1 %.
    let f = relaxation::fit(&curve.x, &curve.mean, None, None, None).unwrap();
    assert_eq!(f.model, RelaxationModel::TwoExponentials);
    let start = f.p0 + f.p1 + f.p2;
    assert!((start - 1500.0).abs() < 1.5, "p(0) = {start}");
    assert!((f.tau1_ns - 0.002).abs() < 2e-5, "τ₁ = {}", f.tau1_ns);
}

#[test]
fn a_step_at_t0_that_no_sample_resolves_is_not_fitted_as_an_exponential() {
    // The end of compression 40 MPa above a curve that then decays slowly
    // (τ = 3 ns): the jump happens before the first sample (0.001 ns). An
    // exponential with τ → 0 would fit the point t = 0 alone; the solver
    // used to chase it to ln τ → −∞ (NaN, then an SVD that never returns).
    // The fit must return, finite, with no τ below the first sample / 20.
    let t: Vec<f64> = std::iter::once(0.0).chain(log_times()).collect();
    let mut rs = Resampler::new(11);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t == 0.0 {
                1040.0
            } else {
                900.0 + 100.0 * (-t / 3.0).exp() + 0.5 * rs.normal()
            }
        })
        .collect();
    let s = vec![0.5; t.len()];
    let f = relaxation::fit(&t, &y, Some(&s), None, None).unwrap();
    assert!(f.p0.is_finite() && f.reduced_chi2.is_finite(), "{f:?}");
    assert_ne!(f.model, RelaxationModel::Constant, "{f:?}");
    assert!(f.tau1_ns >= 0.001 / 20.0, "τ₁ = {}", f.tau1_ns);
    if f.model == RelaxationModel::TwoExponentials {
        assert!(f.tau2_ns >= 0.001 / 20.0, "τ₂ = {}", f.tau2_ns);
    }
}

#[test]
fn relaxation_fit_falls_back_to_one_exponential_and_to_a_constant() {
    let t = log_times();
    let mut rs = Resampler::new(3);
    let one: Vec<f64> = t
        .iter()
        .map(|&t| 500.0 + 80.0 * (-t / 1.0).exp() + rs.normal())
        .collect();
    let s = vec![1.0; t.len()];
    let f = relaxation::fit(&t, &one, Some(&s), None, None).unwrap();
    assert_eq!(f.model, RelaxationModel::OneExponential, "{f:?}");
    assert!((f.tau1_ns - 1.0).abs() < 4.0 * f.tau1_err);
    assert!(f.note.contains("not supported"), "{}", f.note);

    let flat: Vec<f64> = t.iter().map(|_| 500.0 + rs.normal()).collect();
    let f = relaxation::fit(&t, &flat, Some(&s), None, None).unwrap();
    assert_eq!(f.model, RelaxationModel::Constant, "{f:?}");
    assert!((f.p0 - 500.0).abs() < 4.0 * f.p0_err);
    assert!((f.eval(3.0) - f.p0).abs() < 1e-12);

    // Too few points: a clear error.
    let err = relaxation::fit(&t[..2], &one[..2], None, None, None).unwrap_err();
    assert!(err.contains("need at least 3"), "{err}");
}

#[test]
fn stage_one_recovers_beta_and_coefficients() {
    let x: Vec<f64> = (0..50).map(|k| 0.25 + 0.2 * k as f64 / 49.0).collect();
    let (beta, c) = (2.5, [500.0, 200.0, 80.0]);
    let sigma = 1.0;
    let trials = 200;
    let mut rs = Resampler::new(11);
    let mut hits = [0usize; 4];
    for _ in 0..trials {
        let series: Vec<Series> = c
            .iter()
            .map(|&cv| Series {
                x: x.clone(),
                y: x.iter()
                    .map(|&x| cv * x.powf(beta) + sigma * rs.normal())
                    .collect(),
                sigma: vec![sigma; x.len()],
            })
            .collect();
        let f = fit_power(&series, true).unwrap();
        if (f.beta - beta).abs() <= f.beta_err {
            hits[0] += 1;
        }
        for k in 0..3 {
            if (f.c[k] - c[k]).abs() <= f.c_err[k] {
                hits[1 + k] += 1;
            }
        }
    }
    for (k, name) in ["beta", "c1", "c2", "c3"].iter().enumerate() {
        assert_coverage(name, hits[k], trials);
    }
}

#[test]
fn stage_two_recovers_alpha_and_prefers_the_true_law() {
    // The paper's rates relative to v3: v1, v2, v4, v5.
    let u: [f64; 4] = [100.0, 10.0, 0.1, 0.01];
    let (alpha, k): (f64, f64) = (0.4, 120.0);
    let sigma = [3.0, 2.0, 1.0, 1.0];
    let trials = 200;
    let mut rs = Resampler::new(5);
    let mut hits = [0usize; 2];
    let mut power_preferred = 0;
    for _ in 0..trials {
        let c: Vec<f64> = (0..4)
            .map(|i| k * (u[i].powf(alpha) - 1.0) + sigma[i] * rs.normal())
            .collect();
        let f = fit_coefficients(&u, &c, &sigma, None, true).unwrap();
        if (f.alpha - alpha).abs() <= f.alpha_err {
            hits[0] += 1;
        }
        if (f.big_k - k).abs() <= f.big_k_err {
            hits[1] += 1;
        }
        assert!(f.alpha_interval[0] <= f.alpha && f.alpha <= f.alpha_interval[1]);
        if f.goodness.aic < f.log_goodness.aic {
            power_preferred += 1;
        }
    }
    assert_coverage("alpha", hits[0], trials);
    assert_coverage("K", hits[1], trials);
    assert!(power_preferred > trials * 9 / 10, "{power_preferred}");

    // Data that follow the logarithmic law are told apart.
    let c: Vec<f64> = u.iter().map(|u| 40.0 * u.ln()).collect();
    let f = fit_coefficients(&u, &c, &[1.0; 4], None, true).unwrap();
    assert!(f.log_goodness.chi2 < 1e-12 && (f.log_k - 40.0).abs() < 1e-9);
    assert!(f.alpha_at_bound && f.log_goodness.aic < f.goodness.aic);
    // α fixed: only K is fitted, α is returned as given.
    let c: Vec<f64> = u.iter().map(|u| 50.0 * (u.powf(0.3) - 1.0)).collect();
    let f = fit_coefficients(&u, &c, &[1.0; 4], Some(0.3), true).unwrap();
    assert!(f.alpha_fixed && f.alpha == 0.3 && (f.big_k - 50.0).abs() < 1e-9);
    // Too few rates for a free α.
    assert!(fit_coefficients(&u[..2], &c[..2], &[1.0; 2], None, true).is_err());
}

#[test]
fn asymptote_matches_regular_lattices() {
    use std::f64::consts::PI;
    assert!((asymptote::regular_density(4.0) - PI / 4.0).abs() < 1e-15);
    assert!((asymptote::regular_density(6.0) - PI / (2.0 * 3f64.sqrt())).abs() < 1e-15);
    assert!((asymptote::regular_density(3.0) - PI / (3.0 * 3f64.sqrt())).abs() < 1e-15);
    // Square lattice of spacing a: p = f_e(1 − a)/a (the virial of tests/engine/stress.rs),
    // plain Hertz and no attraction.
    let mut model = ModelParams::default();
    model.laws.hamaker.enabled = false;
    model.laws.elastic.c_h = 0.0;
    let c = Coefficients::new(&model);
    let a: f64 = 0.97;
    let rho = (PI / 4.0) / (a * a);
    let h = 1.0 - a;
    let f = (1.0 / (3.0 * (1.0 - 0.0625))) * h.powf(1.5);
    let p = asymptote::pressure(&c, rho, 4.0);
    assert!((p - f / a).abs() < 1e-12 * p, "{p} vs {}", f / a);
    // Below the regular density nothing carries load.
    assert_eq!(asymptote::pressure(&c, 0.7, 4.0), 0.0);
    // The inverse on the rising branch.
    let curve: Vec<(f64, f64)> = (0..100)
        .map(|k| (0.8 + 0.001 * k as f64, k as f64 * 10.0))
        .collect();
    let r = asymptote::density_at(&curve, 455.0).unwrap();
    assert!((r - 0.8455).abs() < 1e-12);
}

/// A synthetic campaign: p(ρ, v) = A (ρ−ρ₀)^3 + K ((v/v_ref)^α − 1)(ρ−ρ₀)^β,
/// relaxation p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂), k_av = a + bρ², seed noise.
fn synthetic(seeds: usize, rates: &[(&str, f64)]) -> CampaignData {
    let mut rs = Resampler::new(99);
    let v_ref = rates.last().unwrap().1;
    let rate_data = rates
        .iter()
        .map(|&(name, v)| {
            let jobs = (0..seeds)
                .map(|s| {
                    let noise = 20.0 * rs.normal();
                    let compression: Vec<(f64, f64, f64)> = (1..=450)
                        .map(|k| {
                            let rho = 0.5 + 0.001 * k as f64 - 0.0005;
                            let x: f64 = rho - 0.5;
                            let p = 40_000.0 * x.powi(3)
                                + 300.0 * ((v / v_ref).powf(0.35) - 1.0) * x.powf(2.0)
                                + noise * x;
                            (rho, p, 1.0 + 5.0 * rho * rho)
                        })
                        .collect();
                    let relaxation: Vec<(f64, f64)> = log_times()
                        .into_iter()
                        .map(|t| {
                            (
                                t,
                                3000.0
                                    + noise
                                    + 200.0 * (-t / 0.05).exp()
                                    + 150.0 * (-t / 5.0).exp(),
                            )
                        })
                        .collect();
                    let timeline = compression
                        .iter()
                        .map(|c| (c.0 * 10.0, sweep::engine::Phase::Compression, c.1))
                        .collect();
                    JobCurves {
                        seed: s as u64 + 1,
                        compression,
                        relaxation,
                        timeline,
                        ..Default::default()
                    }
                })
                .collect();
            RateData {
                name: name.into(),
                strain_per_step: v * 1e-14,
                strain_rate_per_s: v,
                jobs_expected: seeds,
                failed: Vec::new(),
                jobs,
            }
        })
        .collect();
    CampaignData {
        campaign: "synthetic".into(),
        variant: String::new(),
        particles: 100,
        initial_density: 0.5,
        target_density: 0.95,
        density_step: 0.001,
        model: ModelParams::default(),
        rates: rate_data,
        reference_rate: None,
    }
}

#[test]
fn analyze_recovers_the_synthetic_campaign() {
    let rates = [
        ("v1", 6.8e8),
        ("v2", 6.8e7),
        ("v3", 6.8e6),
        ("v4", 6.8e5),
        ("v5", 6.8e4),
    ];
    let data = synthetic(6, &rates);
    let options = AnalysisOptions {
        bootstrap: 50,
        ..Default::default()
    };
    let r = analyze(&data, &options);
    let law = r.rate_law.as_ref().expect("rate law");
    assert_eq!(law.reference, "v3");
    // The data's Δp follow β = 2 and α = 0.35 exactly up to seed noise ∝ x.
    assert!(
        (law.stage1.beta - 2.0).abs() < 0.3,
        "β = {}",
        law.stage1.beta
    );
    assert!((law.law.alpha - 0.35).abs() < 0.05, "α = {}", law.law.alpha);
    assert!(law.beta_bootstrap_err.is_finite() && law.alpha_bootstrap_err.is_finite());
    assert_eq!(law.preferred, "power");
    assert_eq!(law.dynamic.len(), 4 * 5);
    for f in &r.relaxation_fits {
        assert_eq!(f.fit.model, RelaxationModel::TwoExponentials, "{}", f.rate);
        assert!((f.fit.tau1_ns - 0.05).abs() < 0.005 && (f.fit.tau2_ns - 5.0).abs() < 0.5);
        assert_eq!(f.bootstrap_samples, 50);
    }
    let a = r.asymptote.as_ref().expect("asymptote");
    // Linear interpolation of the quadratic between samples: error ~ bΔρ²/4.
    assert!(
        (a.a - 1.0).abs() < 1e-4 && (a.b - 5.0).abs() < 1e-4,
        "{} {}",
        a.a,
        a.b
    );
    // The curve is the high-pressure branch, from the fit window on, and runs
    // past the target density (up to k_av = 6, the hexagonal packing), so
    // that it reaches the highest simulated pressures.
    assert!(a.curve[0].0 >= a.window[0], "{:?}", a.curve[0]);
    assert!(a
        .curve
        .windows(2)
        .all(|w| w[1].0 > w[0].0 && w[1].1 >= w[0].1));
    let end = a.curve.last().unwrap().0;
    assert!(
        end > 0.99 && a.coordination(end) <= 6.0,
        "ends at ρ = {end}"
    );
    assert_eq!(r.densification.len(), 5);
    assert!(r.densification[0].count.iter().all(|&c| c == 6));
    // Reproducible: the same options give the same report (compared as JSON:
    // NaN ≠ NaN for PartialEq).
    let again = analyze(&data, &options);
    assert!(serde_json::to_string(&again).unwrap() == serde_json::to_string(&r).unwrap());
}

#[test]
fn degenerate_campaigns_get_notes_not_panics() {
    // One seed per rate: no bootstrap, notes say so; fits still run.
    let rates = [("v1", 6.8e8), ("v2", 6.8e7), ("v3", 6.8e6), ("v4", 6.8e5)];
    let data = synthetic(1, &rates);
    let r = analyze(&data, &AnalysisOptions::default());
    assert!(
        r.notes.iter().any(|n| n.contains("one seed")),
        "{:?}",
        r.notes
    );
    assert!(r.relaxation_fits.iter().all(|f| f.bootstrap_samples == 0));

    // A missing rate: reported, the others analysed.
    let rates = [
        ("v1", 6.8e8),
        ("v2", 6.8e7),
        ("v3", 6.8e6),
        ("v4", 6.8e5),
        ("v5", 6.8e4),
    ];
    let mut data = synthetic(3, &rates);
    data.rates[1].jobs.clear();
    let r = analyze(&data, &AnalysisOptions::default());
    assert!(
        r.notes.iter().any(|n| n.starts_with("v2: no finished job")),
        "{:?}",
        r.notes
    );
    assert_eq!(r.densification.len(), 4);
    assert!(r.rate_law.is_some(), "{:?}", r.notes);

    // Only the reference rate: no rate law, and the reason.
    let data = synthetic(3, &[("v3", 6.8e6)]);
    let r = analyze(&data, &AnalysisOptions::default());
    assert!(r.rate_law.is_none());
    assert!(
        r.notes.iter().any(|n| n.starts_with("rate law:")),
        "{:?}",
        r.notes
    );

    // A reference that does not exist.
    let data = synthetic(3, &rates);
    let options = AnalysisOptions {
        reference: Some("v9".into()),
        ..Default::default()
    };
    let r = analyze(&data, &options);
    assert!(r.notes.iter().any(|n| n.contains("v9")), "{:?}", r.notes);
}

#[test]
fn analyze_end_to_end_on_a_real_database() {
    use assert_cmd::Command;
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("a.sqlite");
    let db_arg = db.to_str().unwrap();
    // An empty database: a clear error.
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["analyze", "--db", db_arg])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("no such database") || err.contains("no campaign"),
        "{err}"
    );

    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["run", "sweeps/smoke.json", "--db", db_arg])
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["analyze", "--db", db_arg])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for part in [
        "Relaxation p(t)",
        "Rate law",
        "High-density asymptote",
        "8 of 8 jobs finished",
    ] {
        assert!(text.contains(part), "missing {part}: {text}");
    }
    let conn = rusqlite::Connection::open(&db).unwrap();
    let n: i64 = conn
        .query_row(
            "SELECT COUNT(DISTINCT rate) FROM ensemble_densification",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(n, 4);
    let n: i64 = conn
        .query_row("SELECT COUNT(*) FROM relaxation_fits", [], |r| r.get(0))
        .unwrap();
    assert_eq!(n, 4);
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["analyze", "--db", db_arg, "--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["campaign"], "smoke");
}
