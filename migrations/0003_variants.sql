-- Variants (spec axes), campaign revisions, CPU time, and `sweep compare`.
-- Append-only: never edit a released migration.

-- A spec run again after an edit is a new revision of the same campaign (a new
-- row, same name); the one registered last is the current one, and the views,
-- `status` and the analysis read only current revisions, so jobs that two
-- revisions share are not counted twice.
ALTER TABLE campaigns ADD COLUMN registered_seq INTEGER NOT NULL DEFAULT 0;
UPDATE campaigns SET registered_seq = id;

-- The variant (label of a point of the spec's axes; '' without axes) under
-- which a campaign holds a job.
ALTER TABLE campaign_jobs ADD COLUMN variant TEXT NOT NULL DEFAULT '';
CREATE INDEX campaign_jobs_by_variant ON campaign_jobs (campaign_id, variant, rate);

-- The variants of each campaign revision, in the spec's order (position 0 is
-- the first value of every axis).
CREATE TABLE variants (
    campaign_id      INTEGER NOT NULL REFERENCES campaigns(id),
    variant          TEXT NOT NULL,
    position         INTEGER NOT NULL,
    assignments_json TEXT NOT NULL,   -- {"protocol.dt_factor": 0.02, ...}
    PRIMARY KEY (campaign_id, variant)
) WITHOUT ROWID;
INSERT INTO variants (campaign_id, variant, position, assignments_json)
    SELECT id, '', 0, '{}' FROM campaigns;

-- CPU time of the worker thread that ran the job, summed over attempts and
-- resumes (unlike wall time, it does not count time the thread waited for a core).
ALTER TABLE jobs ADD COLUMN cpu_seconds REAL NOT NULL DEFAULT 0;
ALTER TABLE job_summaries ADD COLUMN cpu_seconds REAL;
ALTER TABLE job_summaries ADD COLUMN cpu_ns_per_particle_step REAL;

CREATE VIEW current_campaigns AS
SELECT c.* FROM campaigns c
WHERE c.id = (SELECT c2.id FROM campaigns c2 WHERE c2.name = c.name
              ORDER BY c2.registered_seq DESC, c2.id DESC LIMIT 1);

DROP VIEW densification;
DROP VIEW relaxation;
DROP VIEW progress;

-- One row per compression sample, per current campaign holding the job.
CREATE VIEW densification AS
SELECT c.name AS campaign, cj.variant, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.time_ns, s.density, s.pressure_mpa, s.stress_xx_mpa, s.stress_yy_mpa,
       s.coordination, s.bonds, s.max_overlap
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN current_campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'compression';

-- One row per post-relaxation sample, per current campaign; t_ns from its start.
CREATE VIEW relaxation AS
SELECT c.name AS campaign, cj.variant, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.phase_time_ns AS t_ns, s.density, s.pressure_mpa, s.coordination, s.bonds
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN current_campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'post_relax';

-- Progress of each current campaign per variant and rate.
CREATE VIEW progress AS
SELECT c.name AS campaign, cj.variant, cj.rate,
       COUNT(*) AS jobs,
       SUM(j.status = 'done') AS done,
       SUM(j.status = 'running') AS running,
       SUM(j.status = 'pending') AS pending,
       SUM(j.status = 'failed') AS failed,
       SUM(j.cost) AS cost,
       SUM(CASE WHEN j.status = 'done' THEN j.cost
                ELSE j.cost * j.steps / MAX(j.total_steps, 1) END) AS cost_done,
       SUM(j.wall_seconds) AS wall_seconds,
       SUM(j.cpu_seconds) AS cpu_seconds
FROM campaign_jobs cj
JOIN jobs j ON j.id = cj.job_id
JOIN current_campaigns c ON c.id = cj.campaign_id
GROUP BY c.id, cj.variant, cj.rate;

-- The analysis tables gain the variant in their keys: rebuilt, rows kept ('' variant).
CREATE TABLE analysis_reports_v (
    campaign_id  INTEGER NOT NULL REFERENCES campaigns(id),
    variant      TEXT NOT NULL DEFAULT '',
    created_at   TEXT NOT NULL,
    options_json TEXT NOT NULL,
    report_json  TEXT NOT NULL,
    report_bytes BLOB NOT NULL,
    PRIMARY KEY (campaign_id, variant)
);
INSERT INTO analysis_reports_v (campaign_id, created_at, options_json, report_json, report_bytes)
    SELECT campaign_id, created_at, options_json, report_json, report_bytes FROM analysis_reports;
DROP TABLE analysis_reports;
ALTER TABLE analysis_reports_v RENAME TO analysis_reports;

CREATE TABLE ensemble_densification_v (
    campaign_id  INTEGER NOT NULL REFERENCES campaigns(id),
    variant      TEXT NOT NULL DEFAULT '',
    rate         TEXT NOT NULL,
    density      REAL NOT NULL,
    mean_mpa     REAL NOT NULL,
    std_mpa      REAL,
    sem_mpa      REAL,
    count        INTEGER NOT NULL,
    coordination REAL,
    PRIMARY KEY (campaign_id, variant, rate, density)
) WITHOUT ROWID;
INSERT INTO ensemble_densification_v (campaign_id, rate, density, mean_mpa, std_mpa, sem_mpa, count, coordination)
    SELECT campaign_id, rate, density, mean_mpa, std_mpa, sem_mpa, count, coordination FROM ensemble_densification;
