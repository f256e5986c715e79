#!/usr/bin/python3
"""Render the paper's figures (Fig. 2 .. Fig. 5) from a quadsmc telemetry CSV.

Usage:
    /usr/bin/python3 monitor/scripts/figures.py TELEMETRY_CSV OUT_DIR

Writes OUT_DIR/fig2.png .. OUT_DIR/fig5.png and prints one line per figure
("figure: PATH") to stdout.

  fig2  3-D position path (x, y, z); s2 and s2dot versus t (symlog y)
  fig3  theta and psi versus t
  fig4  u0 and u1 versus t (u1 on symlog, plus u1 for t >= 0.5 s on a linear scale)
  fig5  chained coordinates x0, x1, x2 for t in [0, 0.5] s

Path runs (the columns x_ref, y_ref, cross_track present: guidance laws with a
reference position, docs/guidance.md) also get
  path.png         top view: the flown path (x, y) over the reference path p*(t), and the
                   waypoints when summary.json beside the figures names them
  cross_track.png  cross-track error and heading error x0 versus t

Optional columns: `swap` (1 at a step where a controller swap took effect) draws
a dashed vertical line at each swap time in every time-series axis; `variant`
(active controller variant id) is used to label those lines.

Exit status: 0 on success, 2 on a usage error or an unusable CSV (missing,
empty, unparsable, or lacking a needed column), 1 if a figure cannot be written.
"""

import argparse
import json
import os
import sys
import warnings

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.gridspec import GridSpec  # noqa: E402
from matplotlib.ticker import FixedLocator, NullLocator  # noqa: E402
from mpl_toolkits.mplot3d import Axes3D  # noqa: E402,F401  (registers the 3-D projection)

PROG = "figures.py"

REQUIRED = ("t", "x", "y", "z", "theta", "psi", "x0", "x1", "x2",
            "s2", "s2dot", "u0", "u1")
OPTIONAL = ("swap", "variant", "x_ref", "y_ref", "cross_track", "along_track")

DPI = 110
FIGSIZE = (10.0, 4.0)
S2_LINTHRESH = 1e-3
U1_LINTHRESH = 0.1
U1_ZOOM_T0 = 0.5     # [s] start of the linear-scale u1 panel
FIG5_T_END = 0.5     # [s] end of the Fig. 5 window
MAX_SWAP_LABELS = 12  # label at most this many swap lines per axis (all are drawn)


class CsvError(Exception):
    """The telemetry CSV cannot be used; message is one line."""


def fail(path, msg, code=2):
    sys.stderr.write("%s: error: %s: %s\n" % (PROG, path, msg))
    sys.exit(code)


# --------------------------------------------------------------------------- input

def read_header(path):
    try:
        with open(path, "r", newline="") as f:
            line = f.readline()
    except FileNotFoundError:
        raise CsvError("no such file")
    except IsADirectoryError:
        raise CsvError("is a directory, not a CSV file")
    except (OSError, UnicodeDecodeError) as e:
        raise CsvError("cannot read: %s" % (getattr(e, "strerror", None) or e))
    line = line.lstrip("\ufeff").strip()
    if not line:
        raise CsvError("file is empty (no header row)")
    names = [n.strip() for n in line.split(",")]
    index = {}
    for i, n in enumerate(names):
        index.setdefault(n, i)
    return names, index


