-- Version 5: placement (docs/placement.md). Jobs that the orchestrator created for a state's
-- I targets or arrest boundary, and how each target stands.

-- Why a placed job exists: a probe of the I target `target`, a further realization at the
-- mu_ext found for it, or an arrest-boundary probe (target 0). A job two targets share has
-- a row for each.
CREATE TABLE placement_jobs (
  campaign_id INTEGER NOT NULL REFERENCES campaigns (campaign_id) ON DELETE CASCADE,
  job_id      TEXT NOT NULL REFERENCES jobs (job_id),
  role        TEXT NOT NULL CHECK (role IN ('probe', 'realization', 'arrest')),
  target      REAL NOT NULL DEFAULT 0,
  created_at  TEXT NOT NULL,
  PRIMARY KEY (campaign_id, job_id, role, target)
) WITHOUT ROWID;
CREATE INDEX placement_jobs_by_job ON placement_jobs (job_id);

-- The state of every I target (kind 'I_target', target = I*) and arrest boundary (kind
-- 'arrest_boundary', target 0) of a campaign, as the orchestrator last decided it. mu_ext: the
-- mu_ext found (for the boundary the bracket's midpoint); lo, hi: the bracket on mu_ext.
CREATE TABLE placements (
  campaign_id  INTEGER NOT NULL REFERENCES campaigns (campaign_id) ON DELETE CASCADE,
  P            REAL NOT NULL,
  N            INTEGER NOT NULL,
  kind         TEXT NOT NULL CHECK (kind IN ('I_target', 'arrest_boundary')),
  target       REAL NOT NULL,
  I_convention TEXT NOT NULL CHECK (I_convention IN ('paper', 'standard')),
  tolerance    REAL NOT NULL,
  status       TEXT NOT NULL CHECK (status IN ('searching', 'reached', 'unreachable')),
  mu_ext       REAL,
  "I"          REAL,
  "I_err"      REAL,
  lo           REAL,
  hi           REAL,
  probes       INTEGER NOT NULL DEFAULT 0,
  reason       TEXT NOT NULL DEFAULT '',
  updated_at   TEXT NOT NULL,
  PRIMARY KEY (campaign_id, P, N, kind, target)
);
