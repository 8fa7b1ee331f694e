-- Provenance, and the test behind each comparison. Append-only: never edit a
-- released migration.

-- Provenance: the build that first registered each revision, and every
-- invocation that wrote to the database (`run`, `analyze`, `compare`, `plot`).
ALTER TABLE campaigns ADD COLUMN build_id TEXT;
CREATE TABLE invocations (
    id              INTEGER PRIMARY KEY,
    at              TEXT NOT NULL,
    campaign_id     INTEGER REFERENCES campaigns(id),
    command         TEXT NOT NULL,      -- run | analyze | compare | plot
    command_line    TEXT NOT NULL,
    program_version TEXT NOT NULL,
    build_id        TEXT NOT NULL,      -- git <commit>[-dirty] of the build, or unknown
    host            TEXT NOT NULL,
    pool            INTEGER NOT NULL,   -- worker threads (0: none)
    pid             INTEGER NOT NULL
);

-- The test behind a comparison's difference: paired (the mean of per-seed
-- differences, n - 1 degrees of freedom, sd_d/sqrt(n)), welch (unpaired,
-- sqrt(sem_v^2 + sem_r^2), Welch-Satterthwaite), or bootstrap (the relaxation
-- times: their fits' bootstrap errors, normal quantiles).
ALTER TABLE comparisons ADD COLUMN test TEXT NOT NULL DEFAULT 'welch';
