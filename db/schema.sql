-- rheosweep database, schema version 1 (the base every migration starts from).
-- Applied to an empty database in one transaction; db/migrations/NNN_*.sql bring it to the
-- current version (PRAGMA user_version); db/views.sql is re-created on every read-write open.
-- Reference: docs/database.md. Column lists of `results` and `samples` follow
-- common/include/rheo/series_format.hpp (kStatObservables, kSeriesColumns); store_tests checks
-- that they agree.

CREATE TABLE campaigns (
  campaign_id INTEGER PRIMARY KEY,
  name        TEXT NOT NULL UNIQUE,
  file        TEXT NOT NULL DEFAULT '',
  source      TEXT NOT NULL,              -- the campaign document (JSON) as last synced
  hash        TEXT NOT NULL,              -- FNV-1a 64 of the canonical source, hex
  created_at  TEXT NOT NULL,
  updated_at  TEXT NOT NULL
);

CREATE TABLE jobs (
  job_id      TEXT PRIMARY KEY,           -- identity hash of everything that changes the physics
  N           INTEGER NOT NULL,
  P           REAL NOT NULL,
  mu_ext      REAL NOT NULL,
  realization INTEGER NOT NULL,
  seed        INTEGER NOT NULL,
  spec        TEXT NOT NULL,              -- JOB.json document (JSON, without job_dir)
  job_dir     TEXT NOT NULL,
  status      TEXT NOT NULL DEFAULT 'pending' CHECK (status IN
                ('pending', 'running', 'done', 'arrested', 'non_simple_shear', 'box_guard',
                 'failed')),
  cost        REAL NOT NULL DEFAULT 0,
  message     TEXT NOT NULL DEFAULT '',   -- last failure reason
  attempts    INTEGER NOT NULL DEFAULT 0, -- attempts started so far
  last_checkpoint_step INTEGER,           -- NULL: no checkpoint recorded
  created_at  TEXT NOT NULL
);
CREATE INDEX jobs_by_status ON jobs (status);
CREATE INDEX jobs_by_point ON jobs (P, N, mu_ext);

CREATE TABLE campaign_jobs (
  campaign_id INTEGER NOT NULL REFERENCES campaigns (campaign_id) ON DELETE CASCADE,
  job_id      TEXT NOT NULL REFERENCES jobs (job_id),
  state_index INTEGER NOT NULL,
  in_campaign INTEGER NOT NULL DEFAULT 1 CHECK (in_campaign IN (0, 1)),
  PRIMARY KEY (campaign_id, job_id)
) WITHOUT ROWID;
CREATE INDEX campaign_jobs_by_job ON campaign_jobs (job_id);

CREATE TABLE attempts (
  attempt_id  INTEGER PRIMARY KEY,
  job_id      TEXT NOT NULL REFERENCES jobs (job_id),
  started_at  TEXT NOT NULL,
  ended_at    TEXT,                       -- NULL while the attempt is open
  host        TEXT NOT NULL DEFAULT '',
  pid         INTEGER NOT NULL DEFAULT 0,
  executor    TEXT NOT NULL,
  external_id TEXT NOT NULL DEFAULT '',
  exit_code   INTEGER,
  outcome     TEXT NOT NULL DEFAULT '',   -- result, checkpointed, crashed, timeout, lost, ...
  message     TEXT NOT NULL DEFAULT '',
  last_checkpoint_step INTEGER
);
CREATE INDEX attempts_by_job ON attempts (job_id);
CREATE INDEX attempts_open ON attempts (attempt_id) WHERE ended_at IS NULL;