def load_telemetry(path):
    """Return a dict name -> float64 array for the REQUIRED and present OPTIONAL columns."""
    names, index = read_header(path)
    missing = [c for c in REQUIRED if c not in index]
    if missing:
        raise CsvError("missing required column%s: %s (header has: %s)" % (
            "s" if len(missing) > 1 else "", ", ".join(missing),
            ",".join(names) if len(names) <= 12 else ",".join(names[:12]) + ",..."))
    wanted = list(REQUIRED) + [c for c in OPTIONAL if c in index]
    usecols = [index[c] for c in wanted]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "input contained no data" is reported below
        try:
            data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=usecols,
                              ndmin=2, dtype=np.float64)
        except ValueError as e:
            # Fall back for a ragged file (e.g. a run interrupted mid-line): skip bad rows.
            try:
                data = np.genfromtxt(path, delimiter=",", skip_header=1, usecols=usecols,
                                     dtype=np.float64, invalid_raise=False)
                data = np.atleast_2d(data)
            except Exception:
                data = None
            first = str(e).strip().splitlines()[0] if str(e).strip() else "parse error"
            if data is None or data.size == 0 or data.shape[1] != len(usecols):
                raise CsvError("cannot parse data rows: %s" % first)
            sys.stderr.write("%s: warning: %s: unparsable values masked / ragged rows "
                             "skipped (%s)\n" % (PROG, path, first))
    if data.size == 0 or data.shape[0] == 0:
        raise CsvError("no data rows after the header")
    cols = {c: data[:, i].copy() for i, c in enumerate(wanted)}
    # Drop rows whose time stamp is not finite; mask every other non-finite value as NaN
    # (matplotlib leaves a gap there instead of drawing to infinity).
    keep = np.isfinite(cols["t"])
    if not keep.any():
        raise CsvError("column 't' has no finite values")
    for c in cols:
        a = cols[c][keep]
        a[~np.isfinite(a)] = np.nan
        cols[c] = a
    return cols


# --------------------------------------------------------------------------- helpers

def swap_events(cols):
    """List of (t, label) where a controller swap took effect; empty if no `swap` column."""
    if "swap" not in cols:
        return []
    sw = cols["swap"]
    idx = np.nonzero(np.nan_to_num(sw, nan=0.0) > 0.5)[0]
    events = []
    variant = cols.get("variant")
    for i in idx:
        label = "swap"
        if variant is not None and np.isfinite(variant[i]):
            label = "swap \u2192 v%d" % int(round(variant[i]))
        events.append((float(cols["t"][i]), label))
    return events


def mark_swaps(ax, events, tmin=None, tmax=None):
    """Dashed vertical line (and a small rotated label) at each swap time inside [tmin, tmax]."""
    if not events:
        return
    xlim = ax.get_xlim()
    lo = xlim[0] if tmin is None else tmin
    hi = xlim[1] if tmax is None else tmax
    shown = [(t, lab) for t, lab in events if lo <= t <= hi]
    for k, (t, lab) in enumerate(shown):
        ax.axvline(t, color="tab:red", linestyle="--", linewidth=0.9, alpha=0.8,
                   label="controller swap" if k == 0 else None)
        if k < MAX_SWAP_LABELS:
            ax.text(t, 0.98, " " + lab, transform=ax.get_xaxis_transform(),
                    rotation=90, va="top", ha="right", fontsize=7, color="tab:red")
    ax.set_xlim(xlim)  # keep the limits chosen before the swap lines were added


def finite_range(a):
    f = a[np.isfinite(a)]
    if f.size == 0:
        return None
    return float(f.min()), float(f.max())


def no_data(ax, msg):
    ax.text(0.5, 0.5, msg, transform=ax.transAxes, ha="center", va="center",
            fontsize=9, color="0.4")


def thin_symlog_ticks(ax, y, linthresh, max_decades=4):
    """Major ticks 0, +-10^k on a symlog axis, at most ~max_decades per sign (readable labels)."""
    r = finite_range(y)
    if r is None:
        return
    lo, hi = r
    m = max(abs(lo), abs(hi))
    if m <= linthresh:
        return
    kmin = int(np.floor(np.log10(linthresh)))
    kmax = int(np.ceil(np.log10(m)))
    step = max(1, int(np.ceil((kmax - kmin + 1) / float(max_decades))))
    ks = list(range(kmax, kmin - 1, -step))[::-1]
    ticks = [0.0]
    if hi > linthresh:
        ticks += [10.0 ** k for k in ks]
    if lo < -linthresh:
        ticks += [-(10.0 ** k) for k in ks]
    lo_lim, hi_lim = sorted(ax.get_ylim())
    if sum(1 for v in ticks if lo_lim <= v <= hi_lim) < 3:
        return  # narrow range (e.g. very short run): keep matplotlib's own symlog ticks
    ax.yaxis.set_major_locator(FixedLocator(sorted(ticks)))
    ax.yaxis.set_minor_locator(NullLocator())


