//! `sweep snapshot` (issue 17, first part): a finished job's final state from
//! its last checkpoint, exported as a LAMMPS dump, extended XYZ and CSV, on a
//! real campaign database; checked against what the database says of the
//! same state (cell side, particle count, the ledger's kinetic energy).

use crate::common;
use crate::common::cli::{fails, succeeds};
use rusqlite::Connection;

/// Numbers of a whitespace- or comma-separated line.
fn numbers(line: &str) -> Vec<f64> {
    line.split([' ', ','])
        .filter(|w| !w.is_empty())
        .map(|w| w.parse::<f64>().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn the_final_state_of_a_job_exports_to_dump_xyz_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.sqlite");
    let db_s = db.to_str().unwrap();
    succeeds(&["run", "sweeps/smoke.json", "--db", db_s]);
    let conn = Connection::open(&db).unwrap();
    let (id, side_nm, kinetic_zj, step): (String, f64, f64, i64) = conn
        .query_row(
            "SELECT j.id, s.side_nm, s.held_kinetic_zj, s.step FROM jobs j
             JOIN campaign_jobs cj ON cj.job_id = j.id
             JOIN samples s ON s.job_id = j.id
             WHERE cj.rate = 's1' AND j.seed = 1 ORDER BY s.step DESC LIMIT 1",
            [],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)),
        )
        .unwrap();
    let checkpoint_step: i64 = conn
        .query_row(
            "SELECT step FROM checkpoints WHERE job_id = ?1",
            [&id],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(
        step, checkpoint_step,
        "the last sample is at the final state"
    );

    // LAMMPS dump, selected by rate and seed.
    let dump = dir.path().join("final.dump");
    succeeds(&[
        "snapshot",
        "--db",
        db_s,
        "--rate",
        "s1",
        "--seed",
        "1",
        "--format",
        "dump",
        "--out",
        dump.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&dump).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "ITEM: TIMESTEP");
    assert_eq!(lines[1].parse::<i64>().unwrap(), step);
    assert_eq!(lines[3], "120");
    let side_m = numbers(lines[5])[1];
    assert!(
        (side_m * 1e9 - side_nm).abs() <= 1e-12 * side_nm,
        "{side_m} m vs {side_nm} nm"
    );
    let columns: Vec<&str> = lines[8].split_whitespace().skip(2).collect();
    assert_eq!(columns.len(), 19, "{columns:?}");
    let col = |name: &str| columns.iter().position(|c| *c == name).unwrap();
    let atoms: Vec<Vec<f64>> = lines[9..].iter().map(|l| numbers(l)).collect();
    assert_eq!(atoms.len(), 120);
    let mut ids: Vec<i64> = atoms.iter().map(|a| a[col("id")] as i64).collect();
    ids.sort();
    assert_eq!(ids, (1..=120).collect::<Vec<_>>());
    for a in &atoms {
        for c in ["x", "y"] {
            assert!(
                (0.0..side_m).contains(&a[col(c)]),
                "{c} = {} outside [0, {side_m})",
                a[col(c)]
            );
        }
    }
    // The kinetic energy of the exported velocities, from the exported mass
    // and radius, is the ledger's (translation + rotation, J = m d²/10).
    let kinetic: f64 = atoms
        .iter()
        .map(|a| {
            let (m, r) = (a[col("mass")], a[col("radius")]);
            let (vx, vy, w) = (a[col("vx")], a[col("vy")], a[col("omegaz")]);
            0.5 * m * (vx * vx + vy * vy) + 0.5 * (0.1 * m * 4.0 * r * r) * w * w
        })
        .sum();
    assert!(
        (kinetic * 1e21 - kinetic_zj).abs() <= 1e-9 * kinetic_zj,
        "exported {} zJ, ledger {kinetic_zj} zJ",
        kinetic * 1e21
    );
    // Forces: the state is relaxed, but not free of them.
    assert!(atoms.iter().any(|a| a[col("fx")] != 0.0));

    // Extended XYZ, selected by a prefix of the id: the same particles in nm.
    let (xyz, err) = succeeds(&[
        "snapshot",
        "--db",
        db_s,
        "--job",
        &id[..10],
        "--format",
        "xyz",
    ]);
    assert!(err.contains("120 particles"), "{err}");
    let xyz: Vec<&str> = xyz.lines().collect();
    assert_eq!(xyz[0], "120");
    let lattice = xyz[1].split("Lattice=\"").nth(1).unwrap();
    let l = numbers(lattice.split('"').next().unwrap());
    assert!(
        (l[0] - side_nm).abs() <= 1e-12 * side_nm && l[4] == l[0],
        "{lattice}"
    );
    assert!(xyz[1].contains("pbc=\"T T F\""), "{}", xyz[1]);
    assert_eq!(xyz.len(), 122);
    let first = numbers(xyz[2].split_once(' ').unwrap().1);
    assert!((first[0] - atoms[0][col("x")] * 1e9).abs() <= 1e-12 * side_nm);
    assert!((first[3] - atoms[0][col("vx")]).abs() <= 1e-15 + 1e-12 * first[3].abs());

    // CSV: the same rows, units in the names.
    let (csv, _) = succeeds(&["snapshot", "--db", db_s, "--job", &id, "--format", "csv"]);
    let csv: Vec<&str> = csv.lines().collect();
    assert_eq!(
        csv[0],
        "id,x_nm,y_nm,image_x,image_y,vx_m_s,vy_m_s,omega_rad_s,fx_nn,fy_nn"
    );
    assert_eq!(csv.len(), 121);
    let row = numbers(csv[1]);
    assert_eq!(row[0], 1.0);
    assert!((row[1] - first[0]).abs() <= 1e-12 * side_nm);
    assert!((row[8] - atoms[0][col("fx")] * 1e9).abs() <= 1e-12 * row[8].abs().max(1e-30));

    // Clear errors: no such job, an ambiguous choice, no job given.
    let err = fails(&["snapshot", "--db", db_s, "--job", "zzzz"]);
    assert!(err.contains("no job matches --job zzzz"), "{err}");
    let err = fails(&["snapshot", "--db", db_s, "--job", ""]);
    assert!(err.contains("matches 8 jobs"), "{err}");
    let err = fails(&["snapshot", "--db", db_s]);
    assert!(err.contains("give the job"), "{err}");
}

