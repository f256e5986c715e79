#!/usr/bin/python3
"""Draw the maps of a quadsmc batch (results.csv and batch.json of one --out directory).

Usage:
    /usr/bin/python3 tools/batch/scripts/batch_plot.py DIR [--metric M]

  two or more swept keys: DIR/map_M.png, one heat map per variant side by side over the first
      two swept keys (x: the first, y: the second); each cell is the mean of M over the seeds
      (and over any further swept key); for M = pass the colour is the fraction of runs that
      pass, and every cell is annotated with it
  one swept key: DIR/line_M.png, M against the key, one line per variant (the median over the
      seeds) with the band from the smallest to the largest seed
  no swept key: a bar per variant (median, min-max whiskers)

A run that errored or has a non-finite metric counts as a failure and is left out of the means
of other metrics. Prints "figure: PATH". Exit status: 0 drawn, 2 bad input (no results.csv,
unknown metric), 1 the figure could not be written.
"""

import argparse
import csv
import json
import math
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def fail(msg):
    print("batch plot: " + msg, file=sys.stderr)
    sys.exit(2)


def value(row, metric):
    if metric == "pass":
        return 1.0 if row["pass"] == "1" else 0.0
    try:
        v = float(row[metric])
    except ValueError:
        return float("nan")
    return v if math.isfinite(v) else float("nan")


def short(v, metric):
    """A cell's annotation: percent for pass, else two significant digits (2.1e-5)."""
    if metric == "pass":
        return "%.0f" % (100 * v)
    text = "%.1e" % v
    mant, exp = text.split("e")
    return "%se%d" % (mant, int(exp)) if abs(v) >= 1e3 or (v != 0 and abs(v) < 1e-2) else "%.3g" % v


def label_of(metric):
    return "fraction of runs that pass" if metric == "pass" else metric


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--metric", default="pass")
    a = ap.parse_args()
    csv_path = os.path.join(a.dir, "results.csv")
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
        with open(os.path.join(a.dir, "batch.json")) as f:
            info = json.load(f)
    except OSError as e:
        fail(str(e))
    if not rows:
        fail(csv_path + ": no rows")
    if a.metric != "pass" and a.metric not in rows[0]:
        numeric = [k for k in rows[0] if k not in ("cell", "seed", "variant", "first_failure")]
        fail("--metric %s: not a column of %s (one of pass, %s)" % (a.metric, csv_path, ", ".join(numeric)))
    keys = [s["key"] for s in info["grid"]["sweeps"]]
    variants = info["grid"]["variants"]
    title = "%s: %s" % (os.path.basename(info["config"]), label_of(a.metric))
    if info.get("sets"):
        title += "\n" + "\n".join(textwrap.wrap(", ".join(info["sets"]), 100))
    nv = len(variants)
    if len(keys) >= 2:
        xs = [float(v) for v in info["grid"]["sweeps"][0]["values"]]
        ys = [float(v) for v in info["grid"]["sweeps"][1]["values"]]
        fig, axes = plt.subplots(1, nv, figsize=(3.6 * nv + 1.2, 3.6), squeeze=False, sharey=True)
        grids = []
        for v in variants:
            acc = np.zeros((len(ys), len(xs)))
            cnt = np.zeros((len(ys), len(xs)))
            for r in rows:
                if r["variant"] != v:
                    continue
                i = xs.index(float(r[keys[0]]))
                j = ys.index(float(r[keys[1]]))
                val = value(r, a.metric)
                if math.isnan(val):
                    continue
                acc[j, i] += val
                cnt[j, i] += 1
            with np.errstate(invalid="ignore"):
                grids.append(np.where(cnt > 0, acc / np.maximum(cnt, 1), np.nan))
        finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
        if a.metric == "pass":
            vmin, vmax, cmap = 0.0, 1.0, "RdYlGn"
        else:
            vmin = float(finite.min()) if finite.size else 0.0
            vmax = float(finite.max()) if finite.size else 1.0
            cmap = "viridis"
        norm = None
        if a.metric != "pass" and finite.size and vmin > 0 and vmax / vmin > 100:
            norm = matplotlib.colors.LogNorm(vmin=vmin, vmax=vmax)
        def edges(c):
            c = np.asarray(c)
            if len(c) == 1:
                return np.array([c[0] - 0.5, c[0] + 0.5])
            mid = (c[1:] + c[:-1]) / 2
            return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
        im = None
        for ax, v, g in zip(axes[0], variants, grids):
            if norm is not None:
                im = ax.pcolormesh(edges(xs), edges(ys), g, cmap=cmap, norm=norm, shading="flat")
            else:
                im = ax.pcolormesh(edges(xs), edges(ys), g, cmap=cmap, vmin=vmin, vmax=vmax, shading="flat")
            ax.set_title(v)
            ax.set_xlabel(keys[0])
            if len(xs) * len(ys) <= 100:  # the value in every cell (pass: in percent)
                for j, y in enumerate(ys):
                    for i, x in enumerate(xs):
                        if np.isfinite(g[j, i]):
                            dark = im.norm(g[j, i]) < 0.35 if a.metric != "pass" else False
                            ax.text(x, y, short(g[j, i], a.metric), ha="center", va="center", fontsize=6,
                                    color="white" if dark else "black")
        axes[0][0].set_ylabel(keys[1])
        fig.colorbar(im, ax=axes[0].tolist(), label=label_of(a.metric), shrink=0.9)
        fig.suptitle(title, fontsize=9, y=1.04)
        out = os.path.join(a.dir, "map_%s.png" % a.metric)
    else:
        fig, ax = plt.subplots(figsize=(6, 3.8))
        for v in variants:
            by = {}
            for r in rows:
                if r["variant"] != v:
                    continue
                x = float(r[keys[0]]) if keys else 0.0
                by.setdefault(x, []).append(value(r, a.metric))
            x = sorted(by)
            med = [np.nanmedian(by[k]) if np.isfinite(by[k]).any() else np.nan for k in x]
            lo = [np.nanmin(by[k]) if np.isfinite(by[k]).any() else np.nan for k in x]
            hi = [np.nanmax(by[k]) if np.isfinite(by[k]).any() else np.nan for k in x]
            if keys:
                line, = ax.plot(x, med, marker=".", label=v)
                ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2)
            else:
                i = variants.index(v)
                ax.bar(i, med[0], yerr=[[med[0] - lo[0]], [hi[0] - med[0]]], label=v)
        ax.set_xlabel(keys[0] if keys else "variant")
        ax.set_ylabel(label_of(a.metric))
        if a.metric != "pass":
            vals = [value(r, a.metric) for r in rows]
            pos = [x for x in vals if math.isfinite(x) and x > 0]
            if pos and len(pos) == len([x for x in vals if math.isfinite(x)]) and max(pos) / min(pos) > 100:
                ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(title + "\nmedian, band: min-max over %d seed(s)" % len(info["grid"]["seeds"]), fontsize=8)
        out = os.path.join(a.dir, "line_%s.png" % a.metric)
    try:
        fig.savefig(out, dpi=90, bbox_inches="tight")
    except OSError as e:
        print("batch plot: " + str(e), file=sys.stderr)
        sys.exit(1)
    print("figure: " + out)


if __name__ == "__main__":
    main()
