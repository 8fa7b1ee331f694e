//! Provenance: who ran what, with which build, where, and when (UTC). Used by
//! `store` (the `invocations` table, `campaigns.build_id`), the runner's log
//! and the CLI; it depends on nothing else in the crate.

/// UTC now as `2026-12-16T18:04:05.123Z`.
pub fn utc_now() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let secs = t.as_secs();
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rest / 3600,
        (rest % 3600) / 60,
        rest % 60,
        t.subsec_millis()
    )
}

/// Who ran what, for the log and the `invocations` table.
#[derive(Clone, Debug, PartialEq)]
pub struct Invocation {
    /// The command line as given.
    pub command_line: String,
    pub program_version: String,
    /// `git <commit>` or `git <commit>-dirty` of the build, or "unknown".
    pub build_id: String,
    pub host: String,
    /// Worker threads (0 for commands that run none).
    pub pool: usize,
    pub pid: u32,
}

impl Invocation {
    /// This process's invocation with a pool of `pool` workers.
    pub fn current(pool: usize) -> Invocation {
        let command_line = std::env::args()
            .map(|a| {
                if a.is_empty() || a.contains([' ', '"', '\'']) {
                    format!("{a:?}")
                } else {
                    a
                }
            })
            .collect::<Vec<_>>()
            .join(" ");
        Invocation {
            command_line,
            program_version: env!("CARGO_PKG_VERSION").into(),
            build_id: build_id().into(),
            host: host_name(),
            pool,
            pid: std::process::id(),
        }
    }

    /// The log's line for it.
    pub fn describe(&self) -> String {
        format!(
            "invocation: {} | sweep {} ({}) | host {} | pool {} | pid {}",
            self.command_line, self.program_version, self.build_id, self.host, self.pool, self.pid
        )
    }
}

/// The build's git commit and whether the tree had uncommitted changes when
/// it was compiled (set by `build.rs`), or "unknown".
pub fn build_id() -> &'static str {
    option_env!("SWEEP_BUILD_ID").unwrap_or("unknown")
}

/// The name of this machine.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_now_is_iso_8601() {
        let t = super::utc_now();
        assert_eq!(t.len(), 24, "{t}");
        assert!(
            t.starts_with("20") && t.ends_with('Z') && &t[10..11] == "T",
            "{t}"
        );
    }
}
