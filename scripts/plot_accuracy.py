#!/usr/bin/env python3
"""Run time against error from the accuracy harness (build/release/bin/lbdem-bench-accuracy):
one panel per reference problem, |error| against wall time for every case,
coloured by knob, with the Pareto front (no other case is both faster and more
accurate). PNG and PDF into OUTPUT/, and OUTPUT/pareto.csv.

    scripts/plot_accuracy.py results/accuracy/accuracy.csv [OUTPUT]

Top row: error against the finest setting of the case's own knob (the other knobs
at the base), with the Pareto front over these; bottom row: error against the
external reference where the problem has one (Jeffery ODE, Sangani-Acrivos),
which includes the base resolution's own error (columns error_finest, error_ref).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def num(v):
    try:
        return float(v)
    except ValueError:
        return math.nan


def error_of(r):
    e = num(r["error_ref"])
    return e if not math.isnan(e) else num(r["error_finest"])


def pareto(points):
    """points: (seconds, |error|, row); the front sorted by time."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p[0], p[1])):
        if p[1] < best:
            front.append(p)
            best = p[1]
    return front


def main():
    table = sys.argv[1] if len(sys.argv) > 1 else "results/accuracy/accuracy.csv"
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.dirname(os.path.abspath(table))
    os.makedirs(out, exist_ok=True)
    rows = list(csv.DictReader(open(table)))
    problems = [p for p in ("jeffery", "drag", "suspension") if any(r["problem"] == p for r in rows)]
    names = {"jeffery": "Jeffery period, alpha = 0.4", "drag": "L4 drag K, chi = 0.5",
             "suspension": "eta_r, 14 spheres, phi = 0.2"}
    refs = {"jeffery": "Jeffery ODE", "drag": "Sangani-Acrivos"}
    knobs = sorted({r["knob"] for r in rows})
    colours = {k: plt.cm.tab10(i % 10) for i, k in enumerate(knobs)}
    # Row 0: error against the finest setting of the same knob (what a knob costs in
    # accuracy; the Pareto front of these). Row 1: error against the external
    # reference, which mixes in the error of the base resolution.
    fig, axes = plt.subplots(2, len(problems), figsize=(5.2 * len(problems), 8.4), squeeze=False)
    with open(os.path.join(out, "pareto.csv"), "w") as pf:
        pf.write("problem,knob,value,seconds,abs_error_vs_finest\n")
        for col, prob in enumerate(problems):
            for row, column in enumerate(("error_finest", "error_ref")):
                ax = axes[row][col]
                rs = [r for r in rows if r["problem"] == prob]
                seen, pts = set(), []
                for r in rs:
                    t, e = num(r["seconds"]), abs(num(r[column]))
                    if math.isnan(t) or math.isnan(e):
                        continue
                    key = (r["knob"], r["value"])
                    if key in seen:
                        continue
                    seen.add(key)
                    e = max(e, 1e-5)  # the finest case itself (0) at the bottom of the axis
                    pts.append((t, e, r))
                    labels = ax.get_legend_handles_labels()[1]
                    ax.scatter(t, e, color=colours[r["knob"]], s=28,
                               marker="*" if r["knob"] == "preset" else "o",
                               label=r["knob"] if r["knob"] not in labels else None)
                    ax.annotate(r["value"], (t, e), fontsize=6, xytext=(3, 2), textcoords="offset points")
                if not pts:
                    ax.text(0.5, 0.5, "no closed-form reference", ha="center", transform=ax.transAxes)
                    ax.set_axis_off()
                    continue
                if row == 0:
                    front = pareto([p for p in pts if p[1] > 1e-5])
                    ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1, label="Pareto front")
                    for p in front:
                        pf.write(f'{prob},{p[2]["knob"]},{p[2]["value"]},{p[0]:.3f},{p[1]:.5g}\n')
                    budget = {"jeffery": 0.03, "suspension": 0.02}.get(prob)
                    if budget:
                        ax.axhline(budget, color="grey", lw=0.8, ls=":")
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.set_xlabel("wall time (s, 2 cores)")
                ax.set_ylabel("|relative error| vs " + ("finest of the knob" if row == 0 else refs.get(prob, "")))
                ax.set_title(names[prob], fontsize=9)
                ax.legend(fontsize=6)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"accuracy.{ext}"), dpi=120)
    print(f"wrote {out}/accuracy.png, accuracy.pdf, pareto.csv")


if __name__ == "__main__":
    main()
