#!/usr/bin/env python3
"""Charts of the failure studies (`bbm study --failure NAME`), from their NAME.json.

stability: per integrator, the outcome of every run on the dt / dt_crit x damping grid
(converged with its steps, stalled at max_steps, stopped as unstable at the step shown) with
the proven boundary dt = dt_crit drawn over it, and the measured growth per step of the runs
beyond it beside the amplification radius of the stiffest mode.
locking: error against DOFs for Q1-Q4 per slenderness; plane-strain error against 0.5 - nu.
corner: sigma_xx at the clamped-free corner against h; the observed exponent against Williams';
        the DEM's corner extreme against the particle spacing beside the FEM at the same window.
Usage: failure_charts.py NAME.json NAME.png (also writes NAME.svg beside the PNG).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"converged": "#9fd89f", "stalled": "#c8c8c8", "max_steps": "#c8c8c8",
           "unstable": "#f08080"}


def stability(d, fig):
    schemes = sorted({p["integrator"] for p in d["points"]})
    axes = fig.subplots(1, len(schemes) + 1)
    for ax, scheme in zip(axes, schemes):
        pts = [p for p in d["points"] if p["integrator"] == scheme]
        dts = sorted({p["dt_ratio"] for p in pts})
        rows = []
        for p in pts:
            key = (p["alpha_ratio"], p["beta_ratio"])
            if key not in rows:
                rows.append(key)
        for p in pts:
            x, y = dts.index(p["dt_ratio"]), rows.index((p["alpha_ratio"], p["beta_ratio"]))
            ax.add_patch(plt.Rectangle((x - 0.5, y - 0.5), 1, 1, color=COLOURS[p["outcome"]]))
            label = ("x%d" if p["outcome"] == "unstable" else "%d") % p["steps"]
            ax.text(x, y, label, ha="center", va="center", fontsize=6)
        edge = sum(1 for r in dts if r < 1.0) - 0.5
        ax.axvline(edge, color="k", ls="--", lw=1.5, label="proven dt_crit")
        ax.set_xlim(-0.5, len(dts) - 0.5)
        ax.set_ylim(-0.5, len(rows) - 0.5)
        ax.set_xticks(range(len(dts)), ["%g" % r for r in dts], fontsize=7)
        ax.set_yticks(range(len(rows)), ["a %g, b %g" % r for r in rows], fontsize=7)
        ax.set_xlabel("dt / dt_crit")
        ax.set_title(scheme, fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    ax = axes[-1]
    for p in d["points"]:
        if p["outcome"] == "unstable" and p["measured_growth"] and p["dt_crit_s"] > 0:
            ax.plot(p["predicted_radius"], p["measured_growth"], "o", ms=3,
                    color="C0" if p["integrator"] == "central_difference" else "C1")
    shown = [p["predicted_radius"] for p in d["points"]
             if p["outcome"] == "unstable" and p["measured_growth"] and p["dt_crit_s"] > 0]
    lims = [1.0, max(shown + [1.1])]
    ax.plot(lims, lims, "k--", lw=1)
    ax.set_xlabel("amplification radius of the stiffest mode (closed form)")
    ax.set_ylabel("measured growth per step")
    ax.set_title("unstable runs (C0: central diff., C1: printed)", fontsize=9)


def locking(d, fig):
    axes = fig.subplots(1, len(d.get("shear", [])) + 1)
    for ax, s in zip(axes, d.get("shear", [])):
        for deg in (1, 2, 3, 4):
            rows = [r for r in s["rows"] if r["degree"] == deg and r["error_rel"]]
            ax.loglog([r["dofs"] for r in rows], [r["error_rel"] for r in rows], "o-",
                      label="Q%d" % deg)
        ax.set_title("shear locking, L/h = %g" % s["slenderness"], fontsize=9)
        ax.set_xlabel("DOFs")
        ax.set_ylabel("relative error of u_y at the centre")
        ax.legend(fontsize=7)
    ax = axes[-1]
    for deg in (1, 2, 3, 4):
        rows = [r for r in d.get("volumetric", []) if r["degree"] == deg and r["error_rel"]]
        ax.loglog([0.5 - r["poisson"] for r in rows], [r["error_rel"] for r in rows], "o-",
                  label="Q%d" % deg)
    ax.set_title("volumetric locking, plane strain, level 2", fontsize=9)
    ax.set_xlabel("0.5 - nu")
    ax.legend(fontsize=7)


def corner(d, fig):
    a, b, c = fig.subplots(1, 3)
    for deg in sorted({r["degree"] for r in d["rows"]}):
        rows = [r for r in d["rows"] if r["degree"] == deg]
        a.loglog([r["h_m"] for r in rows], [r["sx_pa"] * 1e-6 for r in rows], "o-",
                 label="Q%d" % deg)
        e = [r for r in rows if r["observed_exponent"] is not None]
        b.semilogx([r["h_m"] for r in e], [r["observed_exponent"] for r in e], "o-",
                   label="Q%d" % deg)
    w = 1.0 - d["williams_lambda"]
    b.axhline(w, color="k", ls="--", label="Williams 1 - lambda = %.4f" % w)
    a.set_xlabel("h [m]")
    a.set_ylabel("sigma_xx at the corner [MPa]")
    b.set_xlabel("h [m]")
    b.set_ylabel("observed 1 - lambda")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    # The DEM's extreme in particle size beside the FEM at the same window (failure_corner.cc).
    rows = [r for r in d.get("dem_rows", []) if r["dem_window_mpa"] is not None]
    if rows:
        c.loglog([r["spacing_m"] for r in rows], [r["dem_window_mpa"] for r in rows], "o-",
                 label="DEM (corner particle's window)")
        f = [r for r in rows if r["fem_window_mpa"] is not None]
        c.loglog([r["spacing_m"] for r in f], [r["fem_window_mpa"] for r in f], "s--",
                 label="FEM at the same window (adaptive Q3)")
        s0, v0 = rows[-1]["spacing_m"], rows[-1]["dem_window_mpa"]
        xs = [rows[0]["spacing_m"], s0]
        c.loglog(xs, [v0 * (x / s0) ** (-w) for x in xs], "k:",
                 label="slope -(1 - lambda) = -%.4f" % w)
        c.set_xlabel("particle spacing d [m]")
        c.set_ylabel("sigma_xx at the corner [MPa]")
        c.legend(fontsize=7)


def main(src, dst):
    with open(src) as f:
        d = json.load(f)
    fig = plt.figure(figsize=(15, 4.8))
    {"stability": stability, "locking": locking, "corner": corner}[d["study"]](d, fig)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    fig.savefig(dst.rsplit(".", 1)[0] + ".mpl.svg")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
