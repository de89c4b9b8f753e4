#!/usr/bin/env python3
"""Plots one run record (the CSV of `rmc sim` / `rmc launch`): desired vs measured joint positions, the tracking
error norm |q_d - q| and the applied torques.

Usage: python3 scripts/plot_run.py RUN.csv OUT.png [--title TEXT]
Needs matplotlib (Debian: python3-matplotlib).
"""
import argparse
import csv
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    sys.exit("plot_run.py: matplotlib is missing (apt-get install -y python3-matplotlib)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("png")
    parser.add_argument("--title", default=None)
    args = parser.parse_args()
    with open(args.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_run.py: {args.csv}: no rows")
    dof = sum(1 for key in rows[0] if key.startswith("q.") and key[2:].isdigit())
    t = [float(r["t"]) for r in rows]
    q = [[float(r[f"q.{i}"]) for r in rows] for i in range(dof)]
    q_d = [[float(r[f"q_d.{i}"]) for r in rows] for i in range(dof)]
    tau = [[float(r[f"tau.{i}"]) for r in rows] for i in range(dof)]
    error = [math.sqrt(sum((q_d[i][k] - q[i][k]) ** 2 for i in range(dof))) for k in range(len(rows))]

    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for i in range(dof):
        line, = axes[0].plot(t, q_d[i], "--", linewidth=1)
        axes[0].plot(t, q[i], color=line.get_color(), linewidth=1, label=f"joint {i + 1}")
    axes[0].set_ylabel("q [rad] (dashed: q_d)")
    axes[0].legend(ncol=min(dof, 7), fontsize=7, loc="upper right")
    axes[1].semilogy(t, [max(e, 1e-12) for e in error], linewidth=1)
    axes[1].set_ylabel("|q_d - q| [rad]")
    for i in range(dof):
        axes[2].plot(t, tau[i], linewidth=1)
    axes[2].set_ylabel("tau applied [N m]")
    axes[2].set_xlabel("t [s]")
    axes[0].set_title(args.title or os.path.basename(args.csv))
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"plot_run.py: wrote {args.png} ({len(rows)} rows, {dof} joints)")


if __name__ == "__main__":
    main()
