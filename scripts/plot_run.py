#!/usr/bin/env python3
"""Plots of one lbdem run: time series (eta_r by both stress routes, N1*, N2*,
contact share, R_c) and the Lambert equal-area projection of the particle axes
at several strains (physics.md section 2). PNG and PDF into RUNDIR/plots/.

    scripts/plot_run.py RUNDIR
"""
import json
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def axes_from_quaternions(q):
    """Symmetry axis n = R(q) e_z for rows (w, x, y, z)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)


def lambert(n):
    n = np.where(n[:, 1:2] < 0, -n, n)
    s = np.sqrt(2.0 / (1.0 + n[:, 1]))
    return s * n[:, 0], s * n[:, 2]


def main(rundir):
    out = os.path.join(rundir, "plots")
    os.makedirs(out, exist_ok=True)
    summary = json.load(open(os.path.join(rundir, "summary.json")))
    with h5py.File(os.path.join(rundir, "timeseries.h5"), "r") as f:
        strain = f["/time/strain"][:, 0]
        eta_w = f["/eta_r"][:, 0]
        sv = f["/stress/sigma_volume_Pa"][:]
        sw = f["/stress/sigma12_wall_Pa"][:, 0]
        sc = f["/stress/sigma_contact_Pa"][:] if "/stress/sigma_contact_Pa" in f else None
        rc = f["/contacts/R_c"][:, 0] if "/contacts/R_c" in f else None
        quat = f["/particles/quaternion_wxyz"][:] if "/particles/quaternion_wxyz" in f else None
    eg = sw / eta_w  # eta_f gamma_dot in Pa, per sample
    eta_v = sv[:, 3] / eg
    n1 = (sv[:, 0] - sv[:, 1]) / sw
    n2 = (sv[:, 1] - sv[:, 2]) / sw
    title = "{}: phi = {:.3f}, alpha = {:.3f}, {} particles".format(
        summary["scene"]["name"], summary.get("phi", 0), summary.get("alpha", 0), summary.get("n_particles", 0))
    window = summary["strain_window"]

    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax[0, 0].plot(strain, eta_w, label="wall route")
    ax[0, 0].plot(strain, eta_v, label="volume route", alpha=0.8)
    ax[0, 0].axhline(summary["eta_r"], color="k", lw=0.8, ls="--",
                     label="mean {:.3f} ± {:.3f}".format(summary["eta_r"], summary["eta_r_err"]))
    ax[0, 0].set_ylabel("η_r")
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].plot(strain, n1, label="N1*")
    ax[0, 1].plot(strain, n2, label="N2*")
    ax[0, 1].axhline(0, color="k", lw=0.5)
    ax[0, 1].set_ylabel("normal stress differences")
    ax[0, 1].legend(fontsize=8)
    if sc is not None:
        ax[1, 0].plot(strain, sc[:, 3] / sw, label="contact share η_r^p/η_r")
        ax[1, 0].legend(fontsize=8)
    ax[1, 0].set_ylabel("contact share")
    if rc is not None:
        ax[1, 1].plot(strain, rc)
    ax[1, 1].set_ylabel("R_c (contacts per particle)")
    for a in ax.flat:
        a.axvspan(window[0], window[1], color="0.9", zorder=0)
    for a in ax[1]:
        a.set_xlabel("strain γ̇t")
    fig.suptitle(title)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, "timeseries." + ext), dpi=120)
    plt.close(fig)

    if quat is not None and len(quat):
        picks = sorted(set([0, len(quat) // 3, 2 * len(quat) // 3, len(quat) - 1]))
        fig, ax = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 3.4))
        ax = np.atleast_1d(ax)
        for a, k in zip(ax, picks):
            n = axes_from_quaternions(quat[k].reshape(-1, 4))
            X, Z = lambert(n)
            a.hist2d(X, Z, bins=12, range=[[-1.45, 1.45], [-1.45, 1.45]], cmap="viridis")
            a.add_patch(plt.Circle((0, 0), np.sqrt(2), fill=False, color="w"))
            a.set_aspect("equal")
            a.set_title("strain {:.2f}".format(strain[k]), fontsize=9)
            a.set_xlabel("X (flow)")
        ax[0].set_ylabel("Z (vorticity)")
        fig.suptitle("orientation: Lambert projection of n (n_y >= 0)", fontsize=10)
        fig.tight_layout()
        for ext in ("png", "pdf"):
            fig.savefig(os.path.join(out, "orientation." + ext), dpi=120)
        plt.close(fig)
    print("plots: {}/timeseries.png, {}/orientation.png (and .pdf)".format(out, out))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