def note_extreme(ax, t, y, name, unit):
    """Corner note with the largest |y| and when it occurs (early spikes hide at t ~ 0)."""
    ok = np.isfinite(y)
    if not ok.any():
        return
    i = int(np.nanargmax(np.abs(np.where(ok, y, np.nan))))
    ax.text(0.99, 0.04, "max |%s| = %.4g %s at t = %.3g s" % (name, abs(y[i]), unit, t[i]),
            transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
            bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.7", alpha=0.85))


def time_axis(ax, t, y, ylabel, title=None, symlog=None, color=None, label=None,
              events=(), tmin=None, tmax=None):
    """Plot y(t) on ax with grid/labels; symlog = linthresh or None."""
    few = np.count_nonzero(np.isfinite(y)) < 50  # markers so a very short run is still visible
    ax.plot(t, y, color=color, linewidth=1.0, label=label, marker="." if few else None)
    if symlog is not None:
        ax.set_yscale("symlog", linthresh=symlog)
        thin_symlog_ticks(ax, y, symlog)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, which="major", alpha=0.4)
    if finite_range(y) is None:
        no_data(ax, "no finite data")
    if tmin is not None and tmax is not None and tmax > tmin:
        pad = 0.02 * (tmax - tmin)  # small margin so a spike at t = t0 is not hidden by the spine
        ax.set_xlim(tmin - pad, tmax + pad)
    mark_swaps(ax, list(events), tmin, tmax)


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    try:
        fig.savefig(path, dpi=DPI)
    except OSError as e:
        plt.close(fig)
        fail(path, "cannot write figure: %s" % (e.strerror or e), code=1)
    plt.close(fig)
    written.append(path)
    print("figure: %s" % path, flush=True)


# --------------------------------------------------------------------------- figures

def fig2(c, events, out_dir, written):
    t = c["t"]
    fig = plt.figure(figsize=FIGSIZE, layout="constrained")
    gs = GridSpec(2, 2, figure=fig, width_ratios=[1.0, 1.25])

    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    x, y, z = c["x"], c["y"], c["z"]
    ax3.plot(x, y, z, color="tab:blue", linewidth=1.2, label="path")
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    if ok.any():
        i0, i1 = np.nonzero(ok)[0][[0, -1]]
        ax3.scatter([x[i0]], [y[i0]], [z[i0]], color="tab:green", marker="o", s=36,
                    depthshade=False, label="start (t=%.3g s)" % t[i0])
        ax3.scatter([x[i1]], [y[i1]], [z[i1]], color="tab:red", marker="s", s=36,
                    depthshade=False, label="end (t=%.3g s)" % t[i1])
        for setlim, a in ((ax3.set_xlim, x), (ax3.set_ylim, y), (ax3.set_zlim, z)):
            lo, hi = finite_range(a[ok])
            pad = 0.05 * (hi - lo) if hi > lo else max(0.5, 0.05 * abs(lo))
            setlim(lo - pad, hi + pad)
        ax3.legend(loc="upper left", fontsize=7)
    else:
        ax3.text2D(0.5, 0.5, "no finite position data", transform=ax3.transAxes,
                   ha="center", color="0.4")
    ax3.set_xlabel("x [m]", fontsize=8)
    ax3.set_ylabel("y [m]", fontsize=8)
    ax3.set_zlabel("z [m]", fontsize=8)
    ax3.tick_params(labelsize=7)
    ax3.set_title("3-D path of the position", fontsize=10)

    ax_s = fig.add_subplot(gs[0, 1])
    ax_d = fig.add_subplot(gs[1, 1], sharex=ax_s)
    tmin, tmax = float(t[0]), float(t[-1])
    time_axis(ax_s, t, c["s2"], "s2 [m/s]", symlog=S2_LINTHRESH, color="tab:blue",
              events=events, tmin=tmin, tmax=tmax,
              title="s2 and s2dot (symlog y, linthresh %g)" % S2_LINTHRESH)
    time_axis(ax_d, t, c["s2dot"], "s2dot [m/s$^2$]", symlog=S2_LINTHRESH,
              color="tab:orange", events=events, tmin=tmin, tmax=tmax)
    note_extreme(ax_s, t, c["s2"], "s2", "m/s")
    note_extreme(ax_d, t, c["s2dot"], "s2dot", "m/s$^2$")
    ax_s.tick_params(labelbottom=False)
    ax_d.set_xlabel("t [s]")
    fig.suptitle("Fig. 2 (paper): position path and sliding variable s2, s2dot "
                 "(right: symlog y scale)", fontsize=11)
    save(fig, out_dir, "fig2.png", written)