/// sweeps/smoke.json with snapshots: every phase end, four densities and
/// log-spaced relaxation times; written into `dir`.
fn smoke_with_snapshots(dir: &std::path::Path) -> std::path::PathBuf {
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("sweeps/smoke.json").unwrap()).unwrap();
    spec["name"] = "smoke-snapshots".into();
    spec["snapshots"] = serde_json::json!({
        "phase_ends": true,
        "densities": [0.6, 0.7, 0.8, 0.9],
        "relaxation": { "first_ns": 0.01, "per_decade": 2 }
    });
    let path = dir.join("smoke-snapshots.json");
    std::fs::write(&path, serde_json::to_string_pretty(&spec).unwrap()).unwrap();
    path
}

/// BLAKE3 of every snapshot row (job, step, phase, label, density by bits,
/// time by bits, state bytes), in (job, step) order, and the row count.
fn snapshots_hash(db: &std::path::Path) -> (String, usize) {
    let conn = Connection::open(db).unwrap();
    let mut st = conn
        .prepare(
            "SELECT job_id, step, phase, label, density, time_ns, particles, state
             FROM snapshots ORDER BY job_id, step",
        )
        .unwrap();
    let mut rows = st.query([]).unwrap();
    let mut h = blake3::Hasher::new();
    let mut n = 0;
    while let Some(r) = rows.next().unwrap() {
        h.update(r.get::<_, String>(0).unwrap().as_bytes());
        h.update(&r.get::<_, i64>(1).unwrap().to_le_bytes());
        h.update(r.get::<_, String>(2).unwrap().as_bytes());
        h.update(r.get::<_, String>(3).unwrap().as_bytes());
        h.update(&r.get::<_, f64>(4).unwrap().to_bits().to_le_bytes());
        h.update(&r.get::<_, f64>(5).unwrap().to_bits().to_le_bytes());
        h.update(&r.get::<_, i64>(6).unwrap().to_le_bytes());
        h.update(&r.get::<_, Vec<u8>>(7).unwrap());
        n += 1;
    }
    (h.finalize().to_hex().to_string(), n)
}

