//! `sweep snapshot` (issue 17, first part): a finished job's final state from
//! its last checkpoint, exported as a LAMMPS dump, extended XYZ and CSV, on a
//! real campaign database; checked against what the database says of the
//! same state (cell side, particle count, the ledger's kinetic energy).

mod common;

use common::cli::{fails, succeeds};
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
