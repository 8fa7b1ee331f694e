//! Initial structures from files (issue 17): `sweep structure` writes a
//! LAMMPS data file or a CSV, `simulate --init` and a spec's
//! `protocol.initial_structure: {"file": …}` read them back bit for bit; bad
//! files are refused with the file and the line; the content, not the path,
//! is part of the job's identity.

use std::path::Path;

use crate::common::cli::{count, fails, samples_hash, succeeds};
use sweep::engine::contact::Coefficients;
use sweep::engine::init;
use sweep::engine::params::{InitialStructure, JobParams, StructureFile};
use sweep::engine::schedule::side_for_density;
use sweep::structure_io;

const N: usize = 120;

fn job(seed: u64) -> JobParams {
    let mut j = JobParams::study(1e-4, seed);
    j.particles = N;
    j
}

/// The tree the engine grows for `seed`.
fn grown(job: &JobParams) -> (Vec<f64>, Vec<f64>, f64) {
    let c = Coefficients::new(&job.model);
    let side = side_for_density(job.particles, job.protocol.initial_density);
    let (x, y) = init::build(
        &job.protocol.initial_structure,
        job.particles,
        side,
        1.0 - c.equilibrium_overlap(),
        job.seed,
    )
    .unwrap();
    (x, y, side)
}

type Writer =
    fn(&mut dyn std::io::Write, &JobParams, &[f64], &[f64], f64, &str) -> std::io::Result<()>;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn both_formats_round_trip_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 1..=20 {
        let j = job(seed);
        let (x, y, side) = grown(&j);
        let writers: [(&str, Writer); 2] = [
            ("a.data", structure_io::write_lammps_data),
            ("a.csv", structure_io::write_csv),
        ];
        for (name, write) in writers {
            let path = dir.path().join(name);
            let mut bytes = Vec::new();
            write(&mut bytes, &j, &x, &y, side, "test").unwrap();
            std::fs::write(&path, &bytes).unwrap();
            let loaded = structure_io::read(&path, &j, Some(N)).unwrap();
            let s = &loaded.structure;
            assert_eq!(s.side.to_bits(), side.to_bits(), "{name} seed {seed}");
            assert_eq!(bits(&s.x), bits(&x), "{name} seed {seed}");
            assert_eq!(bits(&s.y), bits(&y), "{name} seed {seed}");
            // Written again: the same bytes.
            let mut again = Vec::new();
            write(&mut again, &j, &s.x, &s.y, s.side, "test").unwrap();
            assert_eq!(again, bytes, "{name} seed {seed}");
            assert_eq!(loaded.blake3, blake3::hash(&bytes).to_hex().to_string());
            // The tree's neighbours sit at the equilibrium overlap, well
            // under the bound.
            assert!(loaded.max_overlap_d < 1e-2, "{}", loaded.max_overlap_d);
        }
    }
}

/// A valid LAMMPS data file of seed 1 as text, and its lines.
fn lammps_text(j: &JobParams) -> String {
    let (x, y, side) = grown(j);
    let mut bytes = Vec::new();
    structure_io::write_lammps_data(&mut bytes, j, &x, &y, side, "test").unwrap();
    String::from_utf8(bytes).unwrap()
}

fn csv_text(j: &JobParams) -> String {
    let (x, y, side) = grown(j);
    let mut bytes = Vec::new();
    structure_io::write_csv(&mut bytes, j, &x, &y, side, "test").unwrap();
    String::from_utf8(bytes).unwrap()
}

