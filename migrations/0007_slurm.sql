-- Scale-out through Slurm (issue 16): submissions of a campaign as a job
-- array, the jobs of each array task, and what `sweep merge` has taken from
-- each task's shard. Append-only: never edit a released migration.

-- One `sweep submit --slurm`: an array of `tasks` tasks, each writing its own
-- shard database <dir>/task-<k>.sqlite. array_job_id is NULL until sbatch
-- has answered (a submission whose sbatch failed is deleted).
CREATE TABLE slurm_submissions (
    id            INTEGER PRIMARY KEY,
    campaign_id   INTEGER NOT NULL REFERENCES campaigns(id),
    array_job_id  TEXT,
    dir           TEXT NOT NULL,        -- absolute: manifest.json, job.sh, the shards, the logs
    tasks         INTEGER NOT NULL,
    cpus_per_task INTEGER NOT NULL,
    submitted_at  TEXT NOT NULL,
    command_line  TEXT NOT NULL,
    manifest_json TEXT NOT NULL,
    script        TEXT NOT NULL
);

-- The jobs of each array task (the manifest, queryable), planned cost in
-- particle-steps still to run when it was submitted.
CREATE TABLE slurm_task_jobs (
    submission_id INTEGER NOT NULL REFERENCES slurm_submissions(id),
    task          INTEGER NOT NULL,
    job_id        TEXT NOT NULL REFERENCES jobs(id),
    planned_cost  REAL NOT NULL,
    PRIMARY KEY (submission_id, task, job_id)
) WITHOUT ROWID;
CREATE INDEX slurm_task_jobs_by_job ON slurm_task_jobs (job_id);

-- Per shard and job, the shard's counters as last merged: the next merge adds
-- only what grew since (merging twice adds nothing).
CREATE TABLE shard_merges (
    submission_id INTEGER NOT NULL REFERENCES slurm_submissions(id),
    task          INTEGER NOT NULL,
    job_id        TEXT NOT NULL REFERENCES jobs(id),
    status        TEXT NOT NULL,
    steps         INTEGER NOT NULL,
    attempts      INTEGER NOT NULL,
    wall_seconds  REAL NOT NULL,
    cpu_seconds   REAL NOT NULL,
    merged_at     TEXT NOT NULL,
    PRIMARY KEY (submission_id, task, job_id)
) WITHOUT ROWID;
