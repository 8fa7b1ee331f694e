//! Bad sweep specs get errors that name the file, the JSON path, what was
//! expected and what was found; syntax errors give line and column. Each
//! case runs the real binary on a real file.

use assert_cmd::Command;

/// Write `text` as a spec, run `sweep plan` on it, expect failure and every
/// fragment of `expected` in the message.
fn check(text: &str, expected: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.json");
    std::fs::write(&path, text).unwrap();
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["plan", "--no-calibrate"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(!out.status.success(), "accepted: {text}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("bad.json"), "no file name in: {err}");
    for e in expected {
        assert!(err.contains(e), "missing {e:?} in: {err}");
    }
}

const RATES: &str = r#""rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": 2}]"#;

fn spec(body: &str) -> String {
    format!(r#"{{"name": "t", "particles": 200, {body}}}"#)
}

#[test]
fn poisson_ratio_outside_its_range() {
    check(
        &spec(&format!(
            r#""model": {{"material": {{"poisson_ratio": 0.7}}}}, {RATES}"#
        )),
        &["model.material.poisson_ratio", "(-1, 0.5)", "0.7"],
    );
}

#[test]
fn negative_strain() {
    check(
        &spec(
            r#""rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": 2}, {"name": "v2", "strain_per_step": -1e-7, "seeds": 1}]"#,
        ),
        &["rates[1].strain_per_step", "(0, 1e-2)", "-0.0000001"],
    );
}

#[test]
fn target_density_not_above_initial() {
    check(
        &spec(&format!(
            r#""protocol": {{"initial_density": 0.5, "target_density": 0.45}}, {RATES}"#
        )),
        &[
            "protocol.target_density",
            "above initial_density (0.5)",
            "0.45",
        ],
    );
}

#[test]
fn unknown_field() {
    check(
        &spec(&format!(
            r#""model": {{"laws": {{"hamaker": {{"constant": 1e-19}}}}}}, {RATES}"#
        )),
        &[
            "model.laws.hamaker",
            "unknown field `constant`",
            "constant_j",
        ],
    );
}

#[test]
fn unknown_top_level_field() {
    check(
        &spec(&format!(r#""ratez": [], {RATES}"#)),
        &["unknown field `ratez`", "line 1"],
    );
}

#[test]
fn wrong_type() {
    check(
        &spec(r#""rates": [{"name": "v1", "strain_per_step": "fast", "seeds": 2}]"#),
        &[
            "rates[0].strain_per_step",
            "must be a number",
            "got string \"fast\"",
        ],
    );
}

#[test]
fn syntax_error_gives_line_and_column() {
    check(
        "{\n  \"name\": \"t\",\n  \"particles\": 200,,\n}",
        &["line 3, column 20", "key must be a string"],
    );
}

#[test]
fn missing_field() {
    check(
        r#"{"name": "t", "rates": []}"#,
        &["missing field `particles`"],
    );
}

#[test]
fn no_rates_and_zero_seeds_and_duplicates() {
    check(&spec(r#""rates": []"#), &["rates", "at least one rate"]);
    check(
        &spec(r#""rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": 0}]"#),
        &["rates[0].seeds", "got 0"],
    );
    check(
        &spec(r#""rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": [3, 4, 3]}]"#),
        &["rates[0].seeds[2]", "unique", "3 twice"],
    );
    check(
        &spec(
            r#""rates": [{"name": "v1", "strain_per_step": 1e-5, "seeds": 1}, {"name": "v1", "strain_per_step": 1e-6, "seeds": 1}]"#,
        ),
        &["rates[1].name", "unique", "\"v1\""],
    );
    check(
        &spec(r#""rates": [{"name": "v1", "seeds": 1}]"#),
        &["rates[0]", "strain_per_step or strain_rate_per_s"],
    );
}

#[test]
fn too_few_particles_for_the_cell() {
    check(
        &format!(r#"{{"name": "t", "particles": 10, {RATES}}}"#),
        &["rates[0]", "twice the neighbour range"],
    );
}

#[test]
fn missing_file() {
    let out = Command::cargo_bin("sweep")
        .unwrap()
        .args(["plan", "sweeps/does-not-exist.json"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("sweeps/does-not-exist.json") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn shipped_specs_are_valid() {
    // Every spec under sweeps/ plans; those whose size the README quotes plan
    // to that many jobs.
    let quoted = [
        ("paper.json", "291 jobs"),
        ("study.json", "32 jobs"),
        ("calibration.json", "136 jobs"),
        ("paper-100x.json", "29100 jobs"),
    ];
    let mut specs: Vec<_> = std::fs::read_dir("sweeps")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 3, "{specs:?}");
    for spec in &specs {
        let out = Command::cargo_bin("sweep")
            .unwrap()
            .args(["plan", "--no-calibrate"])
            .arg(spec)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            spec.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let name = spec.file_name().unwrap().to_str().unwrap();
        if let Some((_, jobs)) = quoted.iter().find(|(f, _)| *f == name) {
            assert!(text.contains(jobs), "{name}: {text}");
        }
    }
}

/// Issue 15: the numbers a new user tried, each refused with its path and
/// the reason before anything runs (1e300 ns used to hang `plan`, or to be
/// planned as a job without relaxation).
#[test]
fn absurd_numbers_are_refused_before_anything_runs() {
    let cases: [(&str, &[&str]); 9] = [
        (
            r#""protocol": {"pre_relax_ns": 1e300}"#,
            &["protocol.pre_relax_ns", "at most 1e12 steps", "got 1e300"],
        ),
        (
            r#""protocol": {"post_relax_ns": 1e300}"#,
            &["protocol.post_relax_ns", "at most 1e12 steps"],
        ),
        (
            r#""model": {"material": {"young_modulus_gpa": 1e300}}"#,
            &["model.material.young_modulus_gpa", "[1e-3, 1e4]"],
        ),
        (
            r#""model": {"material": {"diameter_nm": 1e300}}"#,
            &["model.material.diameter_nm", "[0.1, 1e6]"],
        ),
        (
            r#""model": {"material": {"density_kg_m3": 1e300}}"#,
            &["model.material.density_kg_m3", "[10, 1e5]"],
        ),
        (
            r#""model": {"laws": {"hamaker": {"constant_j": 1e-10}}}"#,
            &["model.laws.hamaker.constant_j", "[0, 1e-17]"],
        ),
        (
            r#""protocol": {"sampling": {"density_step": 1e-300}}"#,
            &["protocol.sampling.density_step", "[1e-6, 0.1]"],
        ),
        (
            r#""protocol": {"pre_relax_ns": 1e4, "sampling": {"pre_relax_interval_ns": 1e-6}}"#,
            &[
                "protocol.sampling.pre_relax_interval_ns",
                "at most 1e6 samples",
            ],
        ),
        (
            r#""protocol": {"post_relax_ns": 1e8}, "model": {"material": {"young_modulus_gpa": 1e4}}"#,
            &["protocol.post_relax_ns", "at most 1e12 steps"],
        ),
    ];
    for (body, expected) in cases {
        check(&spec(&format!("{body}, {RATES}")), expected);
    }
    // A strain so small that the compression could not end.
    check(
        &spec(r#""rates": [{"name": "slow", "strain_per_step": 1e-14, "seeds": 1}]"#),
        &["strain_per_step", "at most 1e12 steps"],
    );
}
