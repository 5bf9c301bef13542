-- Public views: stable names that users' SQL relies on (docs/database.md). Re-created
-- whenever the orchestrator opens the database for writing, so they always match the tables.
-- Column lists follow kStatObservables (common/include/rheo/series_format.hpp); store_tests
-- checks that they agree.
DROP VIEW IF EXISTS points;
DROP VIEW IF EXISTS jamming;
DROP VIEW IF EXISTS runs;
DROP VIEW IF EXISTS targets;

-- One row per simulation (job). `campaign` is the campaign the job currently belongs to (for a
-- job dropped from every campaign: the last one it belonged to); in_campaign = 0 marks jobs no
-- longer part of any campaign (e.g. after a protocol change), kept with their results.
-- kind (last, so that earlier columns keep their places): 'shear' or 'isotropic' (a
-- jamming-reference job, mu_ext 0; see the `jamming` view). disturbances (after it): the
-- number of disturbance events the analysis found in the run (docs/physics.md; their steps
-- and sizes are in results.raw, '$.disturbances').
CREATE VIEW runs AS
SELECT
  j.job_id, j.P, j.N, j.mu_ext, j.realization, j.status,
  r."I", r."I_var", r."I_err",
  r."I_paper", r."I_paper_var", r."I_paper_err",
  r."shear_rate", r."shear_rate_var", r."shear_rate_err",
  r."gdot_paper", r."gdot_paper_var", r."gdot_paper_err",
  r."mu", r."mu_var", r."mu_err",
  r."phi", r."phi_var", r."phi_err",
  r."Z", r."Z_var", r."Z_err",
  r."a_c", r."a_c_var", r."a_c_err",
  r."N1_P", r."N1_P_var", r."N1_P_err",
  r."N0_P", r."N0_P_var", r."N0_P_err",
  r."pressure", r."pressure_var", r."pressure_err",
  r."tau", r."tau_var", r."tau_err",
  r."N1", r."N1_var", r."N1_err",
  r."N0", r."N0_var", r."N0_err",
  r."beta", r."beta_var", r."beta_err",
  r."ke", r."ke_var", r."ke_err",
  r."lx", r."lx_var", r."lx_err",
  r."ly", r."ly_var", r."ly_err",
  r."lz", r."lz_var", r."lz_err",
  r."D_trace", r."D_trace_var", r."D_trace_err",
  r."trD_g", r."trD_g_var", r."trD_g_err",
  r.converged, r.steps, r.time, r.strain, r.transient_steps, r.steady_samples, r.wall_s,
  r.analysis_version, r.stop, r.targets_met, r.stationary, r.decorrelated, r.blocks,
  r.block_samples, r.tau_int, r.shear_rate_window,
  CASE WHEN r.job_id IS NULL OR r.reason = '' THEN j.message ELSE r.reason END AS reason,
  j.seed, j.attempts, j.cost, j.job_dir,
  (SELECT c.name FROM campaign_jobs cj JOIN campaigns c USING (campaign_id)
    WHERE cj.job_id = j.job_id ORDER BY cj.in_campaign DESC, cj.campaign_id DESC LIMIT 1)
    AS campaign,
  coalesce((SELECT max(cj.in_campaign) FROM campaign_jobs cj WHERE cj.job_id = j.job_id), 0)
    AS in_campaign,
  coalesce((SELECT pj.role FROM placement_jobs pj WHERE pj.job_id = j.job_id
    ORDER BY pj.campaign_id DESC, pj.target LIMIT 1), 'grid') AS placement,
  (SELECT pj.target FROM placement_jobs pj WHERE pj.job_id = j.job_id AND pj.role <> 'arrest'
    ORDER BY pj.campaign_id DESC, pj.target LIMIT 1) AS I_target,
  j.kind,
  CASE WHEN r.job_id IS NULL THEN NULL
       ELSE coalesce(json_array_length(r.raw, '$.disturbances'), 0) END AS disturbances
FROM jobs j LEFT JOIN results r ON r.job_id = j.job_id;

