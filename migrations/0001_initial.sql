-- sweep schema, version 1. Append-only: never edit a released migration.

CREATE TABLE campaigns (
    id              INTEGER PRIMARY KEY,
    name            TEXT NOT NULL,
    spec_path       TEXT NOT NULL,
    spec_text       TEXT NOT NULL,          -- the spec as given
    resolved_json   TEXT NOT NULL,          -- every default filled in
    spec_hash       TEXT NOT NULL UNIQUE,   -- BLAKE3 of resolved_json + model version
    created_at      TEXT NOT NULL,
    program_version TEXT NOT NULL,
    model_version   INTEGER NOT NULL
);

CREATE TABLE jobs (
    id              TEXT PRIMARY KEY,       -- BLAKE3 of the resolved parameters + model version
    strain_per_step REAL NOT NULL,
    seed            INTEGER NOT NULL,
    particles       INTEGER NOT NULL,
    params_json     TEXT NOT NULL,
    model_version   INTEGER NOT NULL,
    status          TEXT NOT NULL DEFAULT 'pending'
                    CHECK (status IN ('pending', 'running', 'done', 'failed')),
    attempts        INTEGER NOT NULL DEFAULT 0,
    error           TEXT,
    started_at      TEXT,
    finished_at     TEXT,
    wall_seconds    REAL NOT NULL DEFAULT 0,  -- summed over attempts and resumes
    steps           INTEGER NOT NULL DEFAULT 0,  -- steps done (at the last checkpoint)
    total_steps     INTEGER NOT NULL,
    cost            REAL NOT NULL,            -- estimated particle-steps
    host            TEXT
);

-- A job may belong to several campaigns (same parameters, another spec).
CREATE TABLE campaign_jobs (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    job_id      TEXT NOT NULL REFERENCES jobs(id),
    rate        TEXT NOT NULL,
    PRIMARY KEY (campaign_id, job_id)
) WITHOUT ROWID;

-- Trajectory rows of MODEL.md §3: block averages since the previous sample.
CREATE TABLE samples (
    job_id               TEXT NOT NULL REFERENCES jobs(id),
    step                 INTEGER NOT NULL,
    phase                TEXT NOT NULL CHECK (phase IN ('pre_relax', 'compression', 'post_relax')),
    time_ns              REAL NOT NULL,
    phase_time_ns        REAL NOT NULL,
    density              REAL NOT NULL,
    side_nm              REAL NOT NULL,
    pressure_mpa         REAL NOT NULL,
    stress_xx_mpa        REAL NOT NULL,
    stress_yy_mpa        REAL NOT NULL,
    stress_xy_mpa        REAL NOT NULL,
    kinetic_pressure_mpa REAL NOT NULL,
    coordination         REAL NOT NULL,
    bonds                REAL NOT NULL,
    kinetic_energy_zj    REAL NOT NULL,
    rotational_energy_zj REAL NOT NULL,
    max_overlap          REAL NOT NULL,
    block_steps          INTEGER NOT NULL,
    PRIMARY KEY (job_id, step)
) WITHOUT ROWID;

CREATE INDEX samples_by_phase ON samples (phase, job_id, density);

-- The latest checkpoint of each job (the final state once it is done).
CREATE TABLE checkpoints (
    job_id     TEXT PRIMARY KEY REFERENCES jobs(id),
    step       INTEGER NOT NULL,
    phase      TEXT NOT NULL,
    bytes      BLOB NOT NULL,
    created_at TEXT NOT NULL
);

CREATE TABLE job_summaries (
    job_id                       TEXT PRIMARY KEY REFERENCES jobs(id),
    pressure_end_compression_mpa REAL,
    pressure_end_relaxation_mpa  REAL,
    peak_pressure_mpa            REAL,
    final_density                REAL,
    final_coordination           REAL,
    final_bonds                  REAL,
    wall_seconds                 REAL NOT NULL,
    ns_per_particle_step         REAL NOT NULL
);

CREATE INDEX campaign_jobs_by_rate ON campaign_jobs (campaign_id, rate);
CREATE INDEX jobs_by_status ON jobs (status);

-- One row per sample of the compression, with the campaign and rate names.
CREATE VIEW densification AS
SELECT c.name AS campaign, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.time_ns, s.density, s.pressure_mpa, s.stress_xx_mpa, s.stress_yy_mpa,
       s.coordination, s.bonds, s.max_overlap
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'compression';

-- One row per sample of the post-compression relaxation; t_ns from its start.
CREATE VIEW relaxation AS
SELECT c.name AS campaign, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.phase_time_ns AS t_ns, s.density, s.pressure_mpa, s.coordination, s.bonds
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'post_relax';

-- Progress of each campaign per rate.
CREATE VIEW progress AS
SELECT c.name AS campaign, cj.rate,
       COUNT(*) AS jobs,
       SUM(j.status = 'done') AS done,
       SUM(j.status = 'running') AS running,
       SUM(j.status = 'pending') AS pending,
       SUM(j.status = 'failed') AS failed,
       SUM(j.cost) AS cost,
       SUM(CASE WHEN j.status = 'done' THEN j.cost
                ELSE j.cost * j.steps / MAX(j.total_steps, 1) END) AS cost_done,
       SUM(j.wall_seconds) AS wall_seconds
FROM campaign_jobs cj
JOIN jobs j ON j.id = cj.job_id
JOIN campaigns c ON c.id = cj.campaign_id
GROUP BY c.id, cj.rate;
