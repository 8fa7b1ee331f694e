//! `sweep snapshot --png/--svg` (issue 17) on a real campaign database: the
//! picture decodes with the layout's size, the SVG draws at least one disk
//! per particle, `--color-by` is accepted, and `--gif` says what it needs
//! (tests/cli/snapshot.rs animates a job's recorded snapshots).

use crate::common;
use crate::common::cli::{fails, succeeds};
use sweep::plot::packing::Frame;

#[test]
fn a_jobs_packing_draws_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.sqlite");
    let db_s = db.to_str().unwrap();
    succeeds(&["run", "sweeps/smoke.json", "--db", db_s]);
    let png = dir.path().join("packing.png");
    let svg = dir.path().join("packing.svg");
    let contacts = dir.path().join("contacts.csv");
    let (stdout, stderr) = succeeds(&[
        "snapshot",
        "--db",
        db_s,
        "--rate",
        "s1",
        "--seed",
        "1",
        "--png",
        png.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
        "--contacts",
        contacts.to_str().unwrap(),
        "--color-by",
        "coordination",
        "--size",
        "480",
    ]);
    assert!(stdout.is_empty(), "pictures only: no particles on stdout");
    assert!(stderr.contains("contacts at step"), "{stderr}");
    let image = image::open(&png).unwrap().to_rgb8();
    let frame = Frame::of(480);
    assert_eq!(image.dimensions(), (frame.width, frame.height));
    // Not blank: the disks take more of the cell than the background.
    let (l, t, c) = (
        frame.cell_left as u32,
        frame.cell_top as u32,
        frame.cell_px as u32,
    );
    let coloured = (t..t + c)
        .flat_map(|y| (l..l + c).map(move |x| (x, y)))
        .filter(|&(x, y)| image.get_pixel(x, y).0 != [255, 255, 255])
        .count();
    assert!(
        coloured > (c * c / 2) as usize,
        "{coloured} of {} pixels",
        c * c
    );

    let particles = common::cli::count(&db, "SELECT MAX(particles) FROM jobs");
    let svg = std::fs::read_to_string(&svg).unwrap();
    let filled = svg
        .match_indices("<circle")
        .filter(|(k, _)| !svg[*k..k + svg[*k..].find("/>").unwrap()].contains("fill=\"none\""))
        .count() as i64;
    assert!(
        filled >= particles,
        "{filled} filled circles, {particles} particles"
    );

    let rows = std::fs::read_to_string(&contacts).unwrap().lines().count();
    assert!(rows > 1, "a relaxed packing has contacts");

    let err = fails(&[
        "snapshot", "--db", db_s, "--rate", "s1", "--seed", "1", "--gif", "a.gif",
    ]);
    // The smoke campaign records no snapshots: the GIF says how to ask.
    assert!(
        err.contains("it recorded none") && err.contains("\"snapshots\""),
        "{err}"
    );
}
