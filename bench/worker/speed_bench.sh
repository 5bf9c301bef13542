#!/usr/bin/env bash
# Speed benchmark: rheosweep-worker against plain `lmp` running the same protocol for the same
# steps (by hand; figures go to docs/benchmarks-worker.md).
#   bench/worker/speed_bench.sh WORKER WORKER_LMP_INPUT [OUTDIR]
# Environment: N (1000), STEPS (20000), REPEATS (3), CHUNKS ("100 1000"), P (1e-3), MU (0.3).
# Per repeat, interleaved so that machine load hits all variants alike:
#   lmp        one `run STEPS`, thermo only at start and end
#   lmp+thermo the same with the worker's observables printed every K steps
#   worker K   rheosweep-worker with sample_interval K (run K pre no post no chunks)
# Prints wall seconds per variant (median over repeats), ratio to lmp and particle-steps/s.
set -euo pipefail
worker=${1:?usage: speed_bench.sh WORKER WORKER_LMP_INPUT [OUTDIR]}
make_input=${2:?usage: speed_bench.sh WORKER WORKER_LMP_INPUT [OUTDIR]}
out=${3:-$(mktemp -d /tmp/rheo_speed_XXXX)}
N=${N:-1000}; steps=${STEPS:-20000}; repeats=${REPEATS:-3}; chunks=${CHUNKS:-"100 1000"}
P=${P:-1e-3}; MU=${MU:-0.3}
mkdir -p "$out"
spec() {  # spec DIR K
  cat > "$1/JOB.json" <<JSON
{"schema": "rheosweep.job/1", "job_id": "speed", "N": $N, "P": $P, "mu_ext": $MU, "seed": 5,
 "job_dir": ".", "run": {"sample_interval": $2, "min_steps": $steps, "max_steps": $steps,
 "checkpoint_interval": 0, "progress_interval_s": 1}}
JSON
}
wall() {  # wall COMMAND... -> "wall_seconds cpu_seconds" (cpu = user + sys of the command)
  local t0 t1 cpu_file
  cpu_file=$(mktemp)
  t0=$(date +%s.%N)
  ( "$@" > /dev/null 2>&1; times > "$cpu_file" )
  t1=$(date +%s.%N)
  # `times` prints the shell's and its children's user/sys as "XmY.YYYs"; take the children's.
  local cpu
  cpu=$(sed -n 2p "$cpu_file" | sed -E 's/([0-9]+)m([0-9.]+)s/\1*60+\2/g; s/ /+/' | bc -l)
  rm -f "$cpu_file"
  echo "$(echo "$t1 - $t0" | bc -l) $cpu"
}
mkdir -p "$out/lmp" "$out/lmp_thermo"
spec "$out" 100
"$make_input" "$out/JOB.json" "$out/lmp" "$steps"
first_chunk=${chunks%% *}
"$make_input" "$out/JOB.json" "$out/lmp_thermo" "$steps" "$first_chunk"
declare -A walls cpus
record() {  # record VARIANT "wall cpu"
  walls[$1]+="${2% *} "
  cpus[$1]+="${2#* } "
}
for r in $(seq "$repeats"); do
  record lmp "$(cd "$out/lmp" && wall lmp -in in.lammps -screen none -log log.lammps)"
  record lmp_thermo "$(cd "$out/lmp_thermo" && wall lmp -in in.lammps -screen none -log log.lammps)"
  for K in $chunks; do
    d="$out/worker_K$K"; mkdir -p "$d"; spec "$d" "$K"
    record "worker_K$K" "$(wall "$worker" --job "$d/JOB.json")"
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
base_wall=$(echo "${walls[lmp]}" | median)
base_cpu=$(echo "${cpus[lmp]}" | median)
printf "N=%s steps=%s repeats=%s, one process (one core) each, load average at end %s\n" \
  "$N" "$steps" "$repeats" "$(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-13s %8s %7s %8s %7s %18s   %s\n" variant wall_s ratio cpu_s ratio "particle-steps/cpu-s" "wall of each repeat"
for v in lmp lmp_thermo $(for K in $chunks; do echo worker_K$K; done); do
  w=$(echo "${walls[$v]}" | median)
  c=$(echo "${cpus[$v]}" | median)
  printf "%-13s %8.3f %7.4f %8.3f %7.4f %18.3e   %s\n" "$v" "$w" "$(echo "$w / $base_wall" | bc -l)" \
    "$c" "$(echo "$c / $base_cpu" | bc -l)" "$(echo "$N * $steps / $c" | bc -l)" "${walls[$v]}"
done
grep -h "Loop time" "$out/lmp/log.lammps" "$out/worker_K$first_chunk/log.lammps" | head -3 || true
