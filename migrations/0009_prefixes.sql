-- Shared prefixes (issue 30, item 5): the state at the end of a job's
-- preliminary relaxation, which every rate of a seed and scene shares (the
-- structure and the relaxation at fixed cell do not depend on the rate), and
-- the samples up to it. The first job that reaches the end of its prefix
-- stores it; the others start from it, bit for bit what they would compute.
-- id: BLAKE3 of the model version and the parameters the prefix depends on.
-- state: the engine's checkpoint bytes, guarded by the prefix's own hash.
-- samples: the bincode of the prefix's samples (the job's first rows).
-- checksum: BLAKE3 over state then samples, checked before every use: a
-- prefix that does not verify is never started from.
-- source_job: the job that computed it, in the database where it was
-- computed (a shard's prefix is copied to the campaign's database by merge,
-- and a campaign's to the shards that need it by submit).
-- wall_seconds, cpu_seconds: what computing it cost its source job; a job
-- started from it is charged them in its summary and in compare's costs, so
-- that costs are those of jobs computed whole (jobs.wall_seconds stays what
-- the job itself spent).
-- Append-only: never edit a released migration.
CREATE TABLE prefixes (
    id         TEXT PRIMARY KEY,
    step       INTEGER NOT NULL,
    particles  INTEGER NOT NULL,
    state      BLOB NOT NULL,
    samples    BLOB NOT NULL,
    checksum   TEXT NOT NULL,
    source_job TEXT NOT NULL,
    wall_seconds REAL NOT NULL,
    cpu_seconds  REAL NOT NULL,
    created_at TEXT NOT NULL
);

-- The prefix a job started from (NULL: the job computed its own).
ALTER TABLE jobs ADD COLUMN prefix_id TEXT REFERENCES prefixes(id);
