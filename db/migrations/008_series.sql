-- Schema version 8: compact time series (docs/database.md, "Time series").
-- A job's samples are kept as zstd-compressed column blocks of the measured columns only; the
-- `samples` virtual table (module rheosweep_series, in rheosweep and in the loadable extension
-- rheosweep_series.so) shows the same rows and columns as the table it replaces, the derived
-- columns recomputed from the measured ones. The old rows move to the new form job by job after
-- this script (Store::finish_series_migration, one transaction per job): until then they wait in
-- samples_v7, which is dropped when it is empty.

-- One row per job with a stored series: what reading it back needs besides its blocks.
CREATE TABLE series_jobs (
  job_id        TEXT PRIMARY KEY REFERENCES jobs (job_id),
  samples       INTEGER NOT NULL,   -- rows over all blocks
  first_step    INTEGER,
  last_step     INTEGER,
  atoms         INTEGER,            -- N (Z is kept as contact counts over it)
  mean_diameter REAL,               -- of the packing: I = g dbar sqrt(rho_p / P)
  rho_p         REAL,
  head          BLOB NOT NULL       -- the first sample, every column, 38 little-endian doubles
);

-- Up to 4096 consecutive samples of one job (format: common/include/rheo/series_codec.hpp).
CREATE TABLE series_blocks (
  job_id     TEXT NOT NULL REFERENCES jobs (job_id),
  first_step INTEGER NOT NULL,
  last_step  INTEGER NOT NULL,
  samples    INTEGER NOT NULL,
  data       BLOB NOT NULL,
  PRIMARY KEY (job_id, first_step)
);

ALTER TABLE samples RENAME TO samples_v7;
CREATE VIRTUAL TABLE samples USING rheosweep_series;