#[test]
fn a_job_records_its_snapshots_at_phase_ends_densities_and_relaxation_times() {
    let dir = tempfile::tempdir().unwrap();
    let spec = smoke_with_snapshots(dir.path());
    let db = dir.path().join("snap.sqlite");
    let db_s = db.to_str().unwrap();
    succeeds(&["run", spec.to_str().unwrap(), "--db", db_s]);
    let conn = Connection::open(&db).unwrap();
    let id: String = conn
        .query_row(
            "SELECT j.id FROM jobs j JOIN campaign_jobs cj ON cj.job_id = j.id
             WHERE cj.rate = 's2' AND j.seed = 2",
            [],
            |r| r.get(0),
        )
        .unwrap();
    let rows: Vec<(i64, String, String, f64)> = conn
        .prepare(
            "SELECT step, phase, label, density FROM snapshots WHERE job_id = ?1 ORDER BY step",
        )
        .unwrap()
        .query_map([&id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let labels: Vec<&str> = rows.iter().map(|r| r.2.as_str()).collect();
    // The start, the pre-relaxation's end, four densities, the compression's
    // end, then t = 0.01, 0.0316, 0.1, 0.316 ns and the end (0.5 ns, also
    // the post-relaxation's end).
    assert_eq!(labels.len(), 12, "{labels:?}");
    assert_eq!(labels[0], "start");
    assert_eq!(labels[1], "end of pre_relax");
    assert_eq!(&labels[2..6], ["rho=0.6", "rho=0.7", "rho=0.8", "rho=0.9"]);
    assert_eq!(labels[6], "end of compression");
    assert_eq!(
        &labels[7..11],
        ["t=0.01 ns", "t=0.03162 ns", "t=0.1 ns", "t=0.3162 ns"]
    );
    assert!(labels[11].contains("end of post_relax"), "{labels:?}");
    assert_eq!(rows[0].1, "pre_relax");
    assert_eq!(rows[11].1, "done");
    for (k, rho) in [(2, 0.6), (3, 0.7), (4, 0.8), (5, 0.9)] {
        // The first step at or past the density: above it by less than one
        // step's growth (2ε = 8e-5 of it at s2).
        let d = rows[k].3;
        assert!(d >= rho && d < rho * (1.0 + 1e-4), "{}: {d}", labels[k]);
    }
    assert!((rows[6].3 - 0.95).abs() < 1e-12, "{}", rows[6].3);
    // The last snapshot is the final state: the final checkpoint's bytes.
    let (last_state, checkpoint): (Vec<u8>, Vec<u8>) = conn
        .query_row(
            "SELECT s.state, c.bytes FROM snapshots s JOIN checkpoints c ON c.job_id = s.job_id
             WHERE s.job_id = ?1 ORDER BY s.step DESC LIMIT 1",
            [&id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    assert_eq!(last_state, checkpoint);
    // Every job has the same twelve points.
    let per_job: Vec<i64> = conn
        .prepare("SELECT COUNT(*) FROM snapshots GROUP BY job_id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(per_job, vec![12; 8]);

    // --list, and an export by label whose cell is the recorded density.
    let (list, _) = succeeds(&["snapshot", "--db", db_s, "--job", &id[..10], "--list"]);
    assert!(
        list.contains("12 snapshot(s)") && list.contains("rho=0.8"),
        "{list}"
    );
    let (xyz, err) = succeeds(&["snapshot", "--db", db_s, "--job", &id, "--point", "rho=0.8"]);
    assert!(err.contains("snapshot \"rho=0.8\""), "{err}");
    let lattice = xyz.lines().nth(1).unwrap();
    let side_nm = numbers(
        lattice
            .split("Lattice=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap(),
    )[0];
    let density = 120.0 * std::f64::consts::PI / 4.0 * 100.0 / (side_nm * side_nm);
    assert!(
        (density - rows[4].3).abs() < 1e-12,
        "{density} vs {}",
        rows[4].3
    );
    // By index, and every frame in one file.
    let (by_index, _) = succeeds(&["snapshot", "--db", db_s, "--job", &id, "--point", "4"]);
    assert_eq!(by_index, xyz);
    let (all, _) = succeeds(&["snapshot", "--db", db_s, "--job", &id, "--point", "all"]);
    assert_eq!(all.lines().filter(|l| *l == "120").count(), 12);
    // Every recorded snapshot as a frame of a GIF, and one as a PNG.
    let gif = dir.path().join("job.gif");
    let (_, err) = succeeds(&[
        "snapshot",
        "--db",
        db_s,
        "--job",
        &id,
        "--gif",
        gif.to_str().unwrap(),
        "--size",
        "300",
    ]);
    assert!(err.contains("12 frame(s) to"), "{err}");
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let mut frames = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 12);
    let e = fails(&[
        "snapshot", "--db", db_s, "--job", &id, "--point", "all", "--png", "x.png",
    ]);
    assert!(
        e.contains("--png draws one state, --point all gives 12 frames"),
        "{e}"
    );
    // A point that does not exist names the ones that do.
    let e = fails(&[
        "snapshot", "--db", db_s, "--job", &id, "--point", "rho=0.85",
    ]);
    assert!(
        e.contains("no snapshot \"rho=0.85\"") && e.contains("4 \"rho=0.8\""),
        "{e}"
    );
    let e = fails(&[
        "snapshot", "--db", db_s, "--job", &id, "--point", "all", "--format", "csv",
    ]);
    assert!(e.contains("12 frames do not fit one CSV table"), "{e}");

    // Recording snapshots changes no trajectory: the same jobs without them
    // have the same samples, bit for bit.
    let plain = dir.path().join("plain.sqlite");
    succeeds(&["run", "sweeps/smoke.json", "--db", plain.to_str().unwrap()]);
    assert_eq!(
        common::cli::samples_hash(&plain),
        common::cli::samples_hash(&db)
    );
}

#[test]
fn snapshots_of_a_job_killed_and_resumed_are_bit_identical() {
    use common::cli::{count, samples_hash, stderr_lines, sweep_child, wait_for_lines};
    let dir = tempfile::tempdir().unwrap();
    let spec = smoke_with_snapshots(dir.path());
    let spec_s = spec.to_str().unwrap();
    let reference = dir.path().join("reference.sqlite");
    succeeds(&[
        "run",
        spec_s,
        "--db",
        reference.to_str().unwrap(),
        "--jobs",
        "1",
    ]);

    let db = dir.path().join("killed.sqlite");
    let db_s = db.to_str().unwrap();
    // Killed twice: after the third and after the sixth committed checkpoint.
    for checkpoints in [3, 6] {
        let mut child = sweep_child(&["run", spec_s, "--db", db_s, "--checkpoint-every", "0.05"]);
        wait_for_lines(&mut stderr_lines(&mut child), "checkpoint ", checkpoints);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
    }
    let unfinished = count(
        &db,
        "SELECT COUNT(*) FROM jobs j JOIN checkpoints c ON c.job_id = j.id WHERE j.status != 'done' AND c.step > 0",
    );
    assert!(unfinished >= 1, "nothing was mid-job when killed");
    let stored = count(&db, "SELECT COUNT(*) FROM snapshots");
    assert!((1..96).contains(&stored), "{stored} snapshots when killed");
    succeeds(&["run", spec_s, "--db", db_s]);
    assert_eq!(snapshots_hash(&db), snapshots_hash(&reference));
    assert_eq!(snapshots_hash(&db).1, 96);
    assert_eq!(samples_hash(&db), samples_hash(&reference));
}

#[test]
fn simulate_writes_its_snapshots_as_files_with_an_index() {
    let dir = tempfile::tempdir().unwrap();
    let snaps = dir.path().join("snaps");
    succeeds(&[
        "simulate",
        "--strain-per-step",
        "1e-4",
        "--particles",
        "120",
        "--pre-relax-ns",
        "0.05",
        "--post-relax-ns",
        "0.05",
        "--snapshots",
        snaps.to_str().unwrap(),
        "--snapshot-phase-ends",
        "--snapshot-densities",
        "0.7,0.9",
    ]);
    let index = std::fs::read_to_string(snaps.join("index.csv")).unwrap();
    let rows: Vec<&str> = index.lines().skip(1).collect();
    // start, end of pre_relax, two densities, end of compression, end.
    assert_eq!(rows.len(), 6, "{index}");
    for row in &rows {
        let file = row.rsplit(',').next().unwrap();
        let text = std::fs::read_to_string(snaps.join(file)).unwrap();
        assert_eq!(text.lines().next(), Some("120"), "{file}");
    }
    let rho07: Vec<&str> = rows[2].split(',').collect();
    assert_eq!(rho07[1], "\"rho=0.7\"");
    let density: f64 = rho07[2].parse().unwrap();
    assert!((0.7..0.7 * (1.0 + 2e-4)).contains(&density), "{density}");
    let e = fails(&[
        "simulate",
        "--rate",
        "v1",
        "--particles",
        "120",
        "--snapshots",
        "x",
        "--snapshot-densities",
        "0.97",
    ]);
    assert!(
        e.contains("--snapshot-densities: must be a density strictly between"),
        "{e}"
    );
}

/// Flip one byte in the middle of a stored blob.
fn flip_byte(db: &std::path::Path, table: &str, column: &str, filter: &str) {
    let conn = Connection::open(db).unwrap();
    let (rowid, mut bytes): (i64, Vec<u8>) = conn
        .query_row(
            &format!("SELECT rowid, {column} FROM {table} WHERE {filter}"),
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x04;
    conn.execute(
        &format!("UPDATE {table} SET {column} = ?2 WHERE rowid = ?1"),
        rusqlite::params![rowid, bytes],
    )
    .unwrap();
}

/// A snapshot whose bytes no longer match their checksum is reported and
/// never drawn or exported; its neighbours still are, and so is the job's
/// last state (a damaged checkpoint is refused the same way).
#[test]
fn a_damaged_snapshot_is_reported_and_never_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let spec = smoke_with_snapshots(dir.path());
    let db = dir.path().join("snap.sqlite");
    let db_s = db.to_str().unwrap();
    succeeds(&["run", spec.to_str().unwrap(), "--db", db_s]);
    let id: String = Connection::open(&db)
        .unwrap()
        .query_row(
            "SELECT j.id FROM jobs j JOIN campaign_jobs cj ON cj.job_id = j.id
             WHERE cj.rate = 's2' AND j.seed = 2",
            [],
            |r| r.get(0),
        )
        .unwrap();
    flip_byte(
        &db,
        "snapshots",
        "state",
        &format!("job_id = '{id}' AND label = 'rho=0.8'"),
    );
    let png = dir.path().join("p.png");
    let png_s = png.to_str().unwrap();
    let e = fails(&[
        "snapshot", "--db", db_s, "--job", &id, "--point", "rho=0.8", "--png", png_s,
    ]);
    assert!(
        e.contains("does not match its checksum") && e.contains("not drawn"),
        "{e}"
    );
    assert!(!png.exists());
    succeeds(&[
        "snapshot", "--db", db_s, "--job", &id, "--point", "rho=0.7", "--png", png_s,
    ]);
    assert!(png.exists());
    // The last state, from the job's checkpoint.
    succeeds(&["snapshot", "--db", db_s, "--job", &id, "--point", "last"]);
    flip_byte(&db, "checkpoints", "bytes", &format!("job_id = '{id}'"));
    let e = fails(&["snapshot", "--db", db_s, "--job", &id, "--point", "last"]);
    assert!(e.contains("does not match its checksum"), "{e}");
}
