//! The file system filling up mid-campaign (issue 31): the run stops with an
//! error that names the database and says what to do, SQLite's integrity
//! check passes, every stored state still verifies, and once space is freed
//! the resumed campaign's samples are an uninterrupted run's, bit for bit.
//!
//! The test mounts a small tmpfs of its own, so it needs root (CI runs as
//! root); elsewhere, or where the kernel refuses the mount, it says so and
//! skips.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::cli::{count, samples_hash, succeeds, sweep};

const SMOKE: &str = "sweeps/smoke.json";

/// A tmpfs mounted on a temporary folder, unmounted when dropped.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// Mount one of `size` (mount's syntax, e.g. `1m`), or say why not.
    fn mount(size: &str) -> Result<Tmpfs, String> {
        let euid = Command::new("id")
            .arg("-u")
            .output()
            .map_err(|e| e.to_string())?;
        if String::from_utf8_lossy(&euid.stdout).trim() != "0" {
            return Err("not running as root".into());
        }
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "mount -t tmpfs refused: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(Tmpfs { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn resize(&self, size: &str) {
        let out = Command::new("mount")
            .args(["-o", &format!("remount,size={size}")])
            .arg(self.path())
            .output()
            .unwrap();
        assert!(out.status.success(), "remount: {out:?}");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

#[test]
fn a_full_disk_stops_the_run_cleanly_and_the_resumed_campaign_is_bit_identical() {
    // 1 MiB holds the smoke campaign's first jobs but not all eight (its
    // database with its write-ahead log reaches about 1.3 MiB).
    let fs = match Tmpfs::mount("1m") {
        Ok(fs) => fs,
        Err(why) => {
            eprintln!("SKIPPED a_full_disk_stops_the_run_cleanly…: {why}");
            return;
        }
    };
    let reference_dir = tempfile::tempdir().unwrap();
    let reference = reference_dir.path().join("smoke.sqlite");
    succeeds(&["run", SMOKE, "--db", reference.to_str().unwrap()]);

    let db: PathBuf = fs.path().join("smoke.sqlite");
    let out = sweep()
        .args(["run", SMOKE, "--db", db.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "a run on a full disk: {err}");
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("error: the run stopped: ")
            && last.contains(db.to_str().unwrap())
            && last.contains("database or disk is full")
            && last.contains("free space and run the same command again"),
        "the last line names the database, the cause and what to do: {err}"
    );
    let done = count(&db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'");
    assert!(done < 8, "the disk did not fill before the campaign ended");
    let integrity: String = rusqlite::Connection::open(&db)
        .unwrap()
        .query_row("PRAGMA integrity_check", [], |r| r.get(0))
        .unwrap();
    assert_eq!(integrity, "ok");
    // Every state it stored verifies (checksums, samples hashes, summaries).
    let (verify, _) = succeeds(&["verify", "--db", db.to_str().unwrap()]);
    assert!(verify.contains("verify: everything holds"), "{verify}");

    fs.resize("64m");
    let (out, log) = succeeds(&["run", SMOKE, "--db", db.to_str().unwrap()]);
    let out = out + &log;
    assert!(
        out.contains(&format!("{done} of 8 jobs were already done")),
        "the rerun resumes: {out}"
    );
    assert_eq!(
        samples_hash(&db),
        samples_hash(&reference),
        "the resumed campaign's samples differ from an uninterrupted run's"
    );
    eprintln!("full disk: stopped with {done} of 8 jobs done; resumed bit for bit");
}