-- At most one result per job (the primary key): a finished simulation is never recorded twice.
-- For each observable X of kStatObservables: steady-state mean X, population variance X_var,
-- standard error X_err (block-averaging plateau), samples X_n, effective samples X_neff.
CREATE TABLE results (
  job_id      TEXT PRIMARY KEY REFERENCES jobs (job_id),
  attempt_id  INTEGER NOT NULL REFERENCES attempts (attempt_id),
  status      TEXT NOT NULL CHECK (status IN ('done', 'arrested', 'non_simple_shear', 'box_guard')),
  reason      TEXT NOT NULL DEFAULT '',
  converged   INTEGER NOT NULL CHECK (converged IN (0, 1)),
  steps       INTEGER NOT NULL,
  time        REAL,
  strain      REAL,
  transient_steps INTEGER,
  steady_samples  INTEGER,
  wall_s      REAL,
  series_samples  INTEGER NOT NULL,       -- rows imported into samples
  recorded_at TEXT NOT NULL,
  "I" REAL,
  "I_var" REAL,
  "I_err" REAL,
  "I_n" INTEGER,
  "I_neff" REAL,
  "I_paper" REAL,
  "I_paper_var" REAL,
  "I_paper_err" REAL,
  "I_paper_n" INTEGER,
  "I_paper_neff" REAL,
  "shear_rate" REAL,
  "shear_rate_var" REAL,
  "shear_rate_err" REAL,
  "shear_rate_n" INTEGER,
  "shear_rate_neff" REAL,
  "gdot_paper" REAL,
  "gdot_paper_var" REAL,
  "gdot_paper_err" REAL,
  "gdot_paper_n" INTEGER,
  "gdot_paper_neff" REAL,
  "mu" REAL,
  "mu_var" REAL,
  "mu_err" REAL,
  "mu_n" INTEGER,
  "mu_neff" REAL,
  "phi" REAL,
  "phi_var" REAL,
  "phi_err" REAL,
  "phi_n" INTEGER,
  "phi_neff" REAL,
  "Z" REAL,
  "Z_var" REAL,
  "Z_err" REAL,
  "Z_n" INTEGER,
  "Z_neff" REAL,
  "a_c" REAL,
  "a_c_var" REAL,
  "a_c_err" REAL,
  "a_c_n" INTEGER,
  "a_c_neff" REAL,
  "N1_P" REAL,
  "N1_P_var" REAL,
  "N1_P_err" REAL,
  "N1_P_n" INTEGER,
  "N1_P_neff" REAL,
  "N0_P" REAL,
  "N0_P_var" REAL,
  "N0_P_err" REAL,
  "N0_P_n" INTEGER,
  "N0_P_neff" REAL,
  "pressure" REAL,
  "pressure_var" REAL,
  "pressure_err" REAL,
  "pressure_n" INTEGER,
  "pressure_neff" REAL,
  "tau" REAL,
  "tau_var" REAL,
  "tau_err" REAL,
  "tau_n" INTEGER,
  "tau_neff" REAL,
  "N1" REAL,
  "N1_var" REAL,
  "N1_err" REAL,
  "N1_n" INTEGER,
  "N1_neff" REAL,
  "N0" REAL,
  "N0_var" REAL,
  "N0_err" REAL,
  "N0_n" INTEGER,
  "N0_neff" REAL,
  "beta" REAL,
  "beta_var" REAL,
  "beta_err" REAL,
  "beta_n" INTEGER,
  "beta_neff" REAL,
  "ke" REAL,
  "ke_var" REAL,
  "ke_err" REAL,
  "ke_n" INTEGER,
  "ke_neff" REAL,
  "lx" REAL,
  "lx_var" REAL,
  "lx_err" REAL,
  "lx_n" INTEGER,
  "lx_neff" REAL,
  "ly" REAL,
  "ly_var" REAL,
  "ly_err" REAL,
  "ly_n" INTEGER,
  "ly_neff" REAL,
  "lz" REAL,
  "lz_var" REAL,
  "lz_err" REAL,
  "lz_n" INTEGER,
  "lz_neff" REAL,
  "D_trace" REAL,
  "D_trace_var" REAL,
  "D_trace_err" REAL,
  "D_trace_n" INTEGER,
  "D_trace_neff" REAL,
  raw         TEXT NOT NULL               -- the worker's result event (JSON); last, as it is long
);

-- The time series imported from each worker's series.csv (one row per sample).
CREATE TABLE samples (
  job_id TEXT NOT NULL REFERENCES jobs (job_id),
  "step" INTEGER NOT NULL,
  "time" REAL,
  "strain" REAL,
  "shear_rate" REAL,
  "gdot_paper" REAL,
  "I" REAL,
  "I_paper" REAL,
  "mu" REAL,
  "N1_P" REAL,
  "N0_P" REAL,
  "pressure" REAL,
  "tau" REAL,
  "N1" REAL,
  "N0" REAL,
  "phi" REAL,
  "Z" REAL,
  "a_c" REAL,
  "fabric_xx" REAL,
  "fabric_yy" REAL,
  "fabric_zz" REAL,
  "fabric_xy" REAL,
  "fabric_xz" REAL,
  "fabric_yz" REAL,
  "beta" REAL,
  "ke" REAL,
  "lx" REAL,
  "ly" REAL,
  "lz" REAL,
  "xy" REAL,
  "xz" REAL,
  "yz" REAL,
  "sigma_xx" REAL,
  "sigma_yy" REAL,
  "sigma_zz" REAL,
  "sigma_xy" REAL,
  "sigma_xz" REAL,
  "sigma_yz" REAL,
  "D_trace" REAL,
  PRIMARY KEY (job_id, step)
) WITHOUT ROWID;
