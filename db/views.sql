-- Public views: stable names that users' SQL relies on (docs/database.md). Re-created after
-- every migration, so they always match the tables. Column lists follow kStatObservables
-- (common/include/rheo/series_format.hpp); store_tests checks that they agree.
DROP VIEW IF EXISTS points;
DROP VIEW IF EXISTS runs;

-- One row per simulation (job). `campaign` is the campaign the job currently belongs to (for a
-- job dropped from every campaign: the last one it belonged to); in_campaign = 0 marks jobs no
-- longer part of any campaign (e.g. after a protocol change), kept with their results.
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
  r.converged, r.steps, r.time, r.strain, r.transient_steps, r.steady_samples, r.wall_s,
  CASE WHEN r.job_id IS NULL OR r.reason = '' THEN j.message ELSE r.reason END AS reason,
  j.seed, j.attempts, j.cost, j.job_dir,
  (SELECT c.name FROM campaign_jobs cj JOIN campaigns c USING (campaign_id)
    WHERE cj.job_id = j.job_id ORDER BY cj.in_campaign DESC, cj.campaign_id DESC LIMIT 1)
    AS campaign,
  coalesce((SELECT max(cj.in_campaign) FROM campaign_jobs cj WHERE cj.job_id = j.job_id), 0)
    AS in_campaign
FROM jobs j LEFT JOIN results r ON r.job_id = j.job_id;

