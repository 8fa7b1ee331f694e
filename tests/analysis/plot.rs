//! `sweep plot`: the six figures from synthetic campaigns (complete and
//! degenerate) through the library, and end to end through the binary on the
//! smoke campaign.

use std::path::{Path, PathBuf};
use sweep::analysis::data::Phase;

use assert_cmd::Command;
use sweep::analysis::data::{CampaignData, JobCurves, RateData};
use sweep::analysis::{analyze, AnalysisOptions, AnalysisReport};
use sweep::engine::params::ModelParams;
use sweep::plot::{draw_all, draw_all_with, Format, PlotOptions, FIGURES};

const RHO0: f64 = 0.5;
const TARGET: f64 = 0.95;
const STEP: f64 = 0.005;

/// A small deterministic wobble, different per seed (so standard errors are > 0).
fn wobble(seed: u64, x: f64) -> f64 {
    (x * 37.0 + seed as f64 * 1.7).sin()
}

/// One job of a rate with strain rate `v`: p(ρ) = K(v) (ρ − ρ₀)², K(v) =
/// 4000 + 0.05 √v MPa; relaxation p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂); k_av = 1 + 5ρ².
fn job(v: f64, seed: u64) -> JobCurves {
    let k = 4000.0 + 0.05 * v.sqrt();
    let noise = 0.01 * k * 0.2;
    let mut j = JobCurves {
        seed,
        ..Default::default()
    };
    let mut t = 0.0;
    for i in 1..=10 {
        t = 0.02 * i as f64;
        j.timeline.push((t, Phase::PreRelax, 0.5 * wobble(seed, t)));
    }
    let t_start = t;
    let duration = 0.1 * (1e9 / v).sqrt();
    let n = ((TARGET - RHO0) / STEP).round() as usize;
    let mut p_end = 0.0;
    for i in 1..=n {
        let rho = RHO0 + STEP * i as f64;
        let p = k * (rho - RHO0).powi(2) + noise * wobble(seed, rho);
        let c = 1.0 + 5.0 * rho * rho + 0.02 * wobble(seed, rho * 3.0);
        j.compression.push((rho, p, c));
        t = t_start + duration * (rho - RHO0) / (TARGET - RHO0);
        j.timeline.push((t, Phase::Compression, p));
        p_end = p;
    }
    let t_c = t;
    for i in 0..=30 {
        let tr = 0.001 * 10f64.powf(i as f64 / 10.0);
        let p = p_end * (0.8 + 0.1 * (-tr / 0.005).exp() + 0.1 * (-tr / 0.1).exp())
            + 2.0 * wobble(seed, tr);
        j.relaxation.push((tr, p));
        j.timeline.push((t_c + tr, Phase::PostRelax, p));
    }
    j
}

/// A campaign of `rates` (name, strain rate v in 1/s, seeds).
fn campaign(rates: &[(&str, f64, usize)]) -> CampaignData {
    let rates: Vec<RateData> = rates
        .iter()
        .map(|&(name, v, seeds)| RateData {
            name: name.into(),
            strain_per_step: v * 1e-14,
            strain_rate_per_s: v,
            jobs_expected: seeds,
            failed: Vec::new(),
            jobs: (1..=seeds as u64).map(|s| job(v, s)).collect(),
        })
        .collect();
    // Through serde, so that fields added later take their defaults.
    serde_json::from_value(serde_json::json!({
        "campaign": "synthetic",
        "initial_density": RHO0,
        "target_density": TARGET,
        "density_step": STEP,
        "model": ModelParams::default(),
        "rates": rates,
    }))
    .unwrap()
}

fn options() -> AnalysisOptions {
    AnalysisOptions {
        bootstrap: 10,
        ..AnalysisOptions::default()
    }
}

/// Where a test writes: a temporary directory, or `$SWEEP_PLOT_TEST_OUT/<test>`
/// when that is set (to look at the figures).
struct Out {
    _temp: Option<tempfile::TempDir>,
    path: PathBuf,
}

impl Out {
    fn new(test: &str) -> Self {
        match std::env::var_os("SWEEP_PLOT_TEST_OUT") {
            Some(root) => {
                let path = PathBuf::from(root).join(test);
                let _ = std::fs::remove_dir_all(&path);
                std::fs::create_dir_all(&path).unwrap();
                Out { _temp: None, path }
            }
            None => {
                let temp = tempfile::tempdir().unwrap();
                let path = temp.path().to_path_buf();
                Out {
                    _temp: Some(temp),
                    path,
                }
            }
        }
    }