DROP TABLE ensemble_densification;
ALTER TABLE ensemble_densification_v RENAME TO ensemble_densification;

CREATE TABLE ensemble_relaxation_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    rate        TEXT NOT NULL,
    t_ns        REAL NOT NULL,
    mean_mpa    REAL NOT NULL,
    std_mpa     REAL,
    sem_mpa     REAL,
    count       INTEGER NOT NULL,
    PRIMARY KEY (campaign_id, variant, rate, t_ns)
) WITHOUT ROWID;
INSERT INTO ensemble_relaxation_v (campaign_id, rate, t_ns, mean_mpa, std_mpa, sem_mpa, count)
    SELECT campaign_id, rate, t_ns, mean_mpa, std_mpa, sem_mpa, count FROM ensemble_relaxation;
DROP TABLE ensemble_relaxation;
ALTER TABLE ensemble_relaxation_v RENAME TO ensemble_relaxation;

CREATE TABLE relaxation_fits_v (
    campaign_id  INTEGER NOT NULL REFERENCES campaigns(id),
    variant      TEXT NOT NULL DEFAULT '',
    rate         TEXT NOT NULL,
    model        TEXT NOT NULL,
    p0_mpa REAL, p0_err REAL, p0_boot REAL,
    p1_mpa REAL, p1_err REAL, p1_boot REAL,
    tau1_ns REAL, tau1_err REAL, tau1_boot REAL,
    p2_mpa REAL, p2_err REAL, p2_boot REAL,
    tau2_ns REAL, tau2_err REAL, tau2_boot REAL,
    reduced_chi2 REAL,
    note TEXT,
    PRIMARY KEY (campaign_id, variant, rate)
) WITHOUT ROWID;
INSERT INTO relaxation_fits_v (campaign_id, rate, model, p0_mpa, p0_err, p0_boot, p1_mpa, p1_err, p1_boot,
        tau1_ns, tau1_err, tau1_boot, p2_mpa, p2_err, p2_boot, tau2_ns, tau2_err, tau2_boot, reduced_chi2, note)
    SELECT campaign_id, rate, model, p0_mpa, p0_err, p0_boot, p1_mpa, p1_err, p1_boot,
        tau1_ns, tau1_err, tau1_boot, p2_mpa, p2_err, p2_boot, tau2_ns, tau2_err, tau2_boot, reduced_chi2, note
    FROM relaxation_fits;
DROP TABLE relaxation_fits;
ALTER TABLE relaxation_fits_v RENAME TO relaxation_fits;

CREATE TABLE rate_law_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    reference TEXT NOT NULL,
    density_min REAL NOT NULL, density_max REAL NOT NULL,
    beta REAL, beta_err REAL, beta_boot REAL,
    alpha REAL, alpha_err REAL, alpha_boot REAL, alpha_low REAL, alpha_high REAL, alpha_fixed INTEGER,
    k_v REAL, k_v_err REAL, c0_mpa REAL, c0_err REAL,
    power_chi2 REAL, power_aicc REAL, log_chi2 REAL, log_aicc REAL, log_k_mpa REAL, log_k_err REAL,
    preferred TEXT,
    PRIMARY KEY (campaign_id, variant)
);
INSERT INTO rate_law_v (campaign_id, reference, density_min, density_max, beta, beta_err, beta_boot,
        alpha, alpha_err, alpha_boot, alpha_low, alpha_high, alpha_fixed, k_v, k_v_err, c0_mpa, c0_err,
        power_chi2, power_aicc, log_chi2, log_aicc, log_k_mpa, log_k_err, preferred)
    SELECT campaign_id, reference, density_min, density_max, beta, beta_err, beta_boot,
        alpha, alpha_err, alpha_boot, alpha_low, alpha_high, alpha_fixed, k_v, k_v_err, c0_mpa, c0_err,
        power_chi2, power_aicc, log_chi2, log_aicc, log_k_mpa, log_k_err, preferred
    FROM rate_law;
DROP TABLE rate_law;
ALTER TABLE rate_law_v RENAME TO rate_law;

CREATE TABLE rate_coefficients_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    rate TEXT NOT NULL,
    strain_rate_per_s REAL NOT NULL,
    c_mpa REAL, c_err REAL, c_boot REAL,
    PRIMARY KEY (campaign_id, variant, rate)
) WITHOUT ROWID;
INSERT INTO rate_coefficients_v (campaign_id, rate, strain_rate_per_s, c_mpa, c_err, c_boot)
    SELECT campaign_id, rate, strain_rate_per_s, c_mpa, c_err, c_boot FROM rate_coefficients;
DROP TABLE rate_coefficients;
ALTER TABLE rate_coefficients_v RENAME TO rate_coefficients;

