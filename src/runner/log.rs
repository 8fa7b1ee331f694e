//! The trail a campaign leaves: `<db>.log` beside each database, one line per
//! invocation, job start, checkpoint, finish, failure and interruption, and a
//! periodic summary, each stamped with UTC time (`crate::provenance` says
//! who ran what).
//!
//! The log is opened for appending and written line by line (one `write`
//! each), so two processes that log to it (a `sweep run` and an `analyze`)
//! interleave whole lines. It is a convenience: a failure to write it never
//! stops a campaign.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// `results/x.sqlite` → `results/x.log`.
pub fn log_path(db: &Path) -> PathBuf {
    db.with_extension("log")
}

/// An open campaign log.
pub struct CampaignLog {
    file: Mutex<File>,
    path: PathBuf,
}

impl CampaignLog {
    /// Open (creating it) the log of the database at `db`; None when the file
    /// cannot be opened (the campaign goes on without it).
    pub fn open(db: &Path) -> Option<CampaignLog> {
        let path = log_path(db);
        OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .ok()
            .map(|file| CampaignLog {
                file: Mutex::new(file),
                path,
            })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append one stamped line (errors are ignored: the log never stops work).
    pub fn line(&self, text: &str) {
        let stamped = format!("{} {text}\n", crate::provenance::utc_now());
        if let Ok(mut f) = self.file.lock() {
            let _ = f.write_all(stamped.as_bytes());
        }
    }
}
