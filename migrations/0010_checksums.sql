-- Checksums of stored states (issue 31): the BLAKE3 of a checkpoint's and a
-- snapshot's bytes, written in the same statement as the bytes and checked
-- before every restore. NULL in rows written before this migration: those
-- states still restore, reported as unverified.
-- Append-only: never edit a released migration.
ALTER TABLE checkpoints ADD COLUMN checksum TEXT;
ALTER TABLE snapshots ADD COLUMN checksum TEXT;

-- What was found wrong with a job's stored state and what was done about it
-- (NULL: nothing), e.g. a checkpoint that did not verify, after which the
-- job was restarted and its stored samples discarded.
ALTER TABLE jobs ADD COLUMN integrity TEXT;

-- A finished job's samples_hash: BLAKE3 over every column of every sample
-- of the job, in step order, numbers by their bits (store::verify), written
-- when the job finishes; `sweep merge` and `sweep verify` check it.
ALTER TABLE jobs ADD COLUMN samples_hash TEXT;
