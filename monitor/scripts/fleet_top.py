#!/usr/bin/python3
"""Render a fleet's top view from `quadsmc sim` of a fleet (docs/fleet.md).

Usage:
    /usr/bin/python3 monitor/scripts/fleet_top.py FLEET_TRACKS_CSV SEPARATION_CSV OUT_DIR

Writes OUT_DIR/fleet_top.png: left, every vehicle's track in x-y (every 100th step; a dot at
the start, a cross at the end, the lowest and highest ids labelled); right, the fleet's minimum
separation versus t. Prints "figure: PATH".

Exit status: 0 on success, 2 on a usage error or an unusable CSV, 1 if the figure cannot be
written.
"""

import csv
import sys


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    tracks_path, sep_path, out_dir = argv[1], argv[2], argv[3]
    tracks = {}
    try:
        with open(tracks_path, newline="") as f:
            for row in csv.DictReader(f):
                tracks.setdefault(int(row["id"]), []).append((float(row["x"]), float(row["y"])))
        t, sep = [], []
        with open(sep_path, newline="") as f:
            for row in csv.DictReader(f):
                t.append(float(row["t"]))
                sep.append(float(row["min_separation_m"]))
    except (OSError, KeyError, ValueError) as e:
        print(f"fleet_top.py: {e}", file=sys.stderr)
        return 2
    if not tracks:
        print(f"fleet_top.py: {tracks_path}: no track", file=sys.stderr)
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, right) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [3, 2]})
    ids = sorted(tracks)
    for vid in ids:
        xs = [p[0] for p in tracks[vid]]
        ys = [p[1] for p in tracks[vid]]
        (line,) = top.plot(xs, ys, lw=0.8)
        top.plot(xs[0], ys[0], "o", ms=3, color=line.get_color())
        top.plot(xs[-1], ys[-1], "x", ms=4, color=line.get_color())
        if vid in (ids[0], ids[-1]):
            top.annotate(str(vid), (xs[-1], ys[-1]), fontsize=7)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_aspect("equal", adjustable="datalim")
    top.set_title(f"{len(ids)} vehicles: top view (o start, x end)")
    top.grid(True, lw=0.3)
    if sep:
        right.plot(t, sep, lw=1.0)
        right.set_xlabel("t [s]")
        right.set_ylabel("minimum separation [m]")
        right.set_ylim(0, 1.1 * max(sep))
        right.set_title(f"minimum separation: {min(sep):.3f} m")
        right.grid(True, lw=0.3)
    else:
        right.set_axis_off()
    fig.tight_layout()
    path = out_dir + "/fleet_top.png"
    try:
        fig.savefig(path, dpi=110)
    except OSError as e:
        print(f"fleet_top.py: {e}", file=sys.stderr)
        return 1
    print(f"figure: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
