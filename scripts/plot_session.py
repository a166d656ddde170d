#!/usr/bin/python3
"""Plots a respgate session file (.rgrec) or a replay CSV (respgatectl replay --csv) to PNG.

    scripts/plot_session.py SESSION.rgrec|REPLAY.csv [-o OUT.png] [--start S] [--seconds S]

One panel per region (displacement and volume, on two axes), then the gating signal with its
window and the beam-on bands, then the hold reasons over time (one row per reason that
occurs). Needs only numpy and matplotlib (Debian: python3-numpy python3-matplotlib); reads
the session format itself (docs/recording-format.md), so it works without a build.
"""
import argparse
import json
import struct
import sys
import zlib

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MAGIC = b"RGREC1\r\n"
SYNC = 0x43455247
SIGNALS = 4
HOLD_NAMES = ["not_armed", "no_fresh_frame", "no_couch", "no_patient", "out_of_window", "learning", "low_quality",
              "camera_fault", "frame_gap", "watchdog", "shutting_down", "couch_moved", "irregular", "baseline_drift",
              "processing_overrun", "recording_failed", "duplicate_daemon", "requalifying"]


def read_session(path):
    """The SIGNALS records of a session file as columns (dict of name -> numpy array)."""
    data = open(path, "rb").read()
    if data[:8] != MAGIC:
        sys.exit(f"{path}: not a respgate session file (bad magic)")
    (header_len,) = struct.unpack_from("<I", data, 8)
    pos = 12 + header_len + 4
    rows, skipped = [], 0
    while pos + 24 <= len(data):
        sync, rtype, flags, plen, t_ns = struct.unpack_from("<IHHIq", data, pos)
        end = pos + 20 + plen + 4
        if sync != SYNC or end > len(data):
            pos, skipped = pos + 1, skipped + 1  # resynchronise on the next sync word
            continue
        (crc,) = struct.unpack_from("<I", data, end - 4)
        if zlib.crc32(data[pos + 4:end - 4]) != crc:
            pos, skipped = pos + 1, skipped + 1
            continue
        if rtype == SIGNALS:
            rows.append(json.loads(data[pos + 20:end - 4]))
        pos = end
    if skipped:
        print(f"{path}: skipped {skipped} bytes that were not whole records", file=sys.stderr)
    if not rows:
        sys.exit(f"{path}: no SIGNALS records (was it recorded by respgated?)")
    rows = [r for r in rows if r.get("has_frame", True)]
    cols = {"t_ns": np.array([r["t_ns"] for r in rows], dtype=np.int64)}
    num = lambda v: np.nan if v is None else float(v)  # noqa: E731 (JSON null is NaN)
    for key in ("gating_signal", "window_lower", "window_upper", "phase"):
        cols[key] = np.array([num(r.get(key)) for r in rows])
    cols["beam_enable"] = np.array([1 if r["beam_enable"] else 0 for r in rows])
    cols["hold_reasons"] = np.array([r["hold_reasons"] for r in rows], dtype=np.int64)
    names = [reg["name"] for reg in max((r["regions"] for r in rows), key=len)]
    for i, name in enumerate(names):
        for q in ("displacement_mm", "volume_ml"):
            cols[f"{name}.{q}"] = np.array([num(r["regions"][i][q]) if i < len(r["regions"]) else np.nan for r in rows])
    return cols, names


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    raw = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=str)
    raw = raw.reshape(-1, len(header))
    cols = {}
    for i, name in enumerate(header):
        if name == "breathing_type":
            continue
        cols[name] = np.array([float(v) if v not in ("", "nan") else np.nan for v in raw[:, i]])
    cols["t_ns"] = cols["t_ns"].astype(np.int64)
    cols["hold_reasons"] = cols["hold_reasons"].astype(np.int64)
    names = [c[: -len(".displacement_mm")] for c in header if c.endswith(".displacement_mm") and not c.startswith("truth.")]
    return cols, names


def bands(t, on):
    """(start, end) times of the runs where on is true."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], on, [0]))))
    return [(t[a], t[min(b, len(t)) - 1]) for a, b in zip(edges[::2], edges[1::2])]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("input", help="session file (.rgrec) or replay CSV")
    p.add_argument("-o", "--output", help="PNG to write (default: the input's name with .png)")
    p.add_argument("--start", type=float, default=0.0, help="seconds from the first frame")
    p.add_argument("--seconds", type=float, default=0.0, help="length shown (0: all)")
    a = p.parse_args()
    cols, names = read_csv(a.input) if a.input.endswith(".csv") else read_session(a.input)
    t = (cols["t_ns"] - cols["t_ns"][0]) * 1e-9
    keep = t >= a.start
    if a.seconds > 0:
        keep &= t <= a.start + a.seconds
    t = t[keep]
    cols = {k: v[keep] for k, v in cols.items()}
    on = cols["beam_enable"] > 0.5
    present = [b for b in range(len(HOLD_NAMES)) if np.any(cols["hold_reasons"] & (1 << b))]

    fig, axes = plt.subplots(len(names) + 2, 1, sharex=True, figsize=(12, 2.2 * (len(names) + 2) + 1),
                             gridspec_kw={"height_ratios": [2] * (len(names) + 1) + [max(1, len(present)) * 0.4]})
    for ax, name in zip(axes, names):
        ax.plot(t, cols[f"{name}.displacement_mm"], color="tab:blue", lw=0.8)
        ax.set_ylabel(f"{name}\ndisplacement (mm)", color="tab:blue")
        if f"truth.{name}.displacement_mm" in cols:
            ax.plot(t, cols[f"truth.{name}.displacement_mm"], color="0.6", lw=0.6, ls="--", label="truth")
            ax.legend(loc="upper right", fontsize=7)
        vol = ax.twinx()
        vol.plot(t, cols[f"{name}.volume_ml"], color="tab:orange", lw=0.6)
        vol.set_ylabel("volume (ml)", color="tab:orange")
    g = axes[len(names)]
    g.plot(t, cols["gating_signal"], color="k", lw=0.8, label="gating signal")
    if "window_lower" in cols:
        g.plot(t, cols["window_lower"], color="tab:green", lw=0.6, ls=":", label="window")
        g.plot(t, cols["window_upper"], color="tab:green", lw=0.6, ls=":")
    for start, end in bands(t, on):
        g.axvspan(start, end, color="tab:green", alpha=0.2, lw=0)
    g.set_ylabel("gating signal\n(beam on: green)")
    g.legend(loc="upper right", fontsize=7)
    h = axes[-1]
    for row, b in enumerate(present):
        for start, end in bands(t, (cols["hold_reasons"] & (1 << b)) != 0):
            h.broken_barh([(start, max(end - start, 0.05))], (row - 0.4, 0.8), color=f"C{row % 10}")
    h.set_yticks(range(len(present)))
    h.set_yticklabels([HOLD_NAMES[b] for b in present], fontsize=7)
    h.set_ylim(-0.6, max(len(present), 1) - 0.4)
    h.set_xlabel("time (s)")
    fig.suptitle(a.input, fontsize=9)
    fig.tight_layout()
    out = a.output or a.input.rsplit(".", 1)[0] + ".png"
    fig.savefig(out, dpi=100)
    print(f"wrote {out}: {len(t)} frames, {t[-1] - t[0] if len(t) else 0:.1f} s, beam on {100 * on.mean():.1f}%")


if __name__ == "__main__":
    main()
