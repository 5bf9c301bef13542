#!/bin/bash
#% Template of slurm-batch.sh: one Slurm job for one rheosweep job. SBATCH_OPTIONS are the
#% "#SBATCH" lines of batch_scripts.cpp; WRAPPER is the job's slurm-job.sh (quoted).
{{SBATCH_OPTIONS}}exec /bin/bash {{WRAPPER}}