-- One row per (campaign, state, P, N, mu_ext) over the jobs currently in the campaign.
-- X: mean over the realizations that are done (mean of means); X_spread: sample standard
-- deviation of those means (NULL with fewer than 2); X_err: the larger of the propagated block
-- errors sqrt(sum X_err_i^2)/n and X_spread/sqrt(n). usable = 1 only when every realization of
-- the point is done (none arrested, left simple shear, hit the box guard, failed or unfinished).
CREATE VIEW points AS
WITH member AS (
  SELECT c.name AS campaign, cj.state_index, j.P, j.N, j.mu_ext, j.status AS job_status,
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
    r."D_trace", r."D_trace_err"
  FROM campaign_jobs cj
  JOIN campaigns c ON c.campaign_id = cj.campaign_id
  JOIN jobs j ON j.job_id = cj.job_id
  LEFT JOIN results r ON r.job_id = j.job_id AND j.status = 'done'
  WHERE cj.in_campaign = 1
), mean AS (
  SELECT campaign, state_index, P, N, mu_ext,
    count(*) AS n_realizations,
    sum(job_status = 'done') AS n_done,
    sum(job_status = 'arrested') AS n_arrested,
    sum(job_status IN ('non_simple_shear', 'box_guard')) AS n_not_simple_shear,
    sum(job_status = 'failed') AS n_failed,
    avg(m."I") AS "I", count(m."I") AS "I_k", sum(m."I_err" * m."I_err") AS "I_e2",
    avg(m."I_paper") AS "I_paper", count(m."I_paper") AS "I_paper_k", sum(m."I_paper_err" * m."I_paper_err") AS "I_paper_e2",
    avg(m."shear_rate") AS "shear_rate", count(m."shear_rate") AS "shear_rate_k", sum(m."shear_rate_err" * m."shear_rate_err") AS "shear_rate_e2",
    avg(m."gdot_paper") AS "gdot_paper", count(m."gdot_paper") AS "gdot_paper_k", sum(m."gdot_paper_err" * m."gdot_paper_err") AS "gdot_paper_e2",
    avg(m."mu") AS "mu", count(m."mu") AS "mu_k", sum(m."mu_err" * m."mu_err") AS "mu_e2",
    avg(m."phi") AS "phi", count(m."phi") AS "phi_k", sum(m."phi_err" * m."phi_err") AS "phi_e2",
    avg(m."Z") AS "Z", count(m."Z") AS "Z_k", sum(m."Z_err" * m."Z_err") AS "Z_e2",
    avg(m."a_c") AS "a_c", count(m."a_c") AS "a_c_k", sum(m."a_c_err" * m."a_c_err") AS "a_c_e2",
    avg(m."N1_P") AS "N1_P", count(m."N1_P") AS "N1_P_k", sum(m."N1_P_err" * m."N1_P_err") AS "N1_P_e2",
    avg(m."N0_P") AS "N0_P", count(m."N0_P") AS "N0_P_k", sum(m."N0_P_err" * m."N0_P_err") AS "N0_P_e2",
    avg(m."pressure") AS "pressure", count(m."pressure") AS "pressure_k", sum(m."pressure_err" * m."pressure_err") AS "pressure_e2",
    avg(m."tau") AS "tau", count(m."tau") AS "tau_k", sum(m."tau_err" * m."tau_err") AS "tau_e2",
    avg(m."N1") AS "N1", count(m."N1") AS "N1_k", sum(m."N1_err" * m."N1_err") AS "N1_e2",
    avg(m."N0") AS "N0", count(m."N0") AS "N0_k", sum(m."N0_err" * m."N0_err") AS "N0_e2",
    avg(m."beta") AS "beta", count(m."beta") AS "beta_k", sum(m."beta_err" * m."beta_err") AS "beta_e2",
    avg(m."ke") AS "ke", count(m."ke") AS "ke_k", sum(m."ke_err" * m."ke_err") AS "ke_e2",
    avg(m."lx") AS "lx", count(m."lx") AS "lx_k", sum(m."lx_err" * m."lx_err") AS "lx_e2",
    avg(m."ly") AS "ly", count(m."ly") AS "ly_k", sum(m."ly_err" * m."ly_err") AS "ly_e2",
    avg(m."lz") AS "lz", count(m."lz") AS "lz_k", sum(m."lz_err" * m."lz_err") AS "lz_e2",
    avg(m."D_trace") AS "D_trace", count(m."D_trace") AS "D_trace_k", sum(m."D_trace_err" * m."D_trace_err") AS "D_trace_e2"
  FROM member m GROUP BY campaign, state_index, P, N, mu_ext
), spread AS (
  SELECT a.*,
    CASE WHEN a."I_k" > 1 THEN sqrt(sum((m."I" - a."I") * (m."I" - a."I")) / (a."I_k" - 1)) END AS "I_spread",
    CASE WHEN a."I_paper_k" > 1 THEN sqrt(sum((m."I_paper" - a."I_paper") * (m."I_paper" - a."I_paper")) / (a."I_paper_k" - 1)) END AS "I_paper_spread",
    CASE WHEN a."shear_rate_k" > 1 THEN sqrt(sum((m."shear_rate" - a."shear_rate") * (m."shear_rate" - a."shear_rate")) / (a."shear_rate_k" - 1)) END AS "shear_rate_spread",
    CASE WHEN a."gdot_paper_k" > 1 THEN sqrt(sum((m."gdot_paper" - a."gdot_paper") * (m."gdot_paper" - a."gdot_paper")) / (a."gdot_paper_k" - 1)) END AS "gdot_paper_spread",
    CASE WHEN a."mu_k" > 1 THEN sqrt(sum((m."mu" - a."mu") * (m."mu" - a."mu")) / (a."mu_k" - 1)) END AS "mu_spread",
    CASE WHEN a."phi_k" > 1 THEN sqrt(sum((m."phi" - a."phi") * (m."phi" - a."phi")) / (a."phi_k" - 1)) END AS "phi_spread",
    CASE WHEN a."Z_k" > 1 THEN sqrt(sum((m."Z" - a."Z") * (m."Z" - a."Z")) / (a."Z_k" - 1)) END AS "Z_spread",
    CASE WHEN a."a_c_k" > 1 THEN sqrt(sum((m."a_c" - a."a_c") * (m."a_c" - a."a_c")) / (a."a_c_k" - 1)) END AS "a_c_spread",
    CASE WHEN a."N1_P_k" > 1 THEN sqrt(sum((m."N1_P" - a."N1_P") * (m."N1_P" - a."N1_P")) / (a."N1_P_k" - 1)) END AS "N1_P_spread",
    CASE WHEN a."N0_P_k" > 1 THEN sqrt(sum((m."N0_P" - a."N0_P") * (m."N0_P" - a."N0_P")) / (a."N0_P_k" - 1)) END AS "N0_P_spread",
    CASE WHEN a."pressure_k" > 1 THEN sqrt(sum((m."pressure" - a."pressure") * (m."pressure" - a."pressure")) / (a."pressure_k" - 1)) END AS "pressure_spread",
    CASE WHEN a."tau_k" > 1 THEN sqrt(sum((m."tau" - a."tau") * (m."tau" - a."tau")) / (a."tau_k" - 1)) END AS "tau_spread",
    CASE WHEN a."N1_k" > 1 THEN sqrt(sum((m."N1" - a."N1") * (m."N1" - a."N1")) / (a."N1_k" - 1)) END AS "N1_spread",
    CASE WHEN a."N0_k" > 1 THEN sqrt(sum((m."N0" - a."N0") * (m."N0" - a."N0")) / (a."N0_k" - 1)) END AS "N0_spread",
    CASE WHEN a."beta_k" > 1 THEN sqrt(sum((m."beta" - a."beta") * (m."beta" - a."beta")) / (a."beta_k" - 1)) END AS "beta_spread",
    CASE WHEN a."ke_k" > 1 THEN sqrt(sum((m."ke" - a."ke") * (m."ke" - a."ke")) / (a."ke_k" - 1)) END AS "ke_spread",
    CASE WHEN a."lx_k" > 1 THEN sqrt(sum((m."lx" - a."lx") * (m."lx" - a."lx")) / (a."lx_k" - 1)) END AS "lx_spread",
    CASE WHEN a."ly_k" > 1 THEN sqrt(sum((m."ly" - a."ly") * (m."ly" - a."ly")) / (a."ly_k" - 1)) END AS "ly_spread",
    CASE WHEN a."lz_k" > 1 THEN sqrt(sum((m."lz" - a."lz") * (m."lz" - a."lz")) / (a."lz_k" - 1)) END AS "lz_spread",
    CASE WHEN a."D_trace_k" > 1 THEN sqrt(sum((m."D_trace" - a."D_trace") * (m."D_trace" - a."D_trace")) / (a."D_trace_k" - 1)) END AS "D_trace_spread"
  FROM mean a JOIN member m ON m.campaign = a.campaign AND m.state_index = a.state_index
    AND m.P = a.P AND m.N = a.N AND m.mu_ext = a.mu_ext
  GROUP BY a.campaign, a.state_index, a.P, a.N, a.mu_ext
)
SELECT campaign, state_index, P, N, mu_ext, n_realizations, n_done, n_arrested,
  n_not_simple_shear, n_failed, (n_done = n_realizations) AS usable,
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
  CASE WHEN "D_trace_k" > 0 THEN max(sqrt("D_trace_e2") / "D_trace_k", coalesce("D_trace_spread", 0.0) / sqrt("D_trace_k")) END AS "D_trace_err"
FROM spread;
