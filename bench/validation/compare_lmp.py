#!/usr/bin/env python3
"""Compares a worker's series.csv with plain `lmp` running the same protocol from the same
start (bench/worker/worker_lmp_input JOB.json OUT STEPS SAMPLE_INTERVAL writes its input; its
thermo line every SAMPLE_INTERVAL steps is the worker's sample). Prints, per 10% of the common
steps, the largest relative difference of the box (against the largest cell length), the
kinetic energy and the stress (against the pressure), and the first step where they differ.
  compare_lmp.py WORKER_JOB_DIR/series.csv LMP_LOG [N]"""
import csv, sys

series, log = sys.argv[1], sys.argv[2]
natoms = float(sys.argv[3]) if len(sys.argv) > 3 else 1000.0
worker = {int(float(r["step"])): r for r in csv.DictReader(open(series))}
lmp, header = {}, None
for line in open(log):
    words = line.split()
    if words[:2] == ["Step", "Atoms"]:
        header = words
        continue
    if header and len(words) == len(header):
        try:
            values = dict(zip(header, map(float, words)))
        except ValueError:
            header = None
            continue
        lmp[int(values["Step"])] = values
    elif header and words and not words[0].lstrip("-").isdigit():
        header = None
common = sorted(s for s in set(worker) & set(lmp) if s > 0)
if not common:
    sys.exit("no common steps")
def difference(step):
    w, l = worker[step], lmp[step]
    length = max(float(w["lx"]), float(w["ly"]), float(w["lz"]))
    worst = max(abs(float(w[k]) - l[k.capitalize()]) / length
                for k in ("lx", "ly", "lz", "xy", "xz", "yz"))
    ke = l["c_rheo_ke"]  # the worker records compute ke as LAMMPS gives it
    worst = max(worst, abs(float(w["ke"]) - ke) / abs(ke))
    pressure = abs(float(w["pressure"]))
    for ws, lp in (("sigma_xx", "Pxx"), ("sigma_yy", "Pyy"), ("sigma_zz", "Pzz"),
                   ("sigma_xy", "Pxy"), ("sigma_xz", "Pxz"), ("sigma_yz", "Pyz")):
        worst = max(worst, abs(float(w[ws]) + l[lp]) / pressure)
    return worst
first = next((s for s in common if difference(s) > 0), None)
print(f"{len(common)} common samples, steps {common[0]}..{common[-1]}; first difference at step {first}")
tenth = max(1, len(common) // 10)
for i in range(0, len(common), tenth):
    chunk = common[i:i + tenth]
    print(f"  steps {chunk[0]:>9}..{chunk[-1]:>9}: largest relative difference {max(map(difference, chunk)):.2e}")