/// `text` with line `line` (1-based) replaced by `f(line text)`.
fn edit(text: &str, line: usize, f: impl Fn(&str) -> String) -> String {
    text.lines()
        .enumerate()
        .map(|(k, l)| if k + 1 == line { f(l) } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// The 1-based line of the first line starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines().position(|l| l.starts_with(prefix)).unwrap() + 1
}

fn words_replaced(line: &str, at: usize, value: &str) -> String {
    let mut w: Vec<String> = line.split_whitespace().map(String::from).collect();
    w[at] = value.to_string();
    w.join(" ")
}

#[test]
fn bad_lammps_files_are_refused_naming_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let j = job(1);
    let good = lammps_text(&j);
    let first_atom = line_of(&good, "1 1 ");
    let second_atom = first_atom + 1;
    let side_m: f64 = good
        .lines()
        .nth(line_of(&good, "0 ") - 1)
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let cases: Vec<(&str, String, usize, &str)> = vec![
        (
            "outside",
            edit(&good, first_atom, |l| {
                words_replaced(l, 4, &format!("{:e}", side_m * 1.01))
            }),
            first_atom,
            "outside the cell",
        ),
        (
            "negative",
            edit(&good, first_atom, |l| words_replaced(l, 5, "-1e-9")),
            first_atom,
            "outside the cell",
        ),
        (
            "diameter",
            edit(&good, second_atom, |l| words_replaced(l, 2, "1.2e-8")),
            second_atom,
            "diameter 1.2e-8 m",
        ),
        (
            "density",
            edit(&good, second_atom, |l| words_replaced(l, 3, "2500")),
            second_atom,
            "density 2500",
        ),
        (
            "z",
            edit(&good, second_atom, |l| words_replaced(l, 6, "1e-9")),
            second_atom,
            "plane z = 0",
        ),
        (
            "number",
            edit(&good, second_atom, |l| words_replaced(l, 4, "1.0x")),
            second_atom,
            "x: expected a number",
        ),
        (
            "columns",
            edit(&good, second_atom, |l| {
                l.split_whitespace().take(5).collect::<Vec<_>>().join(" ")
            }),
            second_atom,
            "5 columns",
        ),
        (
            "duplicate",
            edit(&good, second_atom, |l| words_replaced(l, 0, "1")),
            second_atom,
            "atom id 1 again",
        ),
        (
            "count",
            edit(&good, line_of(&good, "120 atoms"), |_| "121 atoms".into()),
            line_of(&good, "Atoms"),
            "120 atoms in the Atoms section, the header says 121",
        ),
        (
            "square",
            edit(&good, line_of(&good, "0 ") + 1, |l| {
                words_replaced(l, 1, &format!("{:e}", side_m * 1.1))
            }),
            line_of(&good, "0 "),
            "square",
        ),
        (
            "style",
            edit(&good, line_of(&good, "Atoms"), |_| "Atoms # atomic".into()),
            line_of(&good, "Atoms"),
            "atom_style sphere",
        ),
        (
            "overlap",
            edit(&good, second_atom, |_| {
                let first: Vec<&str> = good
                    .lines()
                    .nth(first_atom - 1)
                    .unwrap()
                    .split_whitespace()
                    .collect();
                let x: f64 = first[4].parse().unwrap();
                let shift = if x + 0.3e-8 < side_m { 0.3e-8 } else { -0.3e-8 };
                format!("2 1 1e-8 3990 {:e} {} 0", x + shift, first[5])
            }),
            second_atom,
            "overlap by 0.7000 d",
        ),
    ];
    for (name, text, line, needle) in cases {
        let path = dir.path().join(format!("{name}.data"));
        std::fs::write(&path, text).unwrap();
        let e = structure_io::read(&path, &j, Some(N)).unwrap_err();
        assert_eq!(e.line, line, "{name}: {e}");
        let shown = e.to_string();
        assert!(
            shown.starts_with(&format!("{}:{line}: ", path.display())) && shown.contains(needle),
            "{name}: {shown}"
        );
    }
    // N other than the job's: the file as a whole.
    let path = dir.path().join("good.data");
    std::fs::write(&path, &good).unwrap();
    let e = structure_io::read(&path, &j, Some(100)).unwrap_err();
    assert!(
        e.to_string()
            .contains("it holds 120 particles, the job has 100"),
        "{e}"
    );
    // The binary says the same, after --init.
    let e = fails(&[
        "simulate",
        "--rate",
        "v1",
        "--particles",
        "100",
        "--init",
        path.to_str().unwrap(),
    ]);
    assert!(
        e.contains("--init ") && e.contains("good.data: it holds 120 particles"),
        "{e}"
    );
}

