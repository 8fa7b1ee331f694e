//! Compression bookkeeping (MODEL.md §3.3): cell side L₀(1−ε)ⁿ, uniform steps
//! (the default) and the shortened last step (model versions up to 4), exact
//! target density, step counts of §6, and the sampling grids.

use sweep::engine::params::{JobParams, STUDY_RATES};
use sweep::engine::schedule::{
    density_grid, density_of, log_grid, side_for_density, CompressionSchedule, CompressionSteps,
};
use sweep::engine::units::Units;

/// The study's compression of 1000 particles, 0.5 → 0.95.
fn study(eps: f64, kind: CompressionSteps) -> CompressionSchedule {
    CompressionSchedule::between_densities(1000, 0.5, 0.95, eps, kind)
}

/// (1 − ε)ⁿ by binary exponentiation in double-double arithmetic (≈ 1e−30
/// relative), independent of the engine's exp(n ln(1 − ε)).
fn power_dd(eps: f64, mut n: u64) -> f64 {
    // A double-double number hi + lo.
    fn two_prod(a: f64, b: f64) -> (f64, f64) {
        let p = a * b;
        (p, a.mul_add(b, -p))
    }
    fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
        let (p, e) = two_prod(a.0, b.0);
        let e = e + (a.0 * b.1 + a.1 * b.0);
        let s = p + e;
        (s, e - (s - p))
    }
    // 1 − ε exactly as a double-double.
    let hi = 1.0 - eps;
    let lo = (1.0 - hi) - eps;
    let mut base = (hi, lo);
    let mut acc = (1.0, 0.0);
    while n > 0 {
        if n & 1 == 1 {
            acc = mul(acc, base);
        }
        base = mul(base, base);
        n >>= 1;
    }
    acc.0 + acc.1
}

#[test]
fn side_follows_the_power_law_to_1e_12_at_every_rate() {
    for &(name, eps) in &STUDY_RATES {
        let s = study(eps, CompressionSteps::Shortened);
        let l0 = s.initial_side;
        for n in [1, 2, 10, 1000, s.steps / 3, s.steps / 2, s.steps - 1] {
            let exact = l0 * power_dd(eps, n);
            let rel = (s.side_after(n) - exact).abs() / exact;
            assert!(rel < 1e-12, "{name}: n = {n}: relative error {rel:e}");
        }
    }
}

#[test]
fn slowest_rate_walked_step_by_step_stays_exact() {
    // ε = 1e−9: walk all 3.2e8 steps of the bookkeeping (no force steps),
    // checking monotonicity and the side against the double-double power at
    // checkpoints, and that the last step lands exactly on the target.
    let eps = 1e-9;
    let s = study(eps, CompressionSteps::Shortened);
    assert!(
        s.steps > 320_000_000 && s.steps < 321_000_000,
        "{}",
        s.steps
    );
    let mut previous = s.side_after(0);
    assert_eq!(previous, s.initial_side);
    let stride = s.steps / 16;
    for n in 1..=s.steps {
        let side = s.side_after(n);
        assert!(
            side < previous || (side == previous && n == s.steps),
            "n = {n}"
        );
        previous = side;
        if n % stride == 0 && n < s.steps {
            let exact = s.initial_side * power_dd(eps, n);
            assert!((side - exact).abs() / exact < 1e-12, "n = {n}");
        }
    }
    assert_eq!(previous, s.final_side);
    let rho = density_of(1000, s.side_after(s.steps));
    assert!((rho - 0.95).abs() < 1e-12, "{rho}");
    // The unshortened step would have overshot the target, the one before fell short.
    assert!(s.initial_side * power_dd(eps, s.steps) <= s.final_side);
    assert!(s.initial_side * power_dd(eps, s.steps - 1) > s.final_side);
}

#[test]
fn step_counts_match_model_md_table() {
    // ln(0.95/0.5) / (−2 ln(1 − ε)), rounded up (MODEL.md §6: 32,093 at
    // 1e−5 … 3.2093e8 at 1e−9).
    for &(name, eps) in &STUDY_RATES {
        let s = study(eps, CompressionSteps::Shortened);
        let closed = ((0.95f64 / 0.5).ln() / (-2.0 * (-eps).ln_1p())).ceil() as u64;
        assert_eq!(s.steps, closed, "{name}");
        let approx = 0.5 * (0.95f64 / 0.5).ln() / eps;
        assert!((s.steps as f64 - approx).abs() / approx < 1e-4, "{name}");
    }
    let v1 = study(1e-5, CompressionSteps::Shortened);
    assert_eq!(v1.steps, 32_093);
    let v5 = study(1e-9, CompressionSteps::Shortened);
    assert!((v5.steps as f64 / 3.2093e8 - 1.0).abs() < 1e-4);
}