def fig3(c, events, out_dir, written):
    t = c["t"]
    tmin, tmax = float(t[0]), float(t[-1])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=FIGSIZE, layout="constrained", sharex=True)
    time_axis(a1, t, c["theta"], "theta [rad]", title="pitch angle theta",
              color="tab:blue", events=events, tmin=tmin, tmax=tmax)
    time_axis(a2, t, c["psi"], "psi [rad]", title="yaw angle psi",
              color="tab:orange", events=events, tmin=tmin, tmax=tmax)
    for a in (a1, a2):
        a.set_xlabel("t [s]")
    fig.suptitle("Fig. 3 (paper): attitude angles theta and psi versus time", fontsize=11)
    save(fig, out_dir, "fig3.png", written)


def fig4(c, events, out_dir, written):
    t = c["t"]
    tmin, tmax = float(t[0]), float(t[-1])
    fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=FIGSIZE, layout="constrained")
    time_axis(a0, t, c["u0"], "u0 [rad/s]", title="u0", color="tab:blue",
              events=events, tmin=tmin, tmax=tmax)
    time_axis(a1, t, c["u1"], "u1 [m/s$^2$]",
              title="u1 (symlog y, linthresh %g)" % U1_LINTHRESH, symlog=U1_LINTHRESH,
              color="tab:orange", events=events, tmin=tmin, tmax=tmax)
    note_extreme(a1, t, c["u1"], "u1", "m/s$^2$")
    sel = t >= U1_ZOOM_T0
    if sel.any() and finite_range(c["u1"][sel]) is not None:
        time_axis(a2, t[sel], c["u1"][sel], "u1 [m/s$^2$]",
                  title="u1 for t \u2265 %g s (linear y)" % U1_ZOOM_T0, color="tab:orange",
                  events=events, tmin=float(t[sel][0]), tmax=float(t[sel][-1]))
    else:
        a2.set_title("u1 for t \u2265 %g s (linear y)" % U1_ZOOM_T0, fontsize=10)
        a2.set_ylabel("u1 [m/s$^2$]")
        a2.grid(True, alpha=0.4)
        no_data(a2, "run ends at t = %.3g s\n(no data for t \u2265 %g s)" % (tmax, U1_ZOOM_T0))
    for a in (a0, a1, a2):
        a.set_xlabel("t [s]")
    fig.suptitle("Fig. 4 (paper): control inputs u0 and u1 versus time", fontsize=11)
    save(fig, out_dir, "fig4.png", written)


def fig5(c, events, out_dir, written):
    t = c["t"]
    sel = (t >= 0.0) & (t <= FIG5_T_END + 1e-12)
    if not sel.any():
        sel = np.ones_like(t, dtype=bool)  # odd time base: plot what there is
    ts = t[sel]
    tmin, tmax = float(ts[0]), float(ts[-1])
    if tmax <= tmin:
        tmin, tmax = None, None
    fig, axes = plt.subplots(1, 3, figsize=FIGSIZE, layout="constrained", sharex=True)
    specs = (("x0", "x0 [rad]", "tab:blue"),
             ("x1", "x1 [m/s]", "tab:orange"),
             ("x2", "x2 [m/s]", "tab:green"))
    for ax, (name, ylabel, color) in zip(axes, specs):
        time_axis(ax, ts, c[name][sel], ylabel, title=name, color=color,
                  events=events, tmin=tmin, tmax=tmax)
        ax.set_xlabel("t [s]")
    span = "t in [0, %g] s" % FIG5_T_END
    if float(t[-1]) < FIG5_T_END:
        span += " (run ends at %.3g s)" % float(t[-1])
    fig.suptitle("Fig. 5 (paper): chained-form states x0, x1, x2, %s" % span, fontsize=11)
    save(fig, out_dir, "fig5.png", written)