-- One row per (campaign, state, P, N, mu_ext) over the shear jobs currently in the campaign
-- (isotropic jobs are the jamming reference: the `jamming` view).
-- X: mean over the realizations that are done (mean of means); X_spread: sample standard
-- deviation of those means (NULL with fewer than 2); X_err: the larger of the propagated block
-- errors sqrt(sum X_err_i^2)/n and X_spread/sqrt(n). usable = 1 only when every realization of
-- the point is done (none arrested, left simple shear, hit the box guard, failed or unfinished).
CREATE VIEW points AS
WITH member AS (
  SELECT c.name AS campaign, cj.state_index, j.P, j.N, j.mu_ext, j.status AS job_status,
    r.analysis_version,
    r."I", r."I_err",
    r."I_paper", r."I_paper_err",
    r."shear_rate", r."shear_rate_err",
    r."gdot_paper", r."gdot_paper_err",
    r."mu", r."mu_err",
    r."phi", r."phi_err",
    r."Z", r."Z_err",
    r."a_c", r."a_c_err",
    r."N1_P", r."N1_P_err",
    r."N0_P", r."N0_P_err",
    r."pressure", r."pressure_err",
    r."tau", r."tau_err",
    r."N1", r."N1_err",
    r."N0", r."N0_err",
    r."beta", r."beta_err",
    r."ke", r."ke_err",
    r."lx", r."lx_err",
    r."ly", r."ly_err",
    r."lz", r."lz_err",
    r."D_trace", r."D_trace_err",
    r."trD_g", r."trD_g_err"
  FROM campaign_jobs cj
  JOIN campaigns c ON c.campaign_id = cj.campaign_id
  JOIN jobs j ON j.job_id = cj.job_id
  LEFT JOIN results r ON r.job_id = j.job_id AND j.status = 'done'
  WHERE cj.in_campaign = 1 AND j.kind = 'shear'
), centred AS (
  SELECT m.*,
    m."I" - avg(m."I") OVER point AS "I_d",
    m."I_paper" - avg(m."I_paper") OVER point AS "I_paper_d",
    m."shear_rate" - avg(m."shear_rate") OVER point AS "shear_rate_d",
    m."gdot_paper" - avg(m."gdot_paper") OVER point AS "gdot_paper_d",
    m."mu" - avg(m."mu") OVER point AS "mu_d",
    m."phi" - avg(m."phi") OVER point AS "phi_d",
    m."Z" - avg(m."Z") OVER point AS "Z_d",
    m."a_c" - avg(m."a_c") OVER point AS "a_c_d",
    m."N1_P" - avg(m."N1_P") OVER point AS "N1_P_d",
    m."N0_P" - avg(m."N0_P") OVER point AS "N0_P_d",
    m."pressure" - avg(m."pressure") OVER point AS "pressure_d",
    m."tau" - avg(m."tau") OVER point AS "tau_d",
    m."N1" - avg(m."N1") OVER point AS "N1_d",
    m."N0" - avg(m."N0") OVER point AS "N0_d",
    m."beta" - avg(m."beta") OVER point AS "beta_d",
    m."ke" - avg(m."ke") OVER point AS "ke_d",
    m."lx" - avg(m."lx") OVER point AS "lx_d",
    m."ly" - avg(m."ly") OVER point AS "ly_d",
    m."lz" - avg(m."lz") OVER point AS "lz_d",
    m."D_trace" - avg(m."D_trace") OVER point AS "D_trace_d",
    m."trD_g" - avg(m."trD_g") OVER point AS "trD_g_d"
  FROM member m
  WINDOW point AS (PARTITION BY campaign, state_index, P, N, mu_ext)
), grouped AS (
  SELECT campaign, state_index, P, N, mu_ext,
    count(*) AS n_realizations,
    sum(job_status = 'done') AS n_done,
    sum(job_status = 'arrested') AS n_arrested,
    sum(job_status IN ('non_simple_shear', 'box_guard')) AS n_not_simple_shear,
    sum(job_status = 'not_steady') AS n_not_steady,
    min(analysis_version) AS analysis_version,
    sum(job_status = 'failed') AS n_failed,
    avg("I") AS "I", count("I") AS "I_k", sum("I_d" * "I_d") AS "I_ss",
    sum("I_err" * "I_err") AS "I_e2",
    avg("I_paper") AS "I_paper", count("I_paper") AS "I_paper_k", sum("I_paper_d" * "I_paper_d") AS "I_paper_ss",
    sum("I_paper_err" * "I_paper_err") AS "I_paper_e2",
    avg("shear_rate") AS "shear_rate", count("shear_rate") AS "shear_rate_k", sum("shear_rate_d" * "shear_rate_d") AS "shear_rate_ss",
    sum("shear_rate_err" * "shear_rate_err") AS "shear_rate_e2",
    avg("gdot_paper") AS "gdot_paper", count("gdot_paper") AS "gdot_paper_k", sum("gdot_paper_d" * "gdot_paper_d") AS "gdot_paper_ss",
    sum("gdot_paper_err" * "gdot_paper_err") AS "gdot_paper_e2",
    avg("mu") AS "mu", count("mu") AS "mu_k", sum("mu_d" * "mu_d") AS "mu_ss",
    sum("mu_err" * "mu_err") AS "mu_e2",
    avg("phi") AS "phi", count("phi") AS "phi_k", sum("phi_d" * "phi_d") AS "phi_ss",
    sum("phi_err" * "phi_err") AS "phi_e2",
    avg("Z") AS "Z", count("Z") AS "Z_k", sum("Z_d" * "Z_d") AS "Z_ss",
    sum("Z_err" * "Z_err") AS "Z_e2",
    avg("a_c") AS "a_c", count("a_c") AS "a_c_k", sum("a_c_d" * "a_c_d") AS "a_c_ss",
    sum("a_c_err" * "a_c_err") AS "a_c_e2",
    avg("N1_P") AS "N1_P", count("N1_P") AS "N1_P_k", sum("N1_P_d" * "N1_P_d") AS "N1_P_ss",
    sum("N1_P_err" * "N1_P_err") AS "N1_P_e2",
    avg("N0_P") AS "N0_P", count("N0_P") AS "N0_P_k", sum("N0_P_d" * "N0_P_d") AS "N0_P_ss",
    sum("N0_P_err" * "N0_P_err") AS "N0_P_e2",
    avg("pressure") AS "pressure", count("pressure") AS "pressure_k", sum("pressure_d" * "pressure_d") AS "pressure_ss",
    sum("pressure_err" * "pressure_err") AS "pressure_e2",
    avg("tau") AS "tau", count("tau") AS "tau_k", sum("tau_d" * "tau_d") AS "tau_ss",
    sum("tau_err" * "tau_err") AS "tau_e2",
    avg("N1") AS "N1", count("N1") AS "N1_k", sum("N1_d" * "N1_d") AS "N1_ss",
    sum("N1_err" * "N1_err") AS "N1_e2",
    avg("N0") AS "N0", count("N0") AS "N0_k", sum("N0_d" * "N0_d") AS "N0_ss",
    sum("N0_err" * "N0_err") AS "N0_e2",
    avg("beta") AS "beta", count("beta") AS "beta_k", sum("beta_d" * "beta_d") AS "beta_ss",
    sum("beta_err" * "beta_err") AS "beta_e2",
    avg("ke") AS "ke", count("ke") AS "ke_k", sum("ke_d" * "ke_d") AS "ke_ss",
    sum("ke_err" * "ke_err") AS "ke_e2",
    avg("lx") AS "lx", count("lx") AS "lx_k", sum("lx_d" * "lx_d") AS "lx_ss",
    sum("lx_err" * "lx_err") AS "lx_e2",
    avg("ly") AS "ly", count("ly") AS "ly_k", sum("ly_d" * "ly_d") AS "ly_ss",
    sum("ly_err" * "ly_err") AS "ly_e2",
    avg("lz") AS "lz", count("lz") AS "lz_k", sum("lz_d" * "lz_d") AS "lz_ss",
    sum("lz_err" * "lz_err") AS "lz_e2",
    avg("D_trace") AS "D_trace", count("D_trace") AS "D_trace_k", sum("D_trace_d" * "D_trace_d") AS "D_trace_ss",
    avg("trD_g") AS "trD_g", count("trD_g") AS "trD_g_k", sum("trD_g_d" * "trD_g_d") AS "trD_g_ss",
    sum("D_trace_err" * "D_trace_err") AS "D_trace_e2",
    sum("trD_g_err" * "trD_g_err") AS "trD_g_e2"
  FROM centred GROUP BY campaign, state_index, P, N, mu_ext
), spread AS (
  SELECT *,
    CASE WHEN "I_k" > 1 THEN sqrt("I_ss" / ("I_k" - 1)) END AS "I_spread",
    CASE WHEN "I_paper_k" > 1 THEN sqrt("I_paper_ss" / ("I_paper_k" - 1)) END AS "I_paper_spread",
    CASE WHEN "shear_rate_k" > 1 THEN sqrt("shear_rate_ss" / ("shear_rate_k" - 1)) END AS "shear_rate_spread",
    CASE WHEN "gdot_paper_k" > 1 THEN sqrt("gdot_paper_ss" / ("gdot_paper_k" - 1)) END AS "gdot_paper_spread",
    CASE WHEN "mu_k" > 1 THEN sqrt("mu_ss" / ("mu_k" - 1)) END AS "mu_spread",
    CASE WHEN "phi_k" > 1 THEN sqrt("phi_ss" / ("phi_k" - 1)) END AS "phi_spread",
    CASE WHEN "Z_k" > 1 THEN sqrt("Z_ss" / ("Z_k" - 1)) END AS "Z_spread",
    CASE WHEN "a_c_k" > 1 THEN sqrt("a_c_ss" / ("a_c_k" - 1)) END AS "a_c_spread",
    CASE WHEN "N1_P_k" > 1 THEN sqrt("N1_P_ss" / ("N1_P_k" - 1)) END AS "N1_P_spread",
    CASE WHEN "N0_P_k" > 1 THEN sqrt("N0_P_ss" / ("N0_P_k" - 1)) END AS "N0_P_spread",
    CASE WHEN "pressure_k" > 1 THEN sqrt("pressure_ss" / ("pressure_k" - 1)) END AS "pressure_spread",
    CASE WHEN "tau_k" > 1 THEN sqrt("tau_ss" / ("tau_k" - 1)) END AS "tau_spread",
    CASE WHEN "N1_k" > 1 THEN sqrt("N1_ss" / ("N1_k" - 1)) END AS "N1_spread",
    CASE WHEN "N0_k" > 1 THEN sqrt("N0_ss" / ("N0_k" - 1)) END AS "N0_spread",
    CASE WHEN "beta_k" > 1 THEN sqrt("beta_ss" / ("beta_k" - 1)) END AS "beta_spread",
    CASE WHEN "ke_k" > 1 THEN sqrt("ke_ss" / ("ke_k" - 1)) END AS "ke_spread",
    CASE WHEN "lx_k" > 1 THEN sqrt("lx_ss" / ("lx_k" - 1)) END AS "lx_spread",
    CASE WHEN "ly_k" > 1 THEN sqrt("ly_ss" / ("ly_k" - 1)) END AS "ly_spread",
    CASE WHEN "lz_k" > 1 THEN sqrt("lz_ss" / ("lz_k" - 1)) END AS "lz_spread",
    CASE WHEN "D_trace_k" > 1 THEN sqrt("D_trace_ss" / ("D_trace_k" - 1)) END AS "D_trace_spread",
    CASE WHEN "trD_g_k" > 1 THEN sqrt("trD_g_ss" / ("trD_g_k" - 1)) END AS "trD_g_spread"
  FROM grouped
)
SELECT campaign, state_index, P, N, mu_ext, n_realizations, n_done, n_arrested,
  n_not_simple_shear, n_not_steady, n_failed, (n_done = n_realizations) AS usable,
  analysis_version,
  "I", "I_spread",
  CASE WHEN "I_k" > 0 THEN max(sqrt("I_e2") / "I_k", coalesce("I_spread", 0.0) / sqrt("I_k")) END AS "I_err",
  "I_paper", "I_paper_spread",
  CASE WHEN "I_paper_k" > 0 THEN max(sqrt("I_paper_e2") / "I_paper_k", coalesce("I_paper_spread", 0.0) / sqrt("I_paper_k")) END AS "I_paper_err",
  "shear_rate", "shear_rate_spread",
  CASE WHEN "shear_rate_k" > 0 THEN max(sqrt("shear_rate_e2") / "shear_rate_k", coalesce("shear_rate_spread", 0.0) / sqrt("shear_rate_k")) END AS "shear_rate_err",
  "gdot_paper", "gdot_paper_spread",
  CASE WHEN "gdot_paper_k" > 0 THEN max(sqrt("gdot_paper_e2") / "gdot_paper_k", coalesce("gdot_paper_spread", 0.0) / sqrt("gdot_paper_k")) END AS "gdot_paper_err",
  "mu", "mu_spread",
  CASE WHEN "mu_k" > 0 THEN max(sqrt("mu_e2") / "mu_k", coalesce("mu_spread", 0.0) / sqrt("mu_k")) END AS "mu_err",
  "phi", "phi_spread",
  CASE WHEN "phi_k" > 0 THEN max(sqrt("phi_e2") / "phi_k", coalesce("phi_spread", 0.0) / sqrt("phi_k")) END AS "phi_err",
  "Z", "Z_spread",
  CASE WHEN "Z_k" > 0 THEN max(sqrt("Z_e2") / "Z_k", coalesce("Z_spread", 0.0) / sqrt("Z_k")) END AS "Z_err",
  "a_c", "a_c_spread",
  CASE WHEN "a_c_k" > 0 THEN max(sqrt("a_c_e2") / "a_c_k", coalesce("a_c_spread", 0.0) / sqrt("a_c_k")) END AS "a_c_err",
  "N1_P", "N1_P_spread",
  CASE WHEN "N1_P_k" > 0 THEN max(sqrt("N1_P_e2") / "N1_P_k", coalesce("N1_P_spread", 0.0) / sqrt("N1_P_k")) END AS "N1_P_err",
  "N0_P", "N0_P_spread",
  CASE WHEN "N0_P_k" > 0 THEN max(sqrt("N0_P_e2") / "N0_P_k", coalesce("N0_P_spread", 0.0) / sqrt("N0_P_k")) END AS "N0_P_err",
  "pressure", "pressure_spread",
  CASE WHEN "pressure_k" > 0 THEN max(sqrt("pressure_e2") / "pressure_k", coalesce("pressure_spread", 0.0) / sqrt("pressure_k")) END AS "pressure_err",
  "tau", "tau_spread",
  CASE WHEN "tau_k" > 0 THEN max(sqrt("tau_e2") / "tau_k", coalesce("tau_spread", 0.0) / sqrt("tau_k")) END AS "tau_err",
  "N1", "N1_spread",
  CASE WHEN "N1_k" > 0 THEN max(sqrt("N1_e2") / "N1_k", coalesce("N1_spread", 0.0) / sqrt("N1_k")) END AS "N1_err",
  "N0", "N0_spread",
  CASE WHEN "N0_k" > 0 THEN max(sqrt("N0_e2") / "N0_k", coalesce("N0_spread", 0.0) / sqrt("N0_k")) END AS "N0_err",
  "beta", "beta_spread",
  CASE WHEN "beta_k" > 0 THEN max(sqrt("beta_e2") / "beta_k", coalesce("beta_spread", 0.0) / sqrt("beta_k")) END AS "beta_err",
  "ke", "ke_spread",
  CASE WHEN "ke_k" > 0 THEN max(sqrt("ke_e2") / "ke_k", coalesce("ke_spread", 0.0) / sqrt("ke_k")) END AS "ke_err",
  "lx", "lx_spread",
  CASE WHEN "lx_k" > 0 THEN max(sqrt("lx_e2") / "lx_k", coalesce("lx_spread", 0.0) / sqrt("lx_k")) END AS "lx_err",
  "ly", "ly_spread",
  CASE WHEN "ly_k" > 0 THEN max(sqrt("ly_e2") / "ly_k", coalesce("ly_spread", 0.0) / sqrt("ly_k")) END AS "ly_err",
  "lz", "lz_spread",
  CASE WHEN "lz_k" > 0 THEN max(sqrt("lz_e2") / "lz_k", coalesce("lz_spread", 0.0) / sqrt("lz_k")) END AS "lz_err",
  "D_trace", "D_trace_spread",
  CASE WHEN "D_trace_k" > 0 THEN max(sqrt("D_trace_e2") / "D_trace_k", coalesce("D_trace_spread", 0.0) / sqrt("D_trace_k")) END AS "D_trace_err",
  "trD_g", "trD_g_spread",
  CASE WHEN "trD_g_k" > 0 THEN max(sqrt("trD_g_e2") / "trD_g_k", coalesce("trD_g_spread", 0.0) / sqrt("trD_g_k")) END AS "trD_g_err"