#[test]
fn uniform_steps_run_the_last_step_at_the_full_rate_and_land_on_the_target() {
    for &(name, eps) in &STUDY_RATES {
        let s = study(eps, CompressionSteps::Uniform);
        let exact = (0.95f64 / 0.5).ln() / (-2.0 * (-eps).ln_1p());
        assert_eq!(s.steps, exact.round() as u64, "{name}");
        let applied = s.applied_strain_per_step();
        assert!(
            (applied / eps - 1.0).abs() <= 0.5 / s.steps as f64,
            "{name}: ε' = {applied:e} against ε = {eps:e} over {} steps",
            s.steps
        );
        assert_eq!(s.side_after(s.steps), s.final_side);
        // Every step's strain rate, the last one's included, is the same to
        // rounding (the shortened last step's is a fraction of it).
        let rate = s.strain_rate(0, 1.0);
        for n in [1, s.steps / 2, s.steps - 2, s.steps - 1] {
            let r = s.strain_rate(n, 1.0);
            assert!(
                (r / rate - 1.0).abs() < 1e-6,
                "{name}: step {n}: {r:e} against {rate:e}"
            );
        }
        let shortened = study(eps, CompressionSteps::Shortened);
        let fraction =
            shortened.strain_rate(shortened.steps - 1, 1.0) / shortened.strain_rate(0, 1.0);
        assert!(
            fraction > 0.0 && fraction <= 1.0 + 1e-9,
            "{name}: {fraction}"
        );
    }
    // v1 (6.761e8 /s) at dt = 0.01 T: the shortened last step runs at 0.09
    // of the rate, the uniform one at the full rate.
    let time_s = Units::of(&JobParams::study(1e-5, 1).model.material).time_s;
    let eps = 6.761e8 * 0.01 * time_s / 2.0;
    let shortened = study(eps, CompressionSteps::Shortened);
    let fraction = shortened.strain_rate(shortened.steps - 1, 1.0) / shortened.strain_rate(0, 1.0);
    assert!((fraction - 0.092).abs() < 0.005, "{fraction}");
}

#[test]
fn derived_values_of_model_md_section_6() {
    let job = JobParams::study(1e-5, 1);
    let u = Units::of(&job.model.material);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(u.mass_kg, 2.0892e-21) < 1e-4);
    assert!(rel(u.time_s, 0.73953e-12) < 1e-4);
    let dt_s = 0.04 * u.time_s;
    assert!(rel(dt_s, 29.581e-15) < 1e-4);
    assert!(rel(2.0 * 1e-5 / dt_s, 6.761e8) < 1e-3);
    assert!(rel(side_for_density(1000, 0.5), 39.633) < 1e-4);
    let pre = (10e-9 / dt_s).round() as u64;
    let post = (30e-9 / dt_s).round() as u64;
    assert!(pre.abs_diff(338_054) <= 1, "{pre}");
    assert!(post.abs_diff(1_014_162) <= 1, "{post}");
    assert!(rel(1e9 / u.stress_pa, 2.6178e-3) < 1e-4);
}

#[test]
fn density_grid_resolves_steps_of_0_001() {
    let s = study(1e-5, CompressionSteps::Uniform);
    let grid = density_grid(&s, 1000, 0.001);
    assert_eq!(*grid.last().unwrap(), s.steps);
    assert!(grid.windows(2).all(|w| w[0] < w[1]));
    let rho: Vec<f64> = grid
        .iter()
        .map(|&n| density_of(1000, s.side_after(n)))
        .collect();
    // One point per 0.001 from 0.501 to 0.949, then the step before the end
    // and the end at 0.95 (a block of one step: the state at the target).
    assert_eq!(grid.len(), 451);
    assert_eq!(grid[449], s.steps - 1);
    for (k, r) in rho.iter().enumerate().take(449) {
        let level = 0.5 + (k + 1) as f64 * 0.001;
        assert!(*r >= level - 1e-12 && *r < level + 1e-4, "k = {k}: {r}");
    }
    assert!(rho.windows(2).all(|w| w[1] - w[0] <= 0.001 + 1e-4));
}

#[test]
fn log_grid_resolves_fast_and_slow_decays() {
    // 30 ns at dt = 29.58 fs, first point 0.001 ns, 20 per decade.
    let dt_ns: f64 = 0.029581e-3;
    let steps = (30.0 / dt_ns).round() as u64;
    let grid = log_grid(steps, 0.001 / dt_ns, 20);
    assert_eq!(*grid.last().unwrap(), steps);
    assert!(grid.windows(2).all(|w| w[0] < w[1]));
    let t: Vec<f64> = grid.iter().map(|&s| s as f64 * dt_ns).collect();
    // A 0.05 ns decay: at least 10 samples before 0.05 ns, and 10 within (0.05, 0.5] ns.
    assert!(t.iter().filter(|&&v| v <= 0.05).count() >= 10);
    assert!(t.iter().filter(|&&v| v > 0.05 && v <= 0.5).count() >= 10);
    // A 30 ns decay: at least 10 samples between 3 and 30 ns.
    assert!(t.iter().filter(|&&v| v >= 3.0).count() >= 10);
    // Geometric spacing: consecutive ratios 10^(1/20) up to the rounding to
    // whole steps (≤ 0.3 % at each end beyond 0.01 ns = 338 steps).
    for w in t.windows(2).filter(|w| w[0] > 0.01) {
        assert!(w[1] / w[0] <= 10f64.powf(0.05) * 1.007, "{w:?}");
    }
}
