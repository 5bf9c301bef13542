# tests for the Slurm executor
