-- Particle-level snapshots of a job (issue 17): the whole state at chosen
-- steps (the start and end of each phase, densities of the compression,
-- log-spaced relaxation times), written in the same transaction as the
-- samples and the checkpoint that follow them, so that a resumed job holds
-- exactly the snapshots of an uninterrupted one.
-- state: the engine's checkpoint bytes at that step (positions, velocities,
-- spins, forces, the pair list with its tangential springs and bonds);
-- `sweep snapshot --point` restores it to export particles and contacts.
-- Append-only: never edit a released migration.
CREATE TABLE snapshots (
    job_id     TEXT NOT NULL REFERENCES jobs(id),
    step       INTEGER NOT NULL,
    phase      TEXT NOT NULL CHECK (phase IN ('pre_relax', 'compression', 'post_relax', 'done')),
    label      TEXT NOT NULL,
    density    REAL NOT NULL,
    time_ns    REAL NOT NULL,
    particles  INTEGER NOT NULL,
    state      BLOB NOT NULL,
    UNIQUE (job_id, step)
);
