-- Version 4: the results of `rheosweep fit` (docs/analysis.md). Derived data: every run of
-- `fit` replaces a campaign's rows as a whole; the public views `fits`, `fit_agreement` and
-- `fluctuation_fits` (db/views.sql) read them.

-- Power-law fits mu(I) = mu_c + A_mu I^alpha_mu, phi(I) = phi_c - A_phi I^alpha_phi per (P, N)
-- state of a campaign (pooled = 0), and of the pooled low-pressure states (pooled = 1, P the
-- largest pressure pooled, N NULL, members the "P:N" list). variant 'free': alpha_mu fitted;
-- 'fixed': alpha_mu fixed (alpha_mu_fixed = 1). Not-ok fits have NULL numbers.
CREATE TABLE analysis_fits (
  campaign TEXT NOT NULL,
  variant TEXT NOT NULL CHECK (variant IN ('free', 'fixed')),
  P REAL,
  N INTEGER,
  pooled INTEGER NOT NULL DEFAULT 0,
  members TEXT NOT NULL DEFAULT '',
  n_points INTEGER NOT NULL,
  n_excluded INTEGER NOT NULL,
  mu_c REAL, mu_c_err REAL, A_mu REAL, A_mu_err REAL, alpha_mu REAL, alpha_mu_err REAL,
  alpha_mu_fixed INTEGER NOT NULL, R2_mu REAL, chi2_mu REAL, ok_mu INTEGER NOT NULL,
  phi_c REAL, phi_c_err REAL, A_phi REAL, A_phi_err REAL, alpha_phi REAL, alpha_phi_err REAL,
  alpha_phi_fixed INTEGER NOT NULL, R2_phi REAL, chi2_phi REAL, ok_phi INTEGER NOT NULL,
  message TEXT NOT NULL DEFAULT '',
  I_convention TEXT NOT NULL,
  I_min REAL NOT NULL,
  I_max REAL NOT NULL,
  fitted_at TEXT NOT NULL
);
CREATE INDEX analysis_fits_campaign ON analysis_fits (campaign, variant, P, N);

-- Whether the per-state parameters of the pooled states (P < P_max) agree within errors:
-- weighted mean, chi2 with n - 1 dof and its p-value; agree = p_value >= 0.05.
CREATE TABLE analysis_agreement (
  campaign TEXT NOT NULL,
  variant TEXT NOT NULL,
  parameter TEXT NOT NULL,
  P_max REAL NOT NULL,
  n_states INTEGER NOT NULL,
  mean REAL, mean_err REAL, chi2 REAL, dof INTEGER, p_value REAL,
  agree INTEGER,
  message TEXT NOT NULL DEFAULT '',
  fitted_at TEXT NOT NULL
);

-- Fluctuation scaling N^a P^b Delta = K (P^c I)^d per property, over the whole I range
-- (range 'all') or below / above a split I ('low', 'high'); e = d (c - 1/2) - b.
CREATE TABLE analysis_fluctuation_fits (
  campaign TEXT NOT NULL,
  property TEXT NOT NULL,
  range TEXT NOT NULL CHECK (range IN ('all', 'low', 'high')),
  a REAL NOT NULL, b REAL NOT NULL, c REAL NOT NULL,
  I_lo REAL, I_hi REAL,
  n_points INTEGER NOT NULL,
  d REAL, d_err REAL, e REAL, e_err REAL, log10_K REAL, log10_K_err REAL, R2 REAL,
  ok INTEGER NOT NULL,
  paper_d REAL, paper_d_err REAL, paper_e REAL,
  message TEXT NOT NULL DEFAULT '',
  I_convention TEXT NOT NULL,
  fitted_at TEXT NOT NULL
);
