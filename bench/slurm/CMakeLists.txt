# benchmarks: slurm
