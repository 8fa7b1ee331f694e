//! `sweep simulate` end to end: the real binary, real files.

use assert_cmd::Command;

fn simulate(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("sweep")
        .unwrap()
        .arg("simulate")
        .args(args)
        .output()
        .unwrap()
}

const SHORT: &[&str] = &[
    "--rate",
    "v1",
    "--seed",
    "1",
    "--particles",
    "150",
    "--pre-relax-ns",
    "0.3",
    "--post-relax-ns",
    "0.3",
];

#[test]
fn simulate_reaches_the_target_and_reports_pressures() {
    let out = simulate(SHORT);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("final density: 0.950000"), "{text}");
    for label in [
        "pressure at the end of compression:",
        "pressure at the end of relaxation:",
    ] {
        let line = text.lines().find(|l| l.starts_with(label)).expect(label);
        // "<value> MPa (last block mean <value> MPa)": both finite and positive.
        let numbers: Vec<f64> = line[label.len()..]
            .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
            .filter_map(|w| w.parse().ok())
            .collect();
        assert_eq!(numbers.len(), 2, "{line}");
        let value = numbers[0].min(numbers[1]);
        assert!(value.is_finite() && value > 0.0, "{line}");
    }
    for label in [
        "steps:",
        "wall time:",
        "ns per particle-step",
        "coordination number:",
        "bonds:",
    ] {
        assert!(text.contains(label), "missing {label}: {text}");
    }
}

#[test]
fn same_command_twice_writes_byte_identical_trajectories() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    for path in [&a, &b] {
        let mut args = SHORT.to_vec();
        let p = path.to_str().unwrap();
        args.extend(["--out", p]);
        let out = simulate(&args);
        assert!(out.status.success());
    }
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a.len() > 1000);
    assert_eq!(a, b);
    let text = String::from_utf8(a).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("step,phase,time_ns"));
    let rows = text.lines().count() - 1;
    assert!(rows > 400, "{rows} samples");
    for phase in ["pre_relax", "compression", "post_relax"] {
        assert!(text.contains(phase));
    }
}

#[test]
fn law_switches_change_the_scene() {
    let mut args = SHORT.to_vec();
    args.extend(["--no-hamaker", "--no-bonds", "--no-viscous"]);
    let out = simulate(&args);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("laws elastic+friction"), "{text}");
    assert!(text.contains("bonds: 0"), "{text}");
}

#[test]
fn bad_arguments_get_clear_errors() {
    let out = simulate(&["--rate", "v9"]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--rate") && err.contains("v1") && err.contains("v9"),
        "{err}"
    );

    let out = simulate(&["--strain-per-step", "-1e-7"]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("strain_per_step") && err.contains("-0.0000001"),
        "{err}"
    );

    let out = simulate(&["--rate", "v1", "--dt-factor", "0"]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("dt_factor"), "{err}");
}

/// `--set`'s errors, one table of (setting, what stderr says), through the
/// real binary; a wrong path reads as it does in a spec's axes (one setter,
/// `sweep::path`).
#[test]
fn set_errors_name_the_path_in_the_axes_wording() {
    let cases: &[(&str, &str)] = &[
        (
            "model.material.friction=2",
            "--set model.material.friction=2: unknown parameter path \"model.material.friction\"; \
             nearest known paths: model.material.friction_coefficient",
        ),
        (
            "model.laws.bonds=true",
            "--set model.laws.bonds=true: \"model.laws.bonds\" is a group, not a parameter: \
             name one of its leaves (model.laws.bonds.enabled, ",
        ),
        (
            "particles.count=5",
            "--set particles.count=5: unknown parameter path \"particles.count\"",
        ),
        ("particles", "--set \"particles\": expected PATH=VALUE"),
        (
            "particles=many",
            "--set particles=many: not a valid value for particles",
        ),
    ];
    for (setting, expected) in cases {
        let out = simulate(&["--rate", "v1", "--set", setting]);
        assert!(!out.status.success(), "--set {setting} succeeded");
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(err.contains(expected), "--set {setting}: {err}");
    }
    // The same wrong path in a spec's axes: the same words after its JSON path.
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("axes.json");
    std::fs::write(
        &spec,
        r#"{ "name": "t", "particles": 120, "axes": { "model.material.friction": [2] },
             "rates": [{ "name": "s1", "strain_per_step": 1e-4, "seeds": 1 }] }"#,
    )
    .unwrap();
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["plan", "--no-calibrate", spec.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains(
            "axes[\"model.material.friction\"]: unknown parameter path \"model.material.friction\"; \
             nearest known paths: model.material.friction_coefficient"
        ),
        "{err}"
    );
}
