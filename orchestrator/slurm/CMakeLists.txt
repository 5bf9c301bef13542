# slurm executor
