-- Isotropic jobs, the jamming reference Z_J(P, N) (docs/analysis.md, "Jamming reference").
-- * jobs.kind: 'shear' (every job before this version) or 'isotropic' (compressed at P without
--   shear until jammed). The `points` view and the mu(I), phi(I) fits read shear jobs only; the
--   `jamming` view (db/views.sql) averages the isotropic ones per (P, N) state.
-- * analysis_zhat_fits: the per-state fits Z - Z_J = A_Z (P^-1/2 I)^alpha_Z written by
--   `rheosweep fit` (public view `zhat_fits`), replaced as a whole per campaign like the others.
ALTER TABLE jobs ADD COLUMN kind TEXT NOT NULL DEFAULT 'shear'
  CHECK (kind IN ('shear', 'isotropic'));

CREATE TABLE analysis_zhat_fits (
  campaign TEXT NOT NULL,
  P REAL NOT NULL,
  N INTEGER NOT NULL,
  Z_J REAL, Z_J_err REAL,         -- jamming reference of the state (the `jamming` view)
  n_jamming INTEGER NOT NULL,     -- isotropic realizations that jammed
  n_points INTEGER NOT NULL,      -- usable shear points fitted
  A_Z REAL, A_Z_err REAL, alpha_Z REAL, alpha_Z_err REAL,
  Z_J_shift_A REAL, Z_J_shift_alpha REAL,  -- parameter shifts for Z_J +- Z_J_err (in the errors)
  R2 REAL, chi2 REAL,
  ok INTEGER NOT NULL,
  message TEXT NOT NULL DEFAULT '',
  I_convention TEXT NOT NULL,
  x_min REAL, x_max REAL,         -- range of P^-1/2 I fitted
  fitted_at TEXT NOT NULL
);
CREATE INDEX analysis_zhat_fits_campaign ON analysis_zhat_fits (campaign, P, N);
