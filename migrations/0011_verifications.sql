-- What `sweep verify` found (issue 31): when, by which build, what it
-- checked (e.g. "sqlite, states, samples, summaries, replay 10"), how many
-- problems and the verdict; shown by `sweep report`.
-- Append-only: never edit a released migration.
CREATE TABLE verifications (
    id            INTEGER PRIMARY KEY,
    at            TEXT NOT NULL,
    campaign_id   INTEGER REFERENCES campaigns(id),  -- NULL: the whole database
    checked       TEXT NOT NULL,
    problems      INTEGER NOT NULL,
    verdict       TEXT NOT NULL,
    program_version TEXT NOT NULL,
    build_id      TEXT NOT NULL,
    host          TEXT NOT NULL
);
