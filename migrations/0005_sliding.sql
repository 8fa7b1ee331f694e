-- Contacts sliding at the Coulomb limit, per sample (MODEL_VERSION 4: what a
-- relaxation is made of, issue 13). NULL for samples stored before it.
-- Append-only: never edit a released migration.
ALTER TABLE samples ADD COLUMN sliding REAL;

DROP VIEW densification;
DROP VIEW relaxation;

-- One row per compression sample, per current campaign holding the job.
CREATE VIEW densification AS
SELECT c.name AS campaign, cj.variant, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.time_ns, s.density, s.pressure_mpa, s.stress_xx_mpa, s.stress_yy_mpa,
       s.coordination, s.bonds, s.max_overlap, s.sliding, s.kinetic_energy_zj,
       s.block_steps
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN current_campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'compression';

-- One row per post-relaxation sample, per current campaign; t_ns from its start.
CREATE VIEW relaxation AS
SELECT c.name AS campaign, cj.variant, cj.rate, j.seed, j.id AS job_id, j.status,
       s.step, s.phase_time_ns AS t_ns, s.density, s.pressure_mpa, s.coordination, s.bonds,
       s.sliding, s.kinetic_energy_zj, s.rotational_energy_zj
FROM samples s
JOIN jobs j ON j.id = s.job_id
JOIN campaign_jobs cj ON cj.job_id = j.id
JOIN current_campaigns c ON c.id = cj.campaign_id
WHERE s.phase = 'post_relax';