CREATE TABLE dynamic_pressure_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    rate TEXT NOT NULL,
    density REAL NOT NULL,
    strain_rate_per_s REAL NOT NULL,
    data_mpa REAL, data_err REAL, model_mpa REAL,
    PRIMARY KEY (campaign_id, variant, rate, density)
) WITHOUT ROWID;
INSERT INTO dynamic_pressure_v (campaign_id, rate, density, strain_rate_per_s, data_mpa, data_err, model_mpa)
    SELECT campaign_id, rate, density, strain_rate_per_s, data_mpa, data_err, model_mpa FROM dynamic_pressure;
DROP TABLE dynamic_pressure;
ALTER TABLE dynamic_pressure_v RENAME TO dynamic_pressure;

CREATE TABLE asymptote_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    density_min REAL, density_max REAL,
    a REAL, a_err REAL, a_boot REAL, b REAL, b_err REAL, b_boot REAL,
    PRIMARY KEY (campaign_id, variant)
);
INSERT INTO asymptote_v (campaign_id, density_min, density_max, a, a_err, a_boot, b, b_err, b_boot)
    SELECT campaign_id, density_min, density_max, a, a_err, a_boot, b, b_err, b_boot FROM asymptote;
DROP TABLE asymptote;
ALTER TABLE asymptote_v RENAME TO asymptote;

CREATE TABLE asymptote_curve_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    density REAL NOT NULL,
    pressure_mpa REAL NOT NULL,
    PRIMARY KEY (campaign_id, variant, density)
) WITHOUT ROWID;
INSERT INTO asymptote_curve_v (campaign_id, density, pressure_mpa)
    SELECT campaign_id, density, pressure_mpa FROM asymptote_curve;
DROP TABLE asymptote_curve;
ALTER TABLE asymptote_curve_v RENAME TO asymptote_curve;

CREATE TABLE asymptote_density_errors_v (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    variant     TEXT NOT NULL DEFAULT '',
    rate TEXT NOT NULL,
    pressure_mpa REAL, density REAL, asymptote_density REAL, difference REAL,
    PRIMARY KEY (campaign_id, variant, rate)
) WITHOUT ROWID;
INSERT INTO asymptote_density_errors_v (campaign_id, rate, pressure_mpa, density, asymptote_density, difference)
    SELECT campaign_id, rate, pressure_mpa, density, asymptote_density, difference FROM asymptote_density_errors;
DROP TABLE asymptote_density_errors;
ALTER TABLE asymptote_density_errors_v RENAME TO asymptote_density_errors;

-- `sweep compare`: each variant against the reference, per rate and observable.
CREATE TABLE compare_reports (
    campaign_id  INTEGER PRIMARY KEY REFERENCES campaigns(id),
    created_at   TEXT NOT NULL,
    reference    TEXT NOT NULL,
    options_json TEXT NOT NULL,
    report_json  TEXT NOT NULL
);

CREATE TABLE comparisons (
    campaign_id         INTEGER NOT NULL REFERENCES campaigns(id),
    variant             TEXT NOT NULL,
    rate                TEXT NOT NULL,
    observable          TEXT NOT NULL,
    unit                TEXT NOT NULL,
    reference           TEXT NOT NULL,
    reference_n         INTEGER NOT NULL,
    reference_mean      REAL,
    reference_sem       REAL,
    variant_n           INTEGER NOT NULL,
    variant_mean        REAL,
    variant_sem         REAL,
    difference          REAL,       -- variant − reference
    difference_se       REAL,       -- √(sem_v² + sem_r²)
    dof                 REAL,       -- Welch–Satterthwaite
    z                   REAL,       -- difference / difference_se
    relative_difference REAL,       -- difference / |reference_mean|
    ci90_low            REAL,
    ci90_high           REAL,
    tolerance           REAL,       -- δ in the observable's unit
    tolerance_rule      TEXT NOT NULL,  -- e.g. '5%' or '2 points'
    p_value             REAL,       -- two-sided Welch t
    p_holm              REAL,       -- Holm–Bonferroni over every comparison of the report
    verdict             TEXT NOT NULL CHECK (verdict IN ('equivalent', 'different', 'undecided')),
    seeds_needed        INTEGER,    -- per side, for an undecided verdict
    paired_r            REAL,       -- correlation of the per-seed values over common seeds
    PRIMARY KEY (campaign_id, variant, rate, observable)
) WITHOUT ROWID;

CREATE TABLE variant_costs (
    campaign_id            INTEGER NOT NULL REFERENCES campaigns(id),
    variant                TEXT NOT NULL,
    rate                   TEXT NOT NULL,
    jobs                   INTEGER NOT NULL,
    cpu_seconds_per_job    REAL,
    cpu_seconds_sem        REAL,
    wall_seconds_per_job   REAL,
    particle_steps_per_job REAL NOT NULL,
    ns_per_particle_step   REAL,   -- CPU time
    speedup                REAL,   -- reference CPU seconds per job / this variant's
    PRIMARY KEY (campaign_id, variant, rate)
) WITHOUT ROWID;
