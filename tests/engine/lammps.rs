//! Agreement with LAMMPS on the laws the two engines share (issue 13): plain
//! Hertz + Mindlin friction with its Coulomb limit, no damping, no
//! attraction, no bonds. Both engines compress the same initial trees
//! (`sweep structure` writes them as LAMMPS data files) at the same strain
//! per step and time step, from ρ = 0.5 to 0.9; the ensemble pressures at
//! 0.9 must agree within three combined standard errors (the seed scatter
//! at N = 300 is about 12 %, so the test sees a difference of the ensemble
//! pressures beyond about 12 %; the force laws themselves are checked
//! against their closed forms, LAMMPS's by scripts/bench-vs-lammps.sh and
//! sweep's by tests/engine/laws.rs).
//!
//! It needs LAMMPS (`lmp`, Debian's `lammps` package, which `.ci/run`
//! installs). Without it the test fails and says so: it never passes
//! silently.

use std::path::{Path, PathBuf};
use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;

const N: usize = 300;
const SEEDS: u64 = 12;
const STEPS: u32 = 25_000;
const TARGET: f64 = 0.9;

/// The scene of scripts/bench-vs-lammps.sh in SI units (docs/MODEL.md §1-2).
struct Scene {
    d: f64,
    young: f64,
    nu: f64,
    mu: f64,
    mass: f64,
    dt: f64,
    eps: f64,
}

impl Scene {
    fn new() -> Self {
        let (d, young, nu, rho_m, mu) = (10e-9, 382e9, 0.25, 3990.0, 0.5);
        let mass = std::f64::consts::PI / 6.0 * rho_m * d * d * d;
        let t_unit = (mass / (young * d)).sqrt();
        // The side shrinks by the factor (0.5/0.9)^(1/2) in STEPS steps.
        let eps = -((0.5f64 / TARGET).ln() / (2.0 * STEPS as f64)).exp_m1();
        Scene {
            d,
            young,
            nu,
            mu,
            mass,
            dt: 0.04 * t_unit,
            eps,
        }
    }
}

fn lmp() -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|dir| dir.join("lmp"))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "LAMMPS (lmp) is not installed: this test compares sweep with it. \
                 Install Debian's package (apt-get install lammps; .ci/run does)"
            )
        })
}

fn sweep() -> Command {
    Command::cargo_bin("sweep").expect("the sweep binary")
}

fn ok(out: std::process::Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// LAMMPS's pressure (virial, MPa) and density at the end of the compression of seed `seed`.
fn lammps_pressure(lmp: &Path, dir: &Path, scene: &Scene, seed: u64) -> (f64, f64) {
    let data = dir.join(format!("tree-{seed}.data"));
    ok(
        sweep()
            .args(["structure", "--no-hamaker", "--density", "0.5"])
            .args(["--particles", &N.to_string(), "--seed", &seed.to_string()])
            .arg("--out")
            .arg(&data)
            .output()
            .unwrap(),
        "sweep structure",
    );
    let decks = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/lammps");
    let log = dir.join(format!("lammps-{seed}.log"));
    let kt = 4.0 * scene.young / ((2.0 - scene.nu) * (1.0 + scene.nu));
    let trate = (-scene.eps).ln_1p() / scene.dt;
    let var = |name: &str, value: String| ["-var".to_string(), name.to_string(), value];
    let mut cmd = Command::new(lmp);
    cmd.args(["-nocite", "-screen", "none", "-log"])
        .arg(&log)
        .arg("-in")
        .arg(decks.join("in.compress"));
    for (name, value) in [
        ("dt", format!("{:e}", scene.dt)),
        ("m", format!("{:e}", scene.mass)),
        ("d", format!("{:e}", scene.d)),
        ("E", format!("{:e}", scene.young)),
        ("nu", format!("{}", scene.nu)),
        ("kt", format!("{kt:e}")),
        ("mu", format!("{}", scene.mu)),
        ("data", data.display().to_string()),
        (
            "pair",
            decks
                .join("pair-elastic-friction.lmp")
                .display()
                .to_string(),
        ),
        ("skin", format!("{:e}", 0.2 * scene.d)),
        ("trate", format!("{trate:e}")),
        ("steps", STEPS.to_string()),
    ] {
        cmd.args(var(name, value));
    }
    cmd.env("OMP_NUM_THREADS", "1");
    ok(cmd.output().unwrap(), "LAMMPS");
    let text = std::fs::read_to_string(&log).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("FINAL density"))
        .unwrap_or_else(|| panic!("no FINAL line in {}", log.display()));
    let words: Vec<&str> = line.split_whitespace().collect();
    (words[4].parse().unwrap(), words[2].parse().unwrap())
}

/// sweep's contact pressure (total minus kinetic, MPa; LAMMPS's virial has no
/// kinetic part) and density at the end of the compression of seed `seed`.
fn sweep_pressure(dir: &Path, scene: &Scene, seed: u64) -> (f64, f64) {
    let csv = dir.join(format!("sweep-{seed}.csv"));
    ok(
        sweep()
            .args(["simulate", "--no-viscous", "--no-hamaker", "--no-bonds"])
            .args(["--c-h", "0", "--dt-factor", "0.04"])
            .args(["--pre-relax-ns", "0", "--post-relax-ns", "0"])
            .args(["--target-density", &TARGET.to_string()])
            .args(["--strain-per-step", &format!("{:e}", scene.eps)])
            .args(["--particles", &N.to_string(), "--seed", &seed.to_string()])
            .arg("--out")
            .arg(&csv)
            .output()
            .unwrap(),
        "sweep simulate",
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (p, kin, rho) = (
        col("pressure_mpa"),
        col("kinetic_pressure_mpa"),
        col("density"),
    );
    let last: Vec<f64> = lines
        .rfind(|l| l.contains(",compression,"))
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    (last[p] - last[kin], last[rho])
}

fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

#[test]
fn compressed_hertz_mindlin_packings_agree_with_lammps() {
    let lmp = lmp();
    let scene = Scene::new();
    let dir = tempfile::tempdir().unwrap();
    let (mut lammps, mut plain) = (Vec::new(), Vec::new());
    for seed in 1..=SEEDS {
        let (p, rho) = lammps_pressure(&lmp, dir.path(), &scene, seed);
        assert!((rho - TARGET).abs() < 1e-6, "LAMMPS ends at {rho}");
        lammps.push(p);
        let (p, rho) = sweep_pressure(dir.path(), &scene, seed);
        assert!((rho - TARGET).abs() < 1e-12, "sweep ends at {rho}");
        plain.push(p);
    }
    let (ml, sl) = mean_se(&lammps);
    let (mp, sp) = mean_se(&plain);
    eprintln!(
        "p at {TARGET}, N = {N}, {SEEDS} seeds: LAMMPS {ml:.1} ± {sl:.1} MPa, \
         sweep {mp:.1} ± {sp:.1}"
    );
    let combined = (sl * sl + sp * sp).sqrt();
    assert!(
        (mp - ml).abs() <= 3.0 * combined,
        "plain Hertz + Mindlin: sweep {mp:.1} ± {sp:.1} MPa, LAMMPS {ml:.1} ± {sl:.1}: \
         {:.1} combined standard errors apart",
        (mp - ml).abs() / combined
    );
}
