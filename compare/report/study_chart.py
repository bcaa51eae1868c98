#!/usr/bin/env python3
"""Accuracy against cost, from the study.json of `bbm study` (compare/studies/study.h).

Per scene and metric, <scene>_<metric>.png and .svg: |signed error| against the warm wall time,
log-log, DEM and FEM on the same axes, one series per packing (DEM, static filled, explicit
open) and per degree (FEM); the sign of the error is the marker (triangle up: above the
reference, down: below); each method's Pareto front (the points no cheaper point of that method
beats) is drawn as a step line; the reference's own error bar is the grey band (an error inside
it cannot be told from the reference's). Per scene, <scene>_cost.png and .svg: wall time against
size (static DEM and explicit DEM per step and to convergence against particles, FEM per level
against DOFs) with the fitted exponents of study.json.

Usage: study_chart.py study.json OUT_DIR      draw (needs python3-matplotlib)
       study_chart.py --check study.json      the data of every chart, printed; no matplotlib
"""
import json
import math
import os
import sys

METRICS = ["uy_max_mm", "uy_mid_mm", "sx_mid_bottom_mpa", "m_mid_knm", "v_quarter_kn",
           "uy_tip_mm", "uy_top_mean_mm"]
PACKINGS = ["square", "square_centered", "hexagonal"]


def series_of(scene, metric):
    """{name: [(t, |err|, sign, label)]}, the reference's relative error bar, the skipped."""
    series, ref_bar, zero = {}, None, []
    for r in scene["reference"]["metrics"]:
        if r["metric"] == metric:
            ref_bar = r["reference_rel_error"]
    for p in scene["points"]:
        if p["status"] != "ok":
            continue
        err = next((e for e in p["errors"] if e["metric"] == metric), None)
        if err is None or err["signed_rel_error"] is None:
            continue
        if p["method"] == "dem":
            name = "DEM %s %s" % (p["solver"], p["packing"])
        else:
            name = "FEM Q%d" % p["degree"]
        e, t = err["signed_rel_error"], p["wall_s"]["median"]
        if t is None:
            continue
        if e == 0.0:  # the reference itself: no place on a log axis
            zero.append(p["label"])
            continue
        series.setdefault(name, []).append((t, abs(e), 1 if e > 0 else -1, p["label"]))
    for pts in series.values():
        pts.sort()
    return series, ref_bar, zero


def pareto(points):
    """The points of one method that no cheaper point beats: sorted by time, error falling."""
    front, best = [], math.inf
    for t, e, _, _ in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def cost_series(scene):
    out = {}
    for p in scene["points"]:
        if p["status"] != "ok" or p["wall_s"]["median"] is None:
            continue
        if p["method"] == "fem":
            out.setdefault("FEM Q%d per level" % p["degree"], []).append(
                (p["dofs"], p["wall_s"]["median"]))
        elif p["solver"] == "static":
            out.setdefault("DEM static " + p["packing"], []).append(
                (p["particles"], p["wall_s"]["median"]))
        else:
            out.setdefault("DEM explicit %s to convergence" % p["packing"], []).append(
                (p["particles"], p["wall_s"]["median"]))
            if p.get("steps") and p.get("integration_s"):
                out.setdefault("DEM explicit %s per step" % p["packing"], []).append(
                    (p["particles"], p["integration_s"] / p["steps"]))
    for pts in out.values():
        pts.sort()
    return out


def check(path):
    with open(path) as f:
        study = json.load(f)
    for sc in study["scenes"]:
        for m in METRICS:
            if m not in sc["metrics"]:
                continue
            series, bar, zero = series_of(sc, m)
            n = sum(len(v) for v in series.values())
            dem = [pt for k, v in series.items() if k.startswith("DEM") for pt in v]
            fem = [pt for k, v in series.items() if k.startswith("FEM") for pt in v]
            print("%s %s: %d points in %d series, reference bar %s, Pareto DEM %d FEM %d%s" % (
                sc["scene"], m, n, len(series), bar, len(pareto(dem)), len(pareto(fem)),
                ", the reference itself left off: " + "; ".join(zero) if zero else ""))
        fits = {f["series"]: f["exponent"] for f in sc["fits"]}
        for k, v in sorted(cost_series(sc).items()):
            print("%s cost %s: %d points, exponent %s" % (sc["scene"], k, len(v), fits.get(k)))


