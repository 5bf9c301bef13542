-- Job counts per campaign point and status, kept exact by triggers in the same transaction as
-- every change they follow. `rheosweep status` and the cost estimate read these rows (about one
-- per point and status) instead of joining every job of the campaign: at 10^5 jobs the join
-- took 0.3 s, these rows take milliseconds (docs/benchmarks.md, "Scale").
-- A row: the jobs linked to campaign CAMPAIGN_ID (in_campaign 1, or 0 for jobs a later version
-- of the campaign dropped) at one (state, P, N, mu_ext, min_steps, max_steps) with STATUS.
-- min_steps and max_steps are the job's spec values ($.run.min_steps / max_steps, 0 if absent).
-- A row whose last job leaves is deleted (each trigger deletes a row of one job, then
-- decrements the others).
CREATE TABLE job_counts (
  campaign_id INTEGER NOT NULL,
  state_index INTEGER NOT NULL,
  in_campaign INTEGER NOT NULL,
  P           REAL NOT NULL,
  N           INTEGER NOT NULL,
  mu_ext      REAL NOT NULL,
  min_steps   INTEGER NOT NULL,
  max_steps   INTEGER NOT NULL,
  status      TEXT NOT NULL,
  jobs        INTEGER NOT NULL CHECK (jobs > 0),
  PRIMARY KEY (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status)
) WITHOUT ROWID;

INSERT INTO job_counts
  SELECT cj.campaign_id, cj.state_index, cj.in_campaign, j.P, j.N, j.mu_ext,
         coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
         coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status, count(*)
  FROM campaign_jobs cj JOIN jobs j ON j.job_id = cj.job_id
  GROUP BY 1, 2, 3, 4, 5, 6, 7, 8, 9;

-- A link (campaign, job) added.
CREATE TRIGGER job_counts_link AFTER INSERT ON campaign_jobs BEGIN
  INSERT INTO job_counts
    SELECT NEW.campaign_id, NEW.state_index, NEW.in_campaign, j.P, j.N, j.mu_ext,
           coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
           coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status, 1
    FROM jobs j WHERE j.job_id = NEW.job_id
  ON CONFLICT (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status)
  DO UPDATE SET jobs = jobs + 1;
END;

-- A link removed (a campaign deleted).
CREATE TRIGGER job_counts_unlink AFTER DELETE ON campaign_jobs BEGIN
  DELETE FROM job_counts
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) =
        (SELECT OLD.campaign_id, OLD.state_index, OLD.in_campaign, j.P, j.N, j.mu_ext,
                coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status
         FROM jobs j WHERE j.job_id = OLD.job_id) AND jobs = 1;
  UPDATE job_counts SET jobs = jobs - 1
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) =
        (SELECT OLD.campaign_id, OLD.state_index, OLD.in_campaign, j.P, j.N, j.mu_ext,
                coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status
         FROM jobs j WHERE j.job_id = OLD.job_id) AND jobs > 1;
END;

-- A link moved (another state index, or dropped from / taken back into the campaign).
CREATE TRIGGER job_counts_relink AFTER UPDATE OF campaign_id, job_id, state_index, in_campaign
  ON campaign_jobs
  WHEN OLD.campaign_id IS NOT NEW.campaign_id OR OLD.job_id IS NOT NEW.job_id
    OR OLD.state_index IS NOT NEW.state_index OR OLD.in_campaign IS NOT NEW.in_campaign
BEGIN
  DELETE FROM job_counts
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) =
        (SELECT OLD.campaign_id, OLD.state_index, OLD.in_campaign, j.P, j.N, j.mu_ext,
                coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status
         FROM jobs j WHERE j.job_id = OLD.job_id) AND jobs = 1;
  UPDATE job_counts SET jobs = jobs - 1
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) =
        (SELECT OLD.campaign_id, OLD.state_index, OLD.in_campaign, j.P, j.N, j.mu_ext,
                coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status
         FROM jobs j WHERE j.job_id = OLD.job_id) AND jobs > 1;
  INSERT INTO job_counts
    SELECT NEW.campaign_id, NEW.state_index, NEW.in_campaign, j.P, j.N, j.mu_ext,
           coalesce(json_extract(j.spec, '$.run.min_steps'), 0),
           coalesce(json_extract(j.spec, '$.run.max_steps'), 0), j.status, 1
    FROM jobs j WHERE j.job_id = NEW.job_id
  ON CONFLICT (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status)
  DO UPDATE SET jobs = jobs + 1;
END;

