# rheosweep-worker: one simulation through the LAMMPS library (owned by the worker work).
