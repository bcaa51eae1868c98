#!/usr/bin/env python3
"""Charts of the failure studies (`bbm study --failure NAME`), from their NAME.json.

stability: per integrator, the outcome of every run on the dt / dt_crit x damping grid
(converged with its steps, stalled at max_steps, stopped as unstable at the step shown) with
the proven boundary dt = dt_crit drawn over it, and the measured growth per step of the runs
beyond it beside the amplification radius of the stiffest mode.
locking: error against DOFs for Q1-Q4 per slenderness; plane-strain error against 0.5 - nu.
corner: sigma_xx at the clamped-free corner against h; the observed exponent against Williams';
        the DEM's corner extreme against the particle spacing beside the FEM at the same window.
resolution: DEM/FEM of u_y, the bottom-fibre window and M against rows, L/h and lambda, one
        colour per metric and one marker per packing.
solver: the static solves' round-off floors cond(K) eps against L/h; the explicit steps to
        1e-6 against kappa(M^-1 K) beside the heavy-ball N_opt.
Usage: failure_charts.py NAME.json NAME.png (also writes NAME.svg beside the PNG).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402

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


METRIC_COLOURS = {"uy_mid_mm": "tab:blue", "sx_mid_bottom_mpa": "tab:orange", "m_mid_knm": "tab:green"}
PACKING_MARKERS = {"square": "s", "square_centered": "o", "hexagonal": "^"}


def resolution(d, fig):
    sweeps = [("rows", "rows across the depth", "rows"), ("slenderness", "L/h", "slenderness"),
              ("lambda", "lambda", "lambda")]
    axes = fig.subplots(1, len(sweeps))
    for ax, (name, axis, key) in zip(axes, sweeps):
        pts = [p for p in d["points"] if p["sweep"] == name]
        for m, colour in METRIC_COLOURS.items():
            for pk, marker in PACKING_MARKERS.items():
                sel = sorted((p[key], p["metrics"][m]["ratio"]) for p in pts
                             if p["packing"] == pk and m in p.get("metrics", {}))
                if sel:
                    ax.plot([x for x, _ in sel], [y for _, y in sel], marker=marker, ms=4,
                            color=colour, lw=1, label="%s, %s" % (m, pk))
        ax.axhline(1.0, color="k", lw=0.8)
        if name != "lambda":
            ax.set_xscale("log")
        ax.set_xlabel(axis)
        ax.set_ylabel("DEM / FEM")
        ax.set_title("against %s" % axis, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    # One legend for the three panels, below them: colour the metric, marker the packing.
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=7, frameon=False)
    fig.subplots_adjust(bottom=0.3)


def solver(d, fig):
    a, b = fig.subplots(1, 2)
    pts = sorted(d["points"], key=lambda p: p["slenderness"])
    eps = 2.220446049250313e-16
    for key, label, style in (("dem_condition", "DEM cond(K) eps", "o-"),
                              ("fem_condition", "FEM cond(K) eps", "s-"),
                              ("dem_refinement_change", "DEM refinement change", "^--")):
        sel = [(p["slenderness"], p[key] * (eps if key.endswith("condition") else 1.0))
               for p in pts if p.get(key)]
        if sel:
            a.loglog([x for x, _ in sel], [y for _, y in sel], style, ms=4, label=label)
    a.set_xlabel("L/h")
    a.set_ylabel("relative")
    a.set_title("static solves: round-off floor against L/h", fontsize=9)
    a.legend(fontsize=7, loc="upper left")
    ran = [p for p in pts if p.get("explicit_steps") and p.get("kappa")]
    pred = [p for p in pts if p.get("kappa") and p.get("n_opt")]
    if ran:
        b.loglog([p["kappa"] for p in ran], [p["explicit_steps"] for p in ran], "o", ms=5,
                 label="explicit steps to 1e-6")
    if pred:
        b.loglog([p["kappa"] for p in pred], [p["n_opt"] for p in pred], "k--", lw=1,
                 label="N_opt (heavy ball)")
    b.set_xlabel("kappa(M^-1 K)")
    b.set_ylabel("steps")
    b.set_title("explicit steps against the condition number", fontsize=9)
    b.legend(fontsize=7, loc="upper left")


def readable_ticks(fig):
    """Log axes labelled 0.05, 0.1, 0.2 (not 5 x 10^-2), at 1-2-5 over a short range and at the
    decades only over a long one (more than three decades), so labels never crowd."""
    import math
    for ax in fig.axes:
        for axis, scale, lim in ((ax.xaxis, ax.get_xscale(), ax.get_xlim()),
                                 (ax.yaxis, ax.get_yscale(), ax.get_ylim())):
            if scale != "log" or min(lim) <= 0:
                continue
            decades = math.log10(max(lim) / min(lim))
            subs = (1.0, 2.0, 5.0) if decades <= 3 else (1.0,)
            axis.set_major_locator(ticker.LogLocator(base=10, subs=subs, numticks=12))
            axis.set_major_formatter(ticker.FormatStrFormatter("%g"))
            axis.set_minor_formatter(ticker.NullFormatter())


def main(src, dst):
    with open(src) as f:
        d = json.load(f)
    fig = plt.figure(figsize=(15, 4.8))
    {"stability": stability, "locking": locking, "corner": corner, "resolution": resolution,
     "solver": solver}[d["study"]](d, fig)
    readable_ticks(fig)
    if d["study"] != "resolution":  # its legend sits below the panels (subplots_adjust)
        fig.tight_layout()
    fig.savefig(dst, dpi=110)
    fig.savefig(dst.rsplit(".", 1)[0] + ".mpl.svg")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
