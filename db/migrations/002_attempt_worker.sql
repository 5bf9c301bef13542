-- Version 2: provenance of each attempt, from the worker's `hello` event (worker version and
-- the LAMMPS version it linked), so results can be traced to the code that produced them.
ALTER TABLE attempts ADD COLUMN worker TEXT NOT NULL DEFAULT '';
ALTER TABLE attempts ADD COLUMN lammps_version TEXT NOT NULL DEFAULT '';
