-- Results of `sweep analyze`, one set per campaign, replaced by each analysis.

CREATE TABLE analysis_reports (
    campaign_id  INTEGER PRIMARY KEY REFERENCES campaigns(id),
    created_at   TEXT NOT NULL,
    options_json TEXT NOT NULL,
    report_json  TEXT NOT NULL,    -- the whole AnalysisReport as JSON (NaN written as null)
    report_bytes BLOB NOT NULL     -- the same, exactly (bincode), read back by `sweep plot`
);

-- Ensemble averages over finished jobs (MODEL.md §5.1).
CREATE TABLE ensemble_densification (
    campaign_id  INTEGER NOT NULL REFERENCES campaigns(id),
    rate         TEXT NOT NULL,
    density      REAL NOT NULL,
    mean_mpa     REAL NOT NULL,
    std_mpa      REAL,
    sem_mpa      REAL,
    count        INTEGER NOT NULL,
    coordination REAL,
    PRIMARY KEY (campaign_id, rate, density)
) WITHOUT ROWID;

CREATE TABLE ensemble_relaxation (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    rate        TEXT NOT NULL,
    t_ns        REAL NOT NULL,
    mean_mpa    REAL NOT NULL,
    std_mpa     REAL,
    sem_mpa     REAL,
    count       INTEGER NOT NULL,
    PRIMARY KEY (campaign_id, rate, t_ns)
) WITHOUT ROWID;

-- p(t) = p0 + p1 exp(-t/tau1) + p2 exp(-t/tau2); *_err from the fit, *_boot from the bootstrap (1 sigma).
CREATE TABLE relaxation_fits (
    campaign_id  INTEGER NOT NULL REFERENCES campaigns(id),
    rate         TEXT NOT NULL,
    model        TEXT NOT NULL,  -- two_exponentials | one_exponential | constant
    p0_mpa REAL, p0_err REAL, p0_boot REAL,
    p1_mpa REAL, p1_err REAL, p1_boot REAL,
    tau1_ns REAL, tau1_err REAL, tau1_boot REAL,
    p2_mpa REAL, p2_err REAL, p2_boot REAL,
    tau2_ns REAL, tau2_err REAL, tau2_boot REAL,
    reduced_chi2 REAL,
    note TEXT,
    PRIMARY KEY (campaign_id, rate)
) WITHOUT ROWID;

-- Delta p = c_v (rho - rho0)^beta, c_v = c0 + k_v v^alpha (MODEL.md §5.3).
CREATE TABLE rate_law (
    campaign_id INTEGER PRIMARY KEY REFERENCES campaigns(id),
    reference TEXT NOT NULL,
    density_min REAL NOT NULL, density_max REAL NOT NULL,
    beta REAL, beta_err REAL, beta_boot REAL,
    alpha REAL, alpha_err REAL, alpha_boot REAL, alpha_low REAL, alpha_high REAL, alpha_fixed INTEGER,
    k_v REAL, k_v_err REAL, c0_mpa REAL, c0_err REAL,
    power_chi2 REAL, power_aicc REAL, log_chi2 REAL, log_aicc REAL, log_k_mpa REAL, log_k_err REAL,
    preferred TEXT
);

CREATE TABLE rate_coefficients (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    rate TEXT NOT NULL,
    strain_rate_per_s REAL NOT NULL,
    c_mpa REAL, c_err REAL, c_boot REAL,
    PRIMARY KEY (campaign_id, rate)
) WITHOUT ROWID;

CREATE TABLE dynamic_pressure (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    rate TEXT NOT NULL,
    density REAL NOT NULL,
    strain_rate_per_s REAL NOT NULL,
    data_mpa REAL, data_err REAL, model_mpa REAL,
    PRIMARY KEY (campaign_id, rate, density)
) WITHOUT ROWID;

-- k_av(rho) = a + b rho^2 and the asymptote p(rho) (MODEL.md §5.4).
CREATE TABLE asymptote (
    campaign_id INTEGER PRIMARY KEY REFERENCES campaigns(id),
    density_min REAL, density_max REAL,
    a REAL, a_err REAL, a_boot REAL, b REAL, b_err REAL, b_boot REAL
);

CREATE TABLE asymptote_curve (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    density REAL NOT NULL,
    pressure_mpa REAL NOT NULL,
    PRIMARY KEY (campaign_id, density)
) WITHOUT ROWID;

CREATE TABLE asymptote_density_errors (
    campaign_id INTEGER NOT NULL REFERENCES campaigns(id),
    rate TEXT NOT NULL,
    pressure_mpa REAL, density REAL, asymptote_density REAL, difference REAL,
    PRIMARY KEY (campaign_id, rate)
) WITHOUT ROWID;
