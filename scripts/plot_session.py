#!/usr/bin/python3
"""Plots a respgate session file (.rgrec) or a replay CSV (respgatectl replay --csv) to PNG.

    scripts/plot_session.py SESSION.rgrec [MORE.rgrec ...]|REPLAY.csv [-o OUT.png] [--start S] [--seconds S]

Several session files are the files of one session recorded into several, joined in their
file_index order.

The figure is python/respgate/plot.py's: one panel per region (displacement in mm, volume in
ml, the phantom's truth where recorded), the gating signal in its unit with the amplitude
window and the beam-on time, the phase with the phase window when the gate gated on phase,
and the hold reasons over time. Reads files with python/respgate (numpy), draws with
matplotlib (Debian: python3-numpy python3-matplotlib); needs no build.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")  # no display needed

from respgate import plot  # noqa: E402
from respgate.records import SessionError  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("input", nargs="+", help="session file(s) (.rgrec) or a replay CSV")
    p.add_argument("-o", "--output", help="PNG to write (default: the input's name with .png)")
    p.add_argument("--start", type=float, default=0.0, help="seconds from the first frame")
    p.add_argument("--seconds", type=float, default=0.0, help="length shown (0: all)")
    a = p.parse_args()
    try:
        table, issues = plot.load_table(a.input)
        for issue in issues:
            print(f"{issue.path}: byte {issue.offset}: {issue.message}", file=sys.stderr)
        fig = plot.build_figure(table, title=" + ".join(a.input), start_s=a.start, seconds=a.seconds)
    except (OSError, SessionError, ValueError) as e:
        sys.exit(f"plot_session.py: {e}")
    out = a.output or a.input[0].rsplit(".", 1)[0] + ".png"
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
