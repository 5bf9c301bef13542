#!/usr/bin/env python3
"""Tabulates validation runs (result.json under DIR/*/) and fits the paper's rheology:
mu(I) = mu_c + A I^alpha and phi(I) = phi_c - B I^alpha_phi (least squares; alpha by a fine
grid search, the linear parameters exactly for each alpha). Pure Python, no numpy.
  fit_validation.py DIR [--markdown]
Points whose run arrested, left simple shear, or tripped the box guard are excluded, like the
paper does."""
import json
import math
import pathlib
import sys


def linear_fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    slope = sxy / sxx
    return my - slope * mx, slope


def power_fit(Is, ys):
    """y = c + k I^alpha; returns (c, k, alpha, rms)."""
    best = None
    for i in range(5, 1501):
        alpha = i / 1000.0
        xs = [I ** alpha for I in Is]
        c, k = linear_fit(xs, ys)
        rms = math.sqrt(sum((c + k * x - y) ** 2 for x, y in zip(xs, ys)) / len(ys))
        if best is None or rms < best[3]:
            best = (c, k, alpha, rms)
    return best


def main():
    root = pathlib.Path(sys.argv[1])
    markdown = "--markdown" in sys.argv
    rows = []
    for f in sorted(root.glob("*/result.json")):
        r = json.loads(f.read_text())
        job = json.loads((f.parent / "JOB.json").read_text())
        s = r["stats"]
        mf = r.get("mean_flow", {})
        rows.append({
            "P": job["P"], "mu_ext": job["mu_ext"], "N": job["N"], "status": r["status"],
            "conv": r["converged"], "steps": r["steps"], "transient": r["transient_steps"],
            "I": s["I"]["mean"], "I_err": s["I"]["err"], "mu": s["mu"]["mean"],
            "mu_err": s["mu"]["err"], "phi": s["phi"]["mean"], "phi_err": s["phi"]["err"],
            "Z": s["Z"]["mean"], "beta_mf": mf.get("beta"), "mu_mf": mf.get("mu"),
            "I_mf": mf.get("I"), "wall": r["wall_s"]})
    rows.sort(key=lambda x: (x["P"], x["mu_ext"]))
    fmt = lambda v, p=4: "-" if v is None else (f"{v:.{p}g}" if isinstance(v, float) else str(v))
    head = ["P", "mu_ext", "status", "conv", "steps", "transient", "I", "mu", "mu_err", "phi",
            "phi_err", "Z", "|beta| mean flow", "mu mean flow", "I mean flow", "wall_s"]
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
    else:
        print("\t".join(head))
    for x in rows:
        cells = [fmt(x["P"]), fmt(x["mu_ext"]), x["status"], str(x["conv"]).lower(), str(x["steps"]),
                 str(x["transient"]), fmt(x["I"]), fmt(x["mu"]), fmt(x["mu_err"], 2), fmt(x["phi"]),
                 fmt(x["phi_err"], 2), fmt(x["Z"]),
                 fmt(abs(x["beta_mf"]) if x["beta_mf"] is not None else None), fmt(x["mu_mf"]),
                 fmt(x["I_mf"]), fmt(x["wall"], 3)]
        print(("| " + " | ".join(cells) + " |") if markdown else "\t".join(cells))
    done = [x for x in rows if x["status"] == "done" and x["I"] and x["I"] > 0]
    with_guard = [x for x in rows if x["status"] in ("done", "box_guard") and x["I"] and x["I"] > 0]
    fit_sets = [("points with status done", done)]
    if len(with_guard) > len(done):
        fit_sets.append(("also box_guard points (steady part before the guard tripped)", with_guard))
    # In steady flow the barostat's drag makes mu < mu_ext; mu >= mu_ext means the "steady" part
    # still holds compaction (too short a run), so such points are left out of the last fits.
    steady_like = [x for x in with_guard if x["mu"] < x["mu_ext"]]
    if len(steady_like) < len(with_guard):
        left = ", ".join(f"P={x['P']:g} mu_ext={x['mu_ext']:g}" for x in with_guard if x not in steady_like)
        fit_sets.append((f"done and box_guard points with mu < mu_ext (left out: {left})", steady_like))
    pressures = sorted({x["P"] for x in with_guard})
    if len(pressures) > 1:
        for P in pressures:
            fit_sets.append((f"P = {P:g}, done and box_guard points with mu < mu_ext",
                             [x for x in steady_like if x["P"] == P]))
    for title, usable in fit_sets:
        print()
        print(f"fit over {title}: {len(usable)} of {len(rows)}")
        fit(usable)


def fit(usable):
    if len(usable) >= 3:
        Is = [x["I"] for x in usable]
        mu_c, A, alpha, rms = power_fit(Is, [x["mu"] for x in usable])
        print(f"mu(I)  = mu_c + A I^alpha:       mu_c = {mu_c:.4f}, A = {A:.4f}, alpha = {alpha:.3f}, rms = {rms:.2g}")
        c, k, a_phi, rms_phi = power_fit(Is, [x["phi"] for x in usable])
        print(f"phi(I) = phi_c - B I^alpha_phi:  phi_c = {c:.4f}, B = {-k:.4f}, alpha_phi = {a_phi:.3f}, rms = {rms_phi:.2g}")
        mf = [x for x in usable if x["mu_mf"] is not None and x["I_mf"]]
        if len(mf) >= 3:
            m_c, m_A, m_alpha, m_rms = power_fit([x["I_mf"] for x in mf], [x["mu_mf"] for x in mf])
            print(f"mean-flow mu(I):                 mu_c = {m_c:.4f}, A = {m_A:.4f}, alpha = {m_alpha:.3f}, rms = {m_rms:.2g}")
        betas = [abs(x["beta_mf"]) for x in usable if x["beta_mf"] is not None]
        if betas:
            print(f"|beta| of the mean flow: min {min(betas):.4f}, mean {sum(betas) / len(betas):.4f}")


if __name__ == "__main__":
    main()
