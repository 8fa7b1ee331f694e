//! One writer per database: an exclusive OS lock on `<db>.lock`, taken by
//! [`super::Store::open_locked`] before the read-write connection opens, held
//! as long as that store lives, and released by the OS when the process
//! ends, even by SIGKILL.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("{path}: another sweep process (pid {pid}) is writing to this database; wait for it, or stop it, then run again")]
    Busy { path: PathBuf, pid: String },
    #[error("{path}: cannot create lock file: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// The held lock; dropping it releases the database.
pub struct CampaignLock {
    _file: File,
}

/// `<db>.lock`.
fn lock_path(db: &Path) -> PathBuf {
    let mut name = db.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

/// The pid of the process that holds the database's lock (a running
/// `sweep run`), if any. Takes nothing and writes nothing: a shared lock is
/// tried and dropped.
pub fn holder(db: &Path) -> Option<String> {
    let path = lock_path(db);
    let file = File::open(&path).ok()?;
    match file.try_lock_shared() {
        Ok(()) => None,
        Err(std::fs::TryLockError::WouldBlock) => Some(
            std::fs::read_to_string(&path)
                .unwrap_or_default()
                .trim()
                .to_string(),
        ),
        Err(std::fs::TryLockError::Error(_)) => None,
    }
}

impl CampaignLock {
    /// Take the database's lock, or say who holds it.
    pub(super) fn acquire(db: &Path) -> Result<CampaignLock, LockError> {
        let path = lock_path(db);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| LockError::Io {
                path: path.clone(),
                source,
            })?;
        }
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|source| LockError::Io {
                path: path.clone(),
                source,
            })?;
        match file.try_lock() {
            Ok(()) => {
                use std::io::{Seek, Write};
                let mut f = &file;
                let _ = f.set_len(0);
                let _ = f.seek(std::io::SeekFrom::Start(0));
                let _ = write!(f, "{}", std::process::id());
                Ok(CampaignLock { _file: file })
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&path).unwrap_or_default();
                Err(LockError::Busy {
                    path: db.to_path_buf(),
                    pid: pid.trim().to_string(),
                })
            }
            Err(std::fs::TryLockError::Error(source)) => Err(LockError::Io { path, source }),
        }
    }
}
