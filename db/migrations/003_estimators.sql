-- Version 3: analysis version 2 (docs/physics.md, "Steady-state estimators").
-- * Status `not_steady`: a run whose steady window failed stationarity or whose transient end
--   was not found. jobs.status gains it by an in-place edit of the table's CHECK constraint
--   (SQLite's documented procedure for loosening a CHECK: widening an IN list changes no stored
--   row); Store::open reopens its connection after a migration so that the edit takes effect.
-- * results is rebuilt (nothing references it) with `not_steady` in its CHECK and the fields
--   of the new analysis: analysis_version (1 for rows recorded before this version; `rheosweep
--   reanalyze` and `rheosweep run` recompute them from the stored series), tr(D)/g with its
--   statistics, and how the precision verdict came out.
PRAGMA writable_schema = ON;
UPDATE sqlite_schema
  SET sql = replace(sql, '''box_guard'',', '''box_guard'', ''not_steady'',')
  WHERE type = 'table' AND name = 'jobs' AND sql NOT LIKE '%not_steady%';
PRAGMA writable_schema = OFF;

CREATE TABLE results_v3 (
  job_id      TEXT PRIMARY KEY REFERENCES jobs (job_id),
  attempt_id  INTEGER NOT NULL REFERENCES attempts (attempt_id),
  status      TEXT NOT NULL CHECK (status IN ('done', 'arrested', 'non_simple_shear', 'box_guard',
                                          'not_steady')),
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
  "trD_g" REAL,
  "trD_g_var" REAL,
  "trD_g_err" REAL,
  "trD_g_n" INTEGER,
  "trD_g_neff" REAL,
  analysis_version INTEGER NOT NULL DEFAULT 1,  -- 1: per-sample means; 2: docs/physics.md
  stop        TEXT,                       -- converged, max_steps, arrested, box_guard
  blocks      INTEGER,                    -- jackknife blocks of the steady window
  block_samples REAL,                     -- samples per block
  tau_int     REAL,                       -- largest correlation time of the key observables
  decorrelated INTEGER,                   -- enough decorrelated blocks (0/1)
  targets_met INTEGER,                    -- every precision target met (0/1)
  stationary  INTEGER,                    -- the stationarity checks passed (0/1)
  shear_rate_window REAL,                 -- time of one sample interval
  mean_diameter REAL,                     -- of the packing (enters I)
  analyzed_at TEXT,                       -- when these statistics were computed
  raw         TEXT NOT NULL               -- the result event (JSON) as last analysed
);
INSERT INTO results_v3 (job_id, attempt_id, status, reason, converged, steps, time, strain, transient_steps, steady_samples, wall_s, series_samples, recorded_at, "I", "I_var", "I_err", "I_n", "I_neff", "I_paper", "I_paper_var", "I_paper_err", "I_paper_n", "I_paper_neff", "shear_rate", "shear_rate_var", "shear_rate_err", "shear_rate_n", "shear_rate_neff", "gdot_paper", "gdot_paper_var", "gdot_paper_err", "gdot_paper_n", "gdot_paper_neff", "mu", "mu_var", "mu_err", "mu_n", "mu_neff", "phi", "phi_var", "phi_err", "phi_n", "phi_neff", "Z", "Z_var", "Z_err", "Z_n", "Z_neff", "a_c", "a_c_var", "a_c_err", "a_c_n", "a_c_neff", "N1_P", "N1_P_var", "N1_P_err", "N1_P_n", "N1_P_neff", "N0_P", "N0_P_var", "N0_P_err", "N0_P_n", "N0_P_neff", "pressure", "pressure_var", "pressure_err", "pressure_n", "pressure_neff", "tau", "tau_var", "tau_err", "tau_n", "tau_neff", "N1", "N1_var", "N1_err", "N1_n", "N1_neff", "N0", "N0_var", "N0_err", "N0_n", "N0_neff", "beta", "beta_var", "beta_err", "beta_n", "beta_neff", "ke", "ke_var", "ke_err", "ke_n", "ke_neff", "lx", "lx_var", "lx_err", "lx_n", "lx_neff", "ly", "ly_var", "ly_err", "ly_n", "ly_neff", "lz", "lz_var", "lz_err", "lz_n", "lz_neff", "D_trace", "D_trace_var", "D_trace_err", "D_trace_n", "D_trace_neff", raw)
  SELECT job_id, attempt_id, status, reason, converged, steps, time, strain, transient_steps, steady_samples, wall_s, series_samples, recorded_at, "I", "I_var", "I_err", "I_n", "I_neff", "I_paper", "I_paper_var", "I_paper_err", "I_paper_n", "I_paper_neff", "shear_rate", "shear_rate_var", "shear_rate_err", "shear_rate_n", "shear_rate_neff", "gdot_paper", "gdot_paper_var", "gdot_paper_err", "gdot_paper_n", "gdot_paper_neff", "mu", "mu_var", "mu_err", "mu_n", "mu_neff", "phi", "phi_var", "phi_err", "phi_n", "phi_neff", "Z", "Z_var", "Z_err", "Z_n", "Z_neff", "a_c", "a_c_var", "a_c_err", "a_c_n", "a_c_neff", "N1_P", "N1_P_var", "N1_P_err", "N1_P_n", "N1_P_neff", "N0_P", "N0_P_var", "N0_P_err", "N0_P_n", "N0_P_neff", "pressure", "pressure_var", "pressure_err", "pressure_n", "pressure_neff", "tau", "tau_var", "tau_err", "tau_n", "tau_neff", "N1", "N1_var", "N1_err", "N1_n", "N1_neff", "N0", "N0_var", "N0_err", "N0_n", "N0_neff", "beta", "beta_var", "beta_err", "beta_n", "beta_neff", "ke", "ke_var", "ke_err", "ke_n", "ke_neff", "lx", "lx_var", "lx_err", "lx_n", "lx_neff", "ly", "ly_var", "ly_err", "ly_n", "ly_neff", "lz", "lz_var", "lz_err", "lz_n", "lz_neff", "D_trace", "D_trace_var", "D_trace_err", "D_trace_n", "D_trace_neff", raw FROM results;
DROP TABLE results;
ALTER TABLE results_v3 RENAME TO results;