def draw(path, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(path) as f:
        study = json.load(f)
    colours = {"square": "tab:blue", "square_centered": "tab:orange", "hexagonal": "tab:green",
               "FEM Q1": "tab:purple", "FEM Q2": "tab:red", "FEM Q3": "tab:brown",
               "FEM Q4": "black"}
    written = []
    for sc in study["scenes"]:
        for m in METRICS:
            if m not in sc["metrics"]:
                continue
            series, bar, zero = series_of(sc, m)
            if not series:
                continue
            fig, ax = plt.subplots(figsize=(8, 5.5))
            lo = min(e for v in series.values() for _, e, _, _ in v)
            for name, pts in sorted(series.items()):
                fem = name.startswith("FEM")
                key = name if fem else name.split()[-1]
                c = colours.get(key, "grey")
                hollow = name.startswith("DEM explicit")
                for sign, marker in ((1, "^"), (-1, "v")):
                    sel = [(t, e) for t, e, s, _ in pts if s == sign]
                    if sel:
                        ax.scatter([t for t, _ in sel], [e for _, e in sel], marker=marker,
                                   s=36, facecolors="none" if hollow else c, edgecolors=c,
                                   label=name if sign == (1 if any(
                                       s == 1 for _, _, s, _ in pts) else -1) else None)
                ax.plot([t for t, _, _, _ in pts], [e for _, e, _, _ in pts], color=c,
                        lw=0.6, alpha=0.5, ls=":" if hollow else "-")
            for method, style in (("DEM", "-"), ("FEM", "--")):
                allp = [pt for k, v in series.items() if k.startswith(method) for pt in v]
                front = pareto(allp)
                if front:
                    xs, ys = zip(*front)
                    ax.step(xs, ys, where="post", color="grey", lw=2, ls=style, alpha=0.8,
                            label="%s Pareto front" % method)
            if bar:
                ax.axhspan(min(1e-12, lo / 3), bar, color="grey", alpha=0.2,
                           label="reference error bar (%.2g)" % bar)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("warm wall time [s] (median)")
            ax.set_ylabel("|value / reference - 1| of %s (up: above, down: below)" % m)
            # Every drawn series inside the axes: a floor would clip the round-off-level errors
            # (a static DEM's section resultants are exact statics) and leave their legend
            # entries pointing at nothing.
            ax.set_ylim(bottom=lo / 3)
            ax.set_title("%s: %s, error against cost\nreference: %s" % (
                sc["scene"], m, sc["reference"]["label"]), fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
            # The legend beside the axes, never over the data.
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
            fig.tight_layout()
            for ext in ("png", "svg"):
                f = os.path.join(out_dir, "%s_%s.%s" % (sc["scene"], m, ext))
                fig.savefig(f, dpi=120, bbox_inches="tight")
                written.append(f)
            plt.close(fig)
        fits = {f["series"]: f["exponent"] for f in sc["fits"]}
        fig, ax = plt.subplots(figsize=(8, 5.5))
        for name, pts in sorted(cost_series(sc).items()):
            a = fits.get(name)
            lab = "%s (a = %.2f)" % (name, a) if a is not None else name
            # One colour per packing and per FEM degree (the same as the error charts'), one
            # line style and marker per kind of run: every series its own look.
            fem = name.startswith("FEM")
            key = " ".join(name.split()[:2]) if fem else name.split()[2]
            kind = ("per step" if "per step" in name else "to convergence" if "explicit" in name
                    else "static")
            ls, mk = {"static": ("-", "o"), "per step": ("--", "s"),
                      "to convergence": (":", "D")}[kind]
            if fem:
                ls, mk = "-.", "^"
            ax.plot([x for x, _ in pts], [y for _, y in pts], marker=mk, ms=4, ls=ls,
                    color=colours.get(key, "grey"), label=lab)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("size: particles (DEM) or DOFs (FEM)")
        ax.set_ylabel("warm wall time [s]")
        ax.set_title("%s: cost against size, t ~ n^a" % sc["scene"], fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        fig.tight_layout()
        for ext in ("png", "svg"):
            f = os.path.join(out_dir, "%s_cost.%s" % (sc["scene"], ext))
            fig.savefig(f, dpi=120, bbox_inches="tight")
            written.append(f)
        plt.close(fig)
    for f in written:
        print("chart: " + f)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--check":
        check(sys.argv[2])
    elif len(sys.argv) == 3:
        draw(sys.argv[1], sys.argv[2])
    else:
        sys.exit(__doc__)