#[test]
fn bad_csv_files_are_refused_naming_the_file_and_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let j = job(1);
    let good = csv_text(&j);
    let header = line_of(&good, "x_nm");
    let first = header + 1;
    let side_line = line_of(&good, "# side_nm");
    let cases: Vec<(&str, String, usize, &str)> = vec![
        (
            "no-side",
            edit(&good, side_line, |_| "# a comment".into()),
            0,
            "no cell side",
        ),
        (
            "bad-side",
            edit(&good, side_line, |_| "# side_nm = -3".into()),
            side_line,
            "side_nm: expected a positive number",
        ),
        (
            "header",
            edit(&good, header, |_| "x,y".into()),
            header,
            "expected the header x_nm,y_nm",
        ),
        (
            "number",
            edit(&good, first, |_| "1.5,abc".into()),
            first,
            "y_nm: expected a number",
        ),
        (
            "columns",
            edit(&good, first, |_| "1.5".into()),
            first,
            "expected x_nm,y_nm",
        ),
        (
            "outside",
            edit(&good, first, |_| "1e6,5".into()),
            first,
            "outside the cell",
        ),
        (
            "overlap",
            edit(&good, first + 1, |_| {
                let v: Vec<f64> = good
                    .lines()
                    .nth(first - 1)
                    .unwrap()
                    .split(',')
                    .map(|w| w.parse().unwrap())
                    .collect();
                let shift = if v[0] > 20.0 { -2.0 } else { 2.0 };
                format!("{},{}", v[0] + shift, v[1])
            }),
            first + 1,
            "overlap by 0.8000 d",
        ),
    ];
    for (name, text, line, needle) in cases {
        let path = dir.path().join(format!("{name}.csv"));
        std::fs::write(&path, text).unwrap();
        let e = structure_io::read(&path, &j, Some(N)).unwrap_err();
        assert_eq!(e.line, line, "{name}: {e}");
        assert!(e.to_string().contains(needle), "{name}: {e}");
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{name}: {e}"
        );
    }
}

/// `sweep structure` of seed 4 (N = 120, the jobs of `simulate`) in `format`, into `dir`.
fn export_seed4(dir: &Path, format: &str) -> std::path::PathBuf {
    let file = dir.join(format!("seed4.{format}"));
    succeeds(&[
        "structure",
        "--seed",
        "4",
        "--particles",
        "120",
        "--format",
        format,
        "--out",
        file.to_str().unwrap(),
    ]);
    file
}

/// The trajectory of `sweep simulate` with the given extra arguments.
fn simulate(dir: &Path, name: &str, extra: &[&str]) -> String {
    let out = dir.join(name);
    let mut args = vec![
        "simulate",
        "--strain-per-step",
        "1e-4",
        "--particles",
        "120",
        "--seed",
        "4",
        "--pre-relax-ns",
        "0.05",
        "--post-relax-ns",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    succeeds(&args);
    std::fs::read_to_string(out).unwrap()
}

/// A LAMMPS data file's first line is a title of free text, and a CSV may
/// open with any comments: the format comes from the whole header, so every
/// title reads back the same structure (a LAMMPS title beginning with `#`
/// was once taken for a CSV).
#[test]
fn titles_of_every_kind_leave_the_format_and_the_structure_alone() {
    let dir = tempfile::tempdir().unwrap();
    let j = job(1);
    let (x, y, side) = grown(&j);
    let check = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let loaded = structure_io::read(&path, &j, Some(N))
            .unwrap_or_else(|e| panic!("{name}: {e}\n{}", &text[..200]));
        let s = &loaded.structure;
        assert_eq!(s.side.to_bits(), side.to_bits(), "{name}");
        assert_eq!(bits(&s.x), bits(&x), "{name}");
        assert_eq!(bits(&s.y), bits(&y), "{name}");
    };
    let lammps = lammps_text(&j);
    let titles = [
        "# written by hand",
        "#",
        "x_nm,y_nm",
        "# side_nm = 3",
        "120 atoms",
        "Atoms",
        "0 5 xlo xhi",
        "",
        "   ",
        "Alumina, 10 nm — tree of seed 1",
    ];
    for (k, title) in titles.iter().enumerate() {
        check(
            &format!("t{k}.data"),
            &edit(&lammps, 1, |_| title.to_string()),
        );
    }
    // A CSV's comments may say anything, LAMMPS's words included.
    let csv = csv_text(&j);
    for (k, title) in titles.iter().enumerate() {
        let text = format!("# {title}\n# 120 atoms\n#Atoms\n{csv}");
        check(&format!("t{k}.csv"), &text);
        check(
            &format!("u{k}.csv"),
            &edit(&csv, 1, |_| format!("#{title}")),
        );
    }
    // The user's case through the binary: `simulate --init` of a LAMMPS
    // file whose title begins with `#` is the job grown from the seed.
    let file = export_seed4(dir.path(), "lammps");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, edit(&text, 1, |_| "# my structure".into())).unwrap();
    let imported = simulate(dir.path(), "hash.csv", &["--init", file.to_str().unwrap()]);
    assert_eq!(imported, simulate(dir.path(), "grown.csv", &[]));
}

