#!/usr/bin/env python3
"""Savings of adaptive stopping and target-I placement, from two finished benchmark databases.

    savings.py GRID_DB TARGETS_DB

GRID_DB: bench/placement/paper-grid.json run to the end (the paper's mu_ext grid, one
realization, adaptive stop). TARGETS_DB: bench/placement/targets.json (five I targets, three
realizations). Prints two comparisons (docs/benchmarks.md explains them):

1. Adaptive stop against a fixed length on the same points. Every run that met its precision
   targets ("converged") is compared with the fixed-length protocol of the paper (one length
   per pressure for every mu_ext and N, the steady part at least as long as the transient):
   (a) the shortest fixed length per pressure that gives every point the same standard errors,
       i.e. the longest adaptive run at that pressure;
   (b) the paper's own lengths as campaigns/paper.json sets them (max_steps per pressure).
2. Target-I placement against the paper's grid of 24 mu_ext x 3 realizations per state: the
   grid's cost is three times its measured one-realization cost (realizations differ only in
   their seed); the targets' cost is measured with all three realizations.
"""
import json
import os
import sqlite3
import sys
from collections import defaultdict

PAPER_WINDOW = (6e-3, 6e-2)  # I_paper


def paper_lengths():
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "..", "..", "campaigns", "paper.json")) as f:
        paper = json.load(f)
    lengths = {}
    for rule in paper.get("overrides", []):
        where, run = rule.get("where", {}), rule.get("run", {})
        if "P" in where and "max_steps" in run and "N" not in where:
            lengths[float(where["P"])] = float(run["max_steps"])
    return lengths


def main(grid_db, targets_db):
    grid = sqlite3.connect(grid_db)
    runs = grid.execute(
        "SELECT P, N, mu_ext, status, steps, stop, I_paper, abs(mu_err / mu), phi_err "
        "FROM runs WHERE in_campaign = 1").fetchall()
    if any(r[3] in ("pending", "running") for r in runs):
        sys.exit(f"{grid_db}: the grid campaign is not finished")

    print("== 1. Adaptive stop against a fixed run length (same points, same errors)")
    lengths = paper_lengths()
    by_P = defaultdict(list)
    for P, N, mu, status, steps, stop, Ip, mu_rel, phi_err in runs:
        if stop == "converged":
            by_P[P].append((N, steps, mu_rel, phi_err))
    total = defaultdict(float)
    print(f"{'P':>8} {'runs':>5} {'adaptive':>12} {'fixed(a)':>12} {'ratio':>6} "
          f"{'paper(b)':>12} {'ratio':>7} {'max mu_err/mu':>14} {'max phi_err':>12}")
    for P in sorted(by_P, reverse=True):
        points = by_P[P]
        longest = max(s for _, s, _, _ in points)
        adaptive = sum(N * s for N, s, _, _ in points)
        fixed = sum(N * longest for N, _, _, _ in points)
        paper = sum(N * lengths.get(P, float("nan")) for N, _, _, _ in points)
        total["adaptive"] += adaptive
        total["fixed"] += fixed
        total["paper"] += paper
        print(f"{P:8.0e} {len(points):5d} {adaptive:12.3e} {fixed:12.3e} {fixed / adaptive:6.2f} "
              f"{paper:12.3e} {paper / adaptive:7.1f} "
              f"{max(m for *_, m, _ in points):14.4f} {max(p for *_, p in points):12.2e}")
    print(f"{'all':>8} {sum(len(v) for v in by_P.values()):5d} {total['adaptive']:12.3e} "
          f"{total['fixed']:12.3e} {total['fixed'] / total['adaptive']:6.2f} "
          f"{total['paper']:12.3e} {total['paper'] / total['adaptive']:7.1f}")
    print("particle-steps; fixed(a): longest adaptive run per P for every point; paper(b): "
          "campaigns/paper.json max_steps per P")

    print()
    print("== 2. Target-I placement against the paper's mu_ext grid (3 realizations each)")
    targets = sqlite3.connect(targets_db)
    placed = targets.execute(
        "SELECT P, N, status, steps, placement FROM runs WHERE in_campaign = 1").fetchall()
    outcome = targets.execute("SELECT P, N, status, count(*) FROM targets "
                              "WHERE kind = 'I_target' GROUP BY P, N, status").fetchall()
    reached = defaultdict(int)
    for P, N, status, n in outcome:
        if status == "reached":
            reached[(P, N)] += n
    grid_state = defaultdict(lambda: [0, 0.0, 0])
    for P, N, mu, status, steps, stop, Ip, mu_rel, phi_err in runs:
        g = grid_state[(P, N)]
        g[0] += 1
        g[1] += N * (steps or 0)
        if status == "done" and Ip is not None and PAPER_WINDOW[0] < Ip < PAPER_WINDOW[1]:
            g[2] += 1
    target_state = defaultdict(lambda: [0, 0.0, 0])
    for P, N, status, steps, role in placed:
        t = target_state[(P, N)]
        t[0] += 1
        t[1] += N * (steps or 0)
        t[2] += role == "probe"
    print(f"{'P':>8} {'N':>5} {'grid sims':>9} {'in window':>9} {'grid p-steps':>13} "
          f"{'target sims':>11} {'probes':>6} {'reached':>7} {'target p-steps':>14} {'ratio':>6}")
    sums = [0, 0.0, 0, 0.0]
    for key in sorted(grid_state, key=lambda k: (-k[0], k[1])):
        g, t = grid_state[key], target_state[key]
        grid_sims, grid_cost = 3 * g[0], 3 * g[1]
        sums[0] += grid_sims
        sums[1] += grid_cost
        sums[2] += t[0]
        sums[3] += t[1]
        ratio = grid_cost / t[1] if t[1] else float("nan")
        print(f"{key[0]:8.0e} {key[1]:5d} {grid_sims:9d} {3 * g[2]:9d} {grid_cost:13.3e} "
              f"{t[0]:11d} {t[2]:6d} {reached[key]:5d}/5 {t[1]:14.3e} {ratio:6.2f}")
    print(f"{'all':>14} {sums[0]:9d} {'':9} {sums[1]:13.3e} {sums[2]:11d} {'':6} {'':7} "
          f"{sums[3]:14.3e} {sums[1] / sums[3]:6.2f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
