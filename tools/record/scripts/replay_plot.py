#!/usr/bin/env python3
"""Plots `quadsmc replay --csv` output: the recorded and the replayed command per field over time,
and their difference. Usage: replay_plot.py REPLAY.csv OUT.png [TITLE]. Exit 0 written, 1 error."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIELDS = ["yaw_rate", "forward_accel", "tau1", "tau3", "tau4"]
UNITS = {"yaw_rate": "rad/s", "forward_accel": "m/s²", "tau1": "N", "tau3": "N m", "tau4": "N m"}


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print("replay_plot: %s has no rows" % sys.argv[1], file=sys.stderr)
        return 1
    t = [float(r["t"]) for r in rows]
    fig, axes = plt.subplots(len(FIELDS), 2, figsize=(12, 2.2 * len(FIELDS)), sharex=True)
    for i, name in enumerate(FIELDS):
        rec = [float(r[name + "_recorded"]) for r in rows]
        rep = [float(r[name + "_replayed"]) for r in rows]
        axes[i][0].plot(t, rec, label="recorded", lw=1.0)
        axes[i][0].plot(t, rep, label="replayed", lw=0.8, ls="--")
        axes[i][0].set_ylabel("%s [%s]" % (name, UNITS[name]))
        axes[i][1].plot(t, [b - a for a, b in zip(rec, rep)], lw=0.8, color="C3")
        axes[i][1].set_ylabel("replayed − recorded")
    axes[0][0].legend(loc="upper right")
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    fig.suptitle(sys.argv[3] if len(sys.argv) > 3 else "quadsmc replay")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