#[test]
fn simulate_from_an_exported_structure_is_the_same_job_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let grown = simulate(dir.path(), "grown.csv", &[]);
    for format in ["lammps", "csv"] {
        let file = export_seed4(dir.path(), format);
        let imported = simulate(
            dir.path(),
            &format!("from-{format}.csv"),
            &["--init", file.to_str().unwrap()],
        );
        assert_eq!(imported, grown, "{format}");
    }
}

#[test]
fn a_spec_reads_one_file_per_seed_and_its_content_is_the_identity() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("structures")).unwrap();
    for seed in [1, 2] {
        succeeds(&[
            "structure",
            "--seed",
            &seed.to_string(),
            "--particles",
            "120",
            "--out",
            d.join(format!("structures/seed-{seed}.data"))
                .to_str()
                .unwrap(),
        ]);
    }
    let spec = |name: &str, structure: serde_json::Value| {
        let text = serde_json::json!({
            "name": name,
            "particles": 120,
            "protocol": {
                "initial_structure": structure,
                "pre_relax_ns": 0.05, "post_relax_ns": 0.05,
                "sampling": { "density_step": 0.01 }
            },
            "rates": [{ "name": "r", "strain_per_step": 1e-4, "seeds": 2 }]
        });
        let path = d.join(format!("{name}.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&text).unwrap()).unwrap();
        path
    };
    let from_files = spec(
        "files",
        serde_json::json!({ "file": d.join("structures/seed-{seed}.data").to_str().unwrap() }),
    );
    let grown = spec("grown", serde_json::json!("tree"));
    let db_files = d.join("files.sqlite");
    let db_grown = d.join("grown.sqlite");
    succeeds(&[
        "run",
        from_files.to_str().unwrap(),
        "--db",
        db_files.to_str().unwrap(),
    ]);
    succeeds(&[
        "run",
        grown.to_str().unwrap(),
        "--db",
        db_grown.to_str().unwrap(),
    ]);
    assert_eq!(
        count(&db_files, "SELECT COUNT(*) FROM jobs WHERE status = 'done'"),
        2
    );
    // The jobs from the files are other jobs (their identity holds the file's
    // hash) with the same trajectories, bit for bit.
    let ids = |db: &Path| -> Vec<String> {
        rusqlite::Connection::open(db)
            .unwrap()
            .prepare("SELECT id FROM jobs ORDER BY seed")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    assert_ne!(ids(&db_files), ids(&db_grown));
    let strip_ids = |db: &Path| {
        let conn = rusqlite::Connection::open(db).unwrap();
        conn.execute_batch(
            "PRAGMA foreign_keys = OFF;
             UPDATE samples SET job_id = (SELECT seed FROM jobs WHERE jobs.id = samples.job_id);",
        )
        .unwrap();
        samples_hash(db)
    };
    assert_eq!(strip_ids(&db_files), strip_ids(&db_grown));

    // The same content at another path: the same jobs. Another content: new ones.
    let j1 = {
        let mut j = job(1);
        j.strain_per_step = 1e-4;
        j.protocol.initial_structure = InitialStructure::File(StructureFile {
            path: d.join("structures/seed-1.data").display().to_string(),
            ..Default::default()
        });
        j
    };
    let id_of = |j: &JobParams| {
        let mut j = j.clone();
        structure_io::load(&mut j).unwrap();
        sweep::engine::ValidParams::new(j)
            .unwrap()
            .job_id()
            .to_string()
    };
    let copy = d.join("elsewhere.data");
    std::fs::copy(d.join("structures/seed-1.data"), &copy).unwrap();
    let mut moved = j1.clone();
    moved.protocol.initial_structure = InitialStructure::File(StructureFile {
        path: copy.display().to_string(),
        ..Default::default()
    });
    assert_eq!(id_of(&moved), id_of(&j1));
    let text = std::fs::read_to_string(&copy).unwrap();
    std::fs::write(&copy, text.replacen("(SI units)", "(SI units, edited)", 1)).unwrap();
    assert_ne!(id_of(&moved), id_of(&j1));

    // A bad file in a spec: the spec, the field, the structure file and its line.
    let bad = d.join("structures/seed-2.data");
    let text = std::fs::read_to_string(&bad).unwrap();
    let atom = line_of(&text, "3 1 ");
    std::fs::write(&bad, edit(&text, atom, |l| words_replaced(l, 2, "2e-8"))).unwrap();
    let e = fails(&["plan", from_files.to_str().unwrap()]);
    assert!(
        e.contains("files.json")
            && e.contains("protocol.initial_structure.file")
            && e.contains(&format!("seed-2.data:{atom}: diameter 2e-8 m")),
        "{e}"
    );
}