-- A job changed what it is counted by (its status, almost always) in every campaign it is in.
CREATE TRIGGER job_counts_job AFTER UPDATE OF job_id, status, P, N, mu_ext, spec ON jobs
  WHEN OLD.job_id IS NOT NEW.job_id OR OLD.status IS NOT NEW.status OR OLD.P IS NOT NEW.P
    OR OLD.N IS NOT NEW.N OR OLD.mu_ext IS NOT NEW.mu_ext OR OLD.spec IS NOT NEW.spec
BEGIN
  DELETE FROM job_counts
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) IN
        (SELECT cj.campaign_id, cj.state_index, cj.in_campaign, OLD.P, OLD.N, OLD.mu_ext,
                coalesce(json_extract(OLD.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(OLD.spec, '$.run.max_steps'), 0), OLD.status
         FROM campaign_jobs cj WHERE cj.job_id = OLD.job_id) AND jobs = 1;
  UPDATE job_counts SET jobs = jobs - 1
  WHERE (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status) IN
        (SELECT cj.campaign_id, cj.state_index, cj.in_campaign, OLD.P, OLD.N, OLD.mu_ext,
                coalesce(json_extract(OLD.spec, '$.run.min_steps'), 0),
                coalesce(json_extract(OLD.spec, '$.run.max_steps'), 0), OLD.status
         FROM campaign_jobs cj WHERE cj.job_id = OLD.job_id) AND jobs > 1;
  INSERT INTO job_counts
    SELECT cj.campaign_id, cj.state_index, cj.in_campaign, NEW.P, NEW.N, NEW.mu_ext,
           coalesce(json_extract(NEW.spec, '$.run.min_steps'), 0),
           coalesce(json_extract(NEW.spec, '$.run.max_steps'), 0), NEW.status, 1
    FROM campaign_jobs cj WHERE cj.job_id = NEW.job_id
  ON CONFLICT (campaign_id, state_index, in_campaign, P, N, mu_ext, min_steps, max_steps, status)
  DO UPDATE SET jobs = jobs + 1;
END;

-- What the cost model reads of each result (Store::cost_samples), one narrow row per result,
-- kept by triggers on `results` (and on the job's own columns): the estimate in `status` and
-- `plan --db` reads these instead of looking up each finished job's row and spec (10^4 finished
-- runs: 73 ms -> a few ms). ranks is the spec's $.mpi_ranks (1 if absent).
CREATE TABLE run_costs (
  job_id TEXT PRIMARY KEY,
  P      REAL NOT NULL,
  N      INTEGER NOT NULL,
  mu_ext REAL NOT NULL,
  ranks  INTEGER NOT NULL,
  status TEXT NOT NULL,
  steps  INTEGER,
  wall_s REAL,
  "I"    REAL,
  strain REAL
) WITHOUT ROWID;

INSERT INTO run_costs
  SELECT r.job_id, j.P, j.N, j.mu_ext, coalesce(json_extract(j.spec, '$.mpi_ranks'), 1),
         r.status, r.steps, r.wall_s, r."I", r.strain
  FROM results r JOIN jobs j ON j.job_id = r.job_id;

CREATE TRIGGER run_costs_insert AFTER INSERT ON results BEGIN
  INSERT OR REPLACE INTO run_costs
    SELECT NEW.job_id, j.P, j.N, j.mu_ext, coalesce(json_extract(j.spec, '$.mpi_ranks'), 1),
           NEW.status, NEW.steps, NEW.wall_s, NEW."I", NEW.strain
    FROM jobs j WHERE j.job_id = NEW.job_id;
END;

CREATE TRIGGER run_costs_update AFTER UPDATE ON results BEGIN
  DELETE FROM run_costs WHERE job_id = OLD.job_id;
  INSERT OR REPLACE INTO run_costs
    SELECT NEW.job_id, j.P, j.N, j.mu_ext, coalesce(json_extract(j.spec, '$.mpi_ranks'), 1),
           NEW.status, NEW.steps, NEW.wall_s, NEW."I", NEW.strain
    FROM jobs j WHERE j.job_id = NEW.job_id;
END;

CREATE TRIGGER run_costs_delete AFTER DELETE ON results BEGIN
  DELETE FROM run_costs WHERE job_id = OLD.job_id;
END;

CREATE TRIGGER run_costs_job AFTER UPDATE OF P, N, mu_ext, spec ON jobs
  WHEN OLD.P IS NOT NEW.P OR OLD.N IS NOT NEW.N OR OLD.mu_ext IS NOT NEW.mu_ext
    OR OLD.spec IS NOT NEW.spec
BEGIN
  UPDATE run_costs SET P = NEW.P, N = NEW.N, mu_ext = NEW.mu_ext,
                       ranks = coalesce(json_extract(NEW.spec, '$.mpi_ranks'), 1)
  WHERE job_id = NEW.job_id;
END;