    fn path(&self) -> &Path {
        &self.path
    }
}

const PNG_MAGIC: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];

/// The PNG's width and height from its IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], &PNG_MAGIC, "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |k: usize| u32::from_be_bytes([bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]]);
    (be(16), be(20))
}

/// Six PNGs of 1200×800 with something drawn in them.
fn check_pngs(paths: &[PathBuf], dir: &Path) {
    assert_eq!(paths.len(), 6);
    for (path, stem) in paths.iter().zip(FIGURES) {
        assert_eq!(path, &dir.join(format!("{stem}.png")));
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(png_size(&bytes), (1200, 800), "{}", path.display());
        // A blank 1200×800 PNG compresses to a few KB; text, grids and curves do not.
        assert!(
            bytes.len() > 15_000,
            "{}: only {} bytes",
            path.display(),
            bytes.len()
        );
    }
}

fn svgs(paths: &[PathBuf]) -> Vec<String> {
    assert_eq!(paths.len(), 6);
    paths
        .iter()
        .zip(FIGURES)
        .map(|(p, stem)| {
            assert!(p.ends_with(format!("{stem}.svg")));
            let s = std::fs::read_to_string(p).unwrap();
            assert!(
                s.starts_with("<svg") || s.starts_with("<?xml"),
                "{}",
                p.display()
            );
            assert!(
                s.contains("<path") || s.contains("<polyline"),
                "{}: no lines",
                p.display()
            );
            s
        })
        .collect()
}

fn full_report() -> (AnalysisReport, CampaignData) {
    let data = campaign(&[
        ("v1", 1e9, 3),
        ("v2", 1e8, 3),
        ("v3", 1e7, 3),
        ("v4", 1e6, 2),
    ]);
    let report = analyze(&data, &options());
    (report, data)
}

#[test]
fn six_figures_from_a_complete_analysis() {
    let (report, data) = full_report();
    assert!(
        report.rate_law.is_some(),
        "synthetic rate law not fitted: {:?}",
        report.notes
    );
    assert!(
        report.asymptote.is_some(),
        "synthetic asymptote missing: {:?}",
        report.notes
    );
    let dir = Out::new("six_figures_from_a_complete_analysis");

    let png_dir = dir.path().join("png");
    let paths = draw_all(&report, &data, &png_dir, Format::Png).unwrap();
    check_pngs(&paths, &png_dir);

    let svg = svgs(&draw_all(&report, &data, &dir.path().join("svg"), Format::Svg).unwrap());
    // Axis labels, with units.
    for (k, labels) in [
        &[
            "time since the start of the job t (ns)",
            "pressure p (MPa)",
            "compression",
            "ensemble mean",
        ][..],
        &["density ρ", "pressure p (MPa)", "zoom", "asymptote"],
        &[
            "density ρ",
            "Δp = p(ρ, v) − p(ρ, v_ref) (MPa)",
            "quasi-static",
        ],
        &[
            "strain rate v (s⁻¹)",
            "p(ρ, v) − p_stat(ρ) (MPa)",
            "ρ = 0.80",
            "ρ = 0.95",
        ],
        &[
            "time since the end of compression t (ns)",
            "pressure p (MPa)",
            "two exp.",
        ],
        &["density ρ", "coordination number k_av", "a + bρ²"],
    ]
    .iter()
    .enumerate()
    {
        for l in *labels {
            assert!(svg[k].contains(l), "{}: no {l:?}", FIGURES[k]);
        }
    }
    // Figure 1 shows v1 by default; nothing is reported missing.
    assert!(svg[0].contains("rate v1"));
    for (k, s) in svg.iter().enumerate() {
        assert!(
            !s.contains("not fitted") && !s.contains("no data"),
            "{}",
            FIGURES[k]
        );
    }

    // Figure 1 of another rate.
    let opts = PlotOptions {
        pressure_time_rate: Some("v3".into()),
        ..PlotOptions::default()
    };
    let paths = draw_all_with(&report, &data, &dir.path().join("v3"), Format::Svg, &opts).unwrap();
    let s = std::fs::read_to_string(&paths[0]).unwrap();
    assert!(s.contains("rate v3"));
}

