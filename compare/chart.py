#!/usr/bin/env python3
"""Accuracy against cost, from a results.json of `bbm run` or `bbm verify`.

Left: every DEM run as a point, |DEM/FEM - 1| of the deflection against the DEM wall time
(log-log), with the Pareto front (the runs no other run beats on both). Right: the FEM
convergence study of each case, the estimated relative error of the deflection against the
cumulative wall time per level. Usage: chart.py results.json out.png
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    with open(src) as f:
        cases = json.load(f)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    points = []
    for c in cases:
        ratios = c.get("ratios", {})
        key = "uy_max_mm" if "uy_max_mm" in ratios else None
        if key is None or ratios[key] is None or "dem" not in c:
            continue
        err = abs(ratios[key] - 1.0)
        t = c["dem"]["wall_s"]
        points.append((t, max(err, 1e-6), c["case"]))
    for t, e, name in points:
        ax.loglog(t, e, "o")
        ax.annotate(name, (t, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
    # Pareto front within each family of one scene at several particle sizes (names NAME and
    # NAME_sNNN): the runs that no other run of the family beats on both time and error.
    families = {}
    for p in points:
        families.setdefault(p[2].split("_s")[0], []).append(p)
    for fam, pts in families.items():
        if len(pts) < 2:
            continue
        front = []
        for p in sorted(pts):
            if not front or p[1] < front[-1][1]:
                front.append(p)
        ax.loglog([p[0] for p in front], [p[1] for p in front], "k--", lw=0.8,
                  label=f"Pareto front, {fam}")
    if any(len(v) > 1 for v in families.values()):
        ax.legend(fontsize=8)
    ax.set_xlabel("DEM wall time [s]")
    ax.set_ylabel("|DEM/FEM - 1| of u_y,max")
    ax.set_title("DEM: accuracy against cost")
    ax.grid(True, which="both", lw=0.3)

    for c in cases:
        fem = c.get("fem")
        if not fem or "levels" not in fem:
            continue
        m = fem["metrics"].get("uy_max_mm")
        if not m or "table" not in m:
            continue
        rows = m["table"]
        final = m.get("extrapolated") or rows[-1]["value"]
        times, errs, total = [], [], 0.0
        for lev, row in zip(fem["levels"], rows):
            total += lev["wall_s"]
            if final and row["value"] is not None:
                e = abs(row["value"] - final) / abs(final)
                if e > 0:
                    times.append(total)
                    errs.append(e)
        if times:
            bx.loglog(times, errs, "o-", ms=3, label=c["case"])
    bx.set_xlabel("FEM cumulative wall time [s]")
    bx.set_ylabel("relative error of u_y,max vs extrapolated")
    bx.set_title("FEM: convergence study")
    bx.grid(True, which="both", lw=0.3)
    if bx.lines:
        bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(dst, dpi=120)
    print(f"chart: {dst}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: chart.py results.json out.png")
    main(sys.argv[1], sys.argv[2])