# --------------------------------------------------------------------------- main

def waypoints_of(out_dir):
    """The waypoints of a `waypoints` run, from summary.json beside the figures (None if none)."""
    try:
        with open(os.path.join(out_dir, "summary.json")) as f:
            wp = json.load(f).get("waypoints")
    except (OSError, ValueError):
        return None
    if not isinstance(wp, dict) or not wp.get("points"):
        return None
    return wp


def fig_path(c, events, out_dir, written):
    """Top view of a path run: flown path over the reference, start and end marked."""
    if "x_ref" not in c:
        return
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    ax.plot(c["x_ref"], c["y_ref"], color="0.6", lw=3.0, label="reference p*(t) (pursuit: target)")
    ax.plot(c["x"], c["y"], color="C0", lw=1.0, label="flown path")
    ax.plot(c["x"][:1], c["y"][:1], "o", color="C2", label="start")
    ax.plot(c["x"][-1:], c["y"][-1:], "s", color="C3", label="end")
    wp = waypoints_of(out_dir)
    if wp:
        xs = [p[0] for p in wp["points"]] + ([wp["points"][0][0]] if wp["closed"] else [])
        ys = [p[1] for p in wp["points"]] + ([wp["points"][0][1]] if wp["closed"] else [])
        ax.plot(xs, ys, "--", color="C1", lw=0.8, label="waypoint polygon")
        ax.plot(xs, ys, "D", color="C1", ms=5, label="waypoints")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    save(fig, out_dir, "path.png", written)


def fig_cross_track(c, events, out_dir, written):
    """Cross-track error (symlog) and heading error versus time for a path run."""
    if "cross_track" not in c:
        return
    t = c["t"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10.0, 6.0), sharex=True)
    time_axis(a1, t, c["cross_track"], "error [m]", title="cross-track error from p*(t)",
              symlog=1e-3, label="cross-track [m]")
    if "along_track" in c:
        a1.plot(t, c["along_track"], color="C1", lw=0.8, label="along-track [m]")
        a1.legend(loc="best", fontsize=8)
    time_axis(a2, t, c["x0"], "x0 = psi - psi* [rad]", title="heading error", symlog=1e-4)
    a2.set_xlabel("t [s]")
    fig.tight_layout()
    save(fig, out_dir, "cross_track.png", written)


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Render the paper's Fig. 2-5 (fig2.png .. fig5.png) from a quadsmc "
                    "telemetry CSV. Prints 'figure: PATH' for each figure written.",
        epilog="exit status: 0 success; 2 usage error or unusable CSV (missing, empty, "
               "unparsable, lacking a needed column); 1 figure could not be written. "
               "Needed columns: " + ",".join(REQUIRED) + "; optional: " + ",".join(OPTIONAL)
               + " (swap times are drawn as dashed vertical lines).")
    ap.add_argument("telemetry_csv", metavar="TELEMETRY_CSV", help="telemetry CSV with a header row")
    ap.add_argument("out_dir", metavar="OUT_DIR", help="directory for fig2.png .. fig5.png "
                    "(created if missing)")
    args = ap.parse_args(argv)

    try:
        cols = load_telemetry(args.telemetry_csv)
    except CsvError as e:
        fail(args.telemetry_csv, str(e))

    try:
        os.makedirs(args.out_dir, exist_ok=True)
    except OSError as e:
        fail(args.out_dir, "cannot create output directory: %s" % (e.strerror or e), code=1)

    plt.rcParams.update({"axes.titlesize": 10, "axes.labelsize": 9,
                         "xtick.labelsize": 8, "ytick.labelsize": 8,
                         "path.simplify": True, "agg.path.chunksize": 20000})
    events = swap_events(cols)
    written = []
    with warnings.catch_warnings():
        # all-NaN or constant series make matplotlib warn about limits; the plots say so instead
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        for make in (fig2, fig3, fig4, fig5, fig_path, fig_cross_track):
            make(cols, events, args.out_dir, written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