#[test]
fn names_other_than_v1_to_v5() {
    // Fastest, middle and slowest in figure 2; the slowest is the reference.
    let data = campaign(&[("a", 1e9, 2), ("b", 1e8, 2), ("c", 1e7, 2)]);
    let report = analyze(&data, &options());
    let dir = Out::new("names_other_than_v1_to_v5");
    let svg = svgs(&draw_all(&report, &data, dir.path(), Format::Svg).unwrap());
    assert!(svg[0].contains("rate a "), "fig 1 shows the fastest rate");
    for rate in ["a (v", "b (v", "c (v"] {
        assert!(svg[1].contains(rate), "fig 2 lacks {rate}");
    }
    assert!(svg[2].contains("p(ρ, c)"), "fig 3 against the slowest rate");
}

#[test]
fn degenerate_inputs_still_give_six_files() {
    let dir = Out::new("degenerate_inputs_still_give_six_files");

    // One rate, one job: no Δp, no rate law, no error bands.
    let data = campaign(&[("v1", 1e9, 1)]);
    let report = analyze(&data, &options());
    assert!(report.rate_law.is_none());
    let one = dir.path().join("one");
    check_pngs(&draw_all(&report, &data, &one, Format::Png).unwrap(), &one);
    let svg = svgs(&draw_all(&report, &data, &dir.path().join("one_svg"), Format::Svg).unwrap());
    assert!(svg[0].contains("single run"));
    assert!(svg[2].contains("only one rate"));
    assert!(svg[3].contains("rate law not fitted"));

    // Two rates of which one has no finished job, and a rate with a single job.
    let mut data = campaign(&[("v1", 1e9, 2), ("v2", 1e8, 1), ("v3", 1e7, 0)]);
    data.rates[2].jobs_expected = 4;
    let report = analyze(&data, &options());
    let two = dir.path().join("two");
    assert_eq!(
        draw_all(&report, &data, &two, Format::Png).unwrap().len(),
        6
    );

    // No finished job at all, and a report with nothing in it.
    let data = campaign(&[("v1", 1e9, 0)]);
    let report = analyze(&data, &options());
    let none = dir.path().join("none");
    let svg = svgs(&draw_all(&report, &data, &none, Format::Svg).unwrap());
    assert!(svg[0].contains("no finished job"));
    check_pngs(
        &draw_all(&report, &data, &none, Format::Png).unwrap(),
        &none,
    );

    // Non-finite values in the curves are skipped, not drawn.
    let (mut report, data) = full_report();
    report.densification[0].mean[3] = f64::NAN;
    report.densification[0].sem[4] = f64::INFINITY;
    report.relaxation[1].mean[0] = f64::NAN;
    let nan = dir.path().join("nan");
    check_pngs(&draw_all(&report, &data, &nan, Format::Png).unwrap(), &nan);
}

#[test]
fn smoke_campaign_end_to_end() {
    let dir = Out::new("smoke_campaign_end_to_end");
    let db = dir.path().join("s.sqlite");
    let db = db.to_str().unwrap();
    let sweep = || Command::cargo_bin("sweep").unwrap();
    sweep()
        .args(["run", "sweeps/smoke.json", "--db", db])
        .assert()
        .success();
    sweep()
        .args(["analyze", "--db", db, "--bootstrap", "20"])
        .assert()
        .success();

    let figs = dir.path().join("figs");
    let out = sweep()
        .args(["plot", "--db", db, "--out", figs.to_str().unwrap()])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let printed: Vec<PathBuf> = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(PathBuf::from)
        .collect();
    check_pngs(&printed, &figs);

    // SVG, and figure 1 of a named rate.
    let svg_dir = dir.path().join("svg");
    sweep()
        .args([
            "plot",
            "--db",
            db,
            "--out",
            svg_dir.to_str().unwrap(),
            "--format",
            "svg",
            "--rate",
            "s3",
        ])
        .assert()
        .success();
    let s = std::fs::read_to_string(svg_dir.join("fig1_pressure_time.svg")).unwrap();
    assert!(s.contains("rate s3"));

    // An unknown rate is refused, naming the campaign's rates.
    let err = sweep()
        .args([
            "plot",
            "--db",
            db,
            "--out",
            svg_dir.to_str().unwrap(),
            "--rate",
            "v9",
        ])
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(err).unwrap();
    assert!(err.contains("v9") && err.contains("s1"), "{err}");
}
