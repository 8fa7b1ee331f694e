-- The energy ledger of every job (issue 15), per sample: counted from the
-- start of the job, at the last step of the sample's block (not a mean), zJ.
-- work: done on the particles by the compression; viscous, slip, breakage:
-- taken by the dashpots, by Coulomb slip, by broken bonds; held_*: what the
-- particles hold (kinetic = translational + rotational, Hertz, tangential
-- springs, bonds, Hamaker); imbalance = work - (held - held at the start) -
-- dissipated. NULL for samples stored before the ledger.
-- Append-only: never edit a released migration.
ALTER TABLE samples ADD COLUMN work_zj REAL;
ALTER TABLE samples ADD COLUMN viscous_zj REAL;
ALTER TABLE samples ADD COLUMN slip_zj REAL;
ALTER TABLE samples ADD COLUMN breakage_zj REAL;
ALTER TABLE samples ADD COLUMN held_kinetic_zj REAL;
ALTER TABLE samples ADD COLUMN held_normal_zj REAL;
ALTER TABLE samples ADD COLUMN held_tangential_zj REAL;
ALTER TABLE samples ADD COLUMN held_bond_zj REAL;
ALTER TABLE samples ADD COLUMN held_hamaker_zj REAL;
ALTER TABLE samples ADD COLUMN imbalance_zj REAL;

-- The job summary of the ledger: its last sample, per job. relative_imbalance
-- is the imbalance over the largest of the work done, the energy dissipated
-- and the energy held (in magnitude): the accuracy figure.
CREATE VIEW energy_ledger AS
SELECT j.id AS job_id, j.status, j.strain_per_step, j.seed, j.particles,
       s.step, s.phase, s.time_ns,
       s.work_zj, s.viscous_zj, s.slip_zj, s.breakage_zj,
       s.viscous_zj + s.slip_zj + s.breakage_zj AS dissipated_zj,
       s.held_kinetic_zj + s.held_normal_zj + s.held_tangential_zj + s.held_bond_zj
           + s.held_hamaker_zj AS held_zj,
       s.imbalance_zj,
       s.imbalance_zj / NULLIF(MAX(ABS(s.work_zj), s.viscous_zj + s.slip_zj + s.breakage_zj,
           ABS(s.held_kinetic_zj + s.held_normal_zj + s.held_tangential_zj + s.held_bond_zj
               + s.held_hamaker_zj)), 0) AS relative_imbalance
FROM jobs j
JOIN samples s ON s.job_id = j.id
WHERE s.work_zj IS NOT NULL
  AND s.step = (SELECT MAX(step) FROM samples WHERE job_id = j.id);
