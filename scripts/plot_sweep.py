#!/usr/bin/env python3
"""Plots of a sweep (lbdem sweep ... -> OUTPUT/table.csv, lbdem fit -> fits.json):
eta_r vs phi per alpha with the fits, eta_r over the sphere value, contact share,
N1* and N2*, R_d and R_c vs phi. PNG and PDF into OUTPUT/plots/.

    scripts/plot_sweep.py OUTPUT [fits.json]
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(table):
    rows = [r for r in csv.DictReader(open(table)) if r["status"] == "completed"]
    by = {}
    for r in rows:
        a = round(float(r["alpha"]), 3)
        by.setdefault(a, []).append(r)
    for a in by:
        by[a].sort(key=lambda r: float(r["phi"]))
    return by


def col(rs, k):
    return np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan for r in rs])


def model(m, p):
    name = m["model"]
    if name.startswith("Einstein"):
        return lambda x: 1 + m["B"] * x
    if name.startswith("Maron"):
        return lambda x: (1 - x / m["phi_m"]) ** -2
    if name.startswith("Batchelor"):
        return lambda x: 1 + m["B"] * x + 6.95 * x * x
    if "both free" in name:
        return lambda x: (1 - x / m["phi_m"]) ** (-m["B"] * m["phi_m"])
    if name.startswith("Krieger"):
        pm = float(name.split("=")[1].split()[0])
        return lambda x: (1 - x / pm) ** (-m["B"] * pm)
    return None


def main(out, fits_path=None):
    by = load(os.path.join(out, "table.csv"))
    fits = json.load(open(fits_path)) if fits_path and os.path.exists(fits_path) else {}
    pd = os.path.join(out, "plots")
    os.makedirs(pd, exist_ok=True)
    fig, ax = plt.subplots(2, 3, figsize=(14, 8))
    sphere = by.get(1.0)
    for a, rs in sorted(by.items()):
        phi, eta, err = col(rs, "phi"), col(rs, "eta_r"), col(rs, "eta_r_err")
        line = ax[0, 0].errorbar(phi, eta, yerr=err, fmt="o", label="α = {:g}".format(a))
        for m in fits.get("{:g}".format(a), []):
            f = model(m, phi)
            if f is None or m.get("R2") is None or not np.isfinite(m.get("R2") or np.nan):
                continue
            xs = np.linspace(0, phi.max(), 100)
            ax[0, 0].plot(xs, f(xs), color=line[0].get_color(), lw=0.8, alpha=0.6)
        if sphere is not None:
            sp = {round(float(r["phi"]), 2): float(r["eta_r"]) for r in sphere}
            ratio = [e / sp.get(round(p, 2), np.nan) for p, e in zip(phi, eta)]
            ax[0, 1].plot(phi, ratio, "o-", label="α = {:g}".format(a))
        ax[0, 2].plot(phi, col(rs, "eta_p_fraction"), "o-", label="α = {:g}".format(a))
        ax[1, 0].plot(phi, col(rs, "N1"), "o-", label="N1*, α = {:g}".format(a))
        ax[1, 0].plot(phi, col(rs, "N2"), "s--", color=ax[1, 0].lines[-1].get_color(), label="N2*")
        ax[1, 1].plot(phi, col(rs, "R_d"), "o-", label="α = {:g}".format(a))
        ax[1, 2].plot(phi, col(rs, "R_c"), "o-", label="α = {:g}".format(a))
    labels = [("η_r (lines: fits)", ax[0, 0]), ("η_r / η_r(sphere)", ax[0, 1]), ("contact share η_r^p/η_r", ax[0, 2]),
              ("N1*, N2*", ax[1, 0]), ("R_d", ax[1, 1]), ("R_c", ax[1, 2])]
    for t, a in labels:
        a.set_xlabel("φ")
        a.set_ylabel(t)
        a.legend(fontsize=7)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(pd, "sweep." + ext), dpi=120)
    print("plots: {}/sweep.png (and .pdf)".format(pd))


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(*sys.argv[1:])
