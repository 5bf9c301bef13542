#!/bin/bash
#% Template of a packed job array (pack_mode "array"): task i runs the job of line i + 1 of
#% MANIFEST (one job directory per line). LAST_INDEX = jobs - 1.
{{SBATCH_OPTIONS}}#SBATCH --array=0-{{LAST_INDEX}}
job_dir=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" {{MANIFEST}})
exec /bin/bash "$job_dir/{{WRAPPER_FILE}}"