FROM spread;

-- The jamming reference: one row per (campaign, state, P, N) with isotropic jobs currently in
-- the campaign. Z_J, phi_J (and the jammed packing's pressure and a_c): means over the jammed
-- realizations (status done); X_spread: their sample standard deviation (NULL with fewer than
-- 2); X_err: spread / sqrt(n), NULL with fewer than 2 jammed realizations (one packing says
-- nothing about the realization-to-realization scatter, which is the whole error here).
CREATE VIEW jamming AS
WITH member AS (
  SELECT c.name AS campaign, cj.state_index, j.P, j.N, j.status AS job_status,
    r."Z", r."phi", r."pressure", r."a_c", r.steps
  FROM campaign_jobs cj
  JOIN campaigns c ON c.campaign_id = cj.campaign_id
  JOIN jobs j ON j.job_id = cj.job_id
  LEFT JOIN results r ON r.job_id = j.job_id AND j.status = 'done'
  WHERE cj.in_campaign = 1 AND j.kind = 'isotropic'
), centred AS (
  SELECT m.*,
    m."Z" - avg(m."Z") OVER state AS "Z_d",
    m."phi" - avg(m."phi") OVER state AS "phi_d"
  FROM member m
  WINDOW state AS (PARTITION BY campaign, state_index, P, N)
), grouped AS (
  SELECT campaign, state_index, P, N,
    count(*) AS n_realizations,
    sum(job_status = 'done') AS n_jammed,
    sum(job_status = 'failed') AS n_failed,
    count("Z") AS k,
    avg("Z") AS "Z_J", sum("Z_d" * "Z_d") AS "Z_ss",
    avg("phi") AS "phi_J", sum("phi_d" * "phi_d") AS "phi_ss",
    avg("pressure") AS "pressure", avg("a_c") AS "a_c", avg(steps) AS steps
  FROM centred GROUP BY campaign, state_index, P, N
)
SELECT campaign, state_index, P, N, n_realizations, n_jammed, n_failed,
  "Z_J",
  CASE WHEN k > 1 THEN sqrt("Z_ss" / (k - 1)) END AS "Z_J_spread",
  CASE WHEN k > 1 THEN sqrt("Z_ss" / (k - 1)) / sqrt(k) END AS "Z_J_err",
  "phi_J",
  CASE WHEN k > 1 THEN sqrt("phi_ss" / (k - 1)) END AS "phi_J_spread",
  CASE WHEN k > 1 THEN sqrt("phi_ss" / (k - 1)) / sqrt(k) END AS "phi_J_err",
  "pressure", "a_c", steps
FROM grouped;

-- Fits written by `rheosweep fit` (tables of db/migrations/004_fits.sql; docs/analysis.md).
-- Recomputed on demand: run `rheosweep fit --db FILE` again after new results.
DROP VIEW IF EXISTS fits;
DROP VIEW IF EXISTS fit_agreement;
DROP VIEW IF EXISTS fluctuation_fits;
DROP VIEW IF EXISTS zhat_fits;
CREATE VIEW fits AS
SELECT campaign, variant, P, N, pooled, members, n_points, n_excluded,
  mu_c, mu_c_err, A_mu, A_mu_err, alpha_mu, alpha_mu_err, alpha_mu_fixed, R2_mu, chi2_mu, ok_mu,
  phi_c, phi_c_err, A_phi, A_phi_err, alpha_phi, alpha_phi_err, alpha_phi_fixed, R2_phi,
  chi2_phi, ok_phi, message, I_convention, I_min, I_max, fitted_at
FROM analysis_fits;
CREATE VIEW fit_agreement AS
SELECT campaign, variant, parameter, P_max, n_states, mean, mean_err, chi2, dof, p_value, agree,
  message, fitted_at
FROM analysis_agreement;
CREATE VIEW fluctuation_fits AS
SELECT campaign, property, range, a, b, c, I_lo, I_hi, n_points, d, d_err, e, e_err, log10_K,
  log10_K_err, R2, ok, paper_d, paper_d_err, paper_e, message, I_convention, fitted_at
FROM analysis_fluctuation_fits;

-- How each I target and arrest boundary of a campaign stands (docs/placement.md): written by
-- `run` after every result of a state with I_target or arrest_boundary.
CREATE VIEW targets AS
SELECT c.name AS campaign, p.P, p.N, p.kind, p.target, p.I_convention, p.tolerance, p.status,
  p.mu_ext, p."I", p."I_err", p.lo, p.hi, p.probes, p.reason, p.updated_at
FROM placements p JOIN campaigns c ON c.campaign_id = p.campaign_id;

-- Z - Z_J(P, N) = A_Z (P^-1/2 I)^alpha_Z per state (db/migrations/006_isotropic.sql).
CREATE VIEW zhat_fits AS
SELECT campaign, P, N, Z_J, Z_J_err, n_jamming, n_points, A_Z, A_Z_err, alpha_Z, alpha_Z_err,
  Z_J_shift_A, Z_J_shift_alpha, R2, chi2, ok, message, I_convention, x_min, x_max, fitted_at
FROM analysis_zhat_fits;
