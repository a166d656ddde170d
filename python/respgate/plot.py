"""The figure of a session or a replay CSV, as a physicist shows it (needs matplotlib besides
numpy; Debian python3-matplotlib):

- one panel per region: its displacement (mm) and volume (ml, right axis), and the phantom's
  truth where the file has it, labelled for what it is: the rise at the region's crest
  (drivers/sim/sim_phantom.hpp), which is more than the region's mean rise the pipeline
  measures (the bump falls to 0 at the region's edges), by the least-squares gain the label
  gives;
- the gating signal in its unit with the amplitude window in force (where the gate gated on
  amplitude) and the beam-on time shaded;
- when the gate gated on phase at any time: the phase with the phase window and the beam-on
  time shaded;
- the hold reasons over time, one row per reason that occurs.

Beam on is BEAM_ON_COLOUR, which no hold reason uses (HOLD_COLOURS).
"""
import numpy as np

from .holds import HOLD_NAMES

BEAM_ON_COLOUR = "#2ca02c"
BEAM_ON_ALPHA = 0.25
# tab20 without its two greens (beam on), the olive pair replaced, then four of tab20b for the
# breath-hold bits: one colour per hold bit.
HOLD_COLOURS = ("#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#000000", "#e7ba52", "#d62728", "#ff9896",
                "#9467bd", "#c5b0d5", "#8c564b", "#c49c94", "#e377c2", "#f7b6d2", "#7f7f7f", "#c7c7c7",
                "#17becf", "#9edae5", "#393b79", "#843c39", "#7b4173", "#8c6d31")
WINDOW_COLOUR = "#9467bd"
TRUTH_COLOUR = "0.45"
TRUTH_LABEL = "phantom truth: rise at the region's crest (mm)"
PHASE_TRUTH_LABEL = "phantom truth: thorax phase"
PHASE_LABEL = "phase (cycle fraction,\n0 = end of inhale)"
UNITS = {"displacement_mm": "mm", "volume_ml": "ml"}
QUANTITY_NAMES = {"displacement_mm": "displacement", "volume_ml": "volume"}


def region_names(table):
    """The regions of a table, in its column order."""
    suffix = ".displacement_mm"
    return [k[:-len(suffix)] for k in table if k.endswith(suffix) and not k.startswith("truth.")]


def beam_on_spans(t_s, on):
    """(start, end) seconds of each run of beam-on frames; a run ends one frame later than its
    last frame, so a single frame shows."""
    on = np.asarray(on, dtype=bool)
    if len(t_s) == 0:
        return []
    step = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 0.05
    edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
    return [(t_s[a], t_s[b - 1] + step) for a, b in zip(edges[::2], edges[1::2])]


def _text_column(table, key, rows):
    values = table.get(key)
    if values is None:
        return np.full(rows, "", dtype=object)
    return np.array(["" if v is None or (isinstance(v, float) and np.isnan(v)) else str(v) for v in values],
                    dtype=object)


def gating_label(table, rows):
    """"gating signal: <region> <quantity> (<unit>)" from the table's surrogate columns."""
    quantities = [q for q in dict.fromkeys(_text_column(table, "gating_quantity", rows)) if q]
    regions = [r for r in dict.fromkeys(_text_column(table, "gating_region", rows)) if r]
    if not quantities:
        return "gating signal\n(surrogate's unit)"
    units = " / ".join(UNITS.get(q, q) for q in quantities)
    what = " / ".join(QUANTITY_NAMES.get(q, q) for q in quantities)
    return f"gating signal: {'/'.join(regions) + ' ' if regions else ''}{what}\n({units}, above baseline)"


def _shade_beam_on(ax, spans, label):
    for i, (start, end) in enumerate(spans):
        ax.axvspan(start, end, color=BEAM_ON_COLOUR, alpha=BEAM_ON_ALPHA, lw=0, label=label if i == 0 else None)


def _masked(values, keep):
    out = np.asarray(values, dtype=float).copy()
    out[~keep] = np.nan
    return out


def crest_gain(measured, crest):
    """The least-squares gain of the crest's rise on the region's measured rise; None with
    fewer than 10 finite pairs or no variation."""
    measured, crest = np.asarray(measured, dtype=float), np.asarray(crest, dtype=float)
    ok = np.isfinite(measured) & np.isfinite(crest)
    if np.count_nonzero(ok) < 10 or np.ptp(measured[ok]) == 0:
        return None
    return float(np.polyfit(measured[ok], crest[ok], 1)[0])


def truth_label(measured, crest):
    gain = crest_gain(measured, crest)
    return TRUTH_LABEL if gain is None else f"{TRUTH_LABEL}: {gain:.1f} x the region's mean rise here"


def _region_panel(ax, t_s, table, name):
    ax.plot(t_s, table[f"{name}.displacement_mm"], color="tab:blue", lw=0.8, label=f"{name} displacement")
    ax.set_ylabel(f"{name}\ndisplacement (mm)", color="tab:blue")
    truth = table.get(f"truth.{name}.displacement_mm")
    if truth is not None and np.any(np.isfinite(truth)):
        label = truth_label(table[f"{name}.displacement_mm"], truth)
        ax.plot(t_s, truth, color=TRUTH_COLOUR, lw=0.7, ls="--", label=label)
    ax.legend(loc="upper right", fontsize=7)
    if f"{name}.volume_ml" in table:
        vol = ax.twinx()
        vol.plot(t_s, table[f"{name}.volume_ml"], color="tab:orange", lw=0.6, label=f"{name} volume")
        vol.set_ylabel("volume (ml)", color="tab:orange")


def _amplitude_panel(ax, t_s, table, amplitude_mode, spans):
    ax.plot(t_s, table["gating_signal"], color="k", lw=0.8, label="gating signal")
    if "window_lower" in table and np.any(amplitude_mode):
        ax.plot(t_s, _masked(table["window_lower"], amplitude_mode), color=WINDOW_COLOUR, lw=1.0, ls="--",
                label="amplitude window")
        ax.plot(t_s, _masked(table["window_upper"], amplitude_mode), color=WINDOW_COLOUR, lw=1.0, ls="--")
    _shade_beam_on(ax, spans, "beam on")
    ax.set_ylabel(gating_label(table, len(t_s)))
    ax.legend(loc="upper right", fontsize=7)


def _phase_panel(ax, t_s, table, phase_mode, spans):
    phase = np.asarray(table["phase"], dtype=float).copy()
    wraps = np.flatnonzero(np.diff(phase) < -0.5) + 1  # do not draw the jump from 1 back to 0
    ax.plot(np.insert(t_s, wraps, np.nan), np.insert(phase, wraps, np.nan), color="k", lw=0.8, label="phase")
    truth = table.get("truth.phase")
    if truth is not None and np.any(np.isfinite(truth)):
        truth = np.asarray(truth, dtype=float)
        twraps = np.flatnonzero(np.diff(truth) < -0.5) + 1
        ax.plot(np.insert(t_s, twraps, np.nan), np.insert(truth, twraps, np.nan), color=TRUTH_COLOUR, lw=0.7,
                ls="--", label=PHASE_TRUTH_LABEL)
    ax.plot(t_s, _masked(table["phase_lower"], phase_mode), color=WINDOW_COLOUR, lw=1.0, ls="--",
            label="phase window (lower > upper: across end of inhale)")
    ax.plot(t_s, _masked(table["phase_upper"], phase_mode), color=WINDOW_COLOUR, lw=1.0, ls="--")
    _shade_beam_on(ax, spans, "beam on")
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel(PHASE_LABEL)
    ax.legend(loc="upper right", fontsize=7)


def _hold_panel(ax, t_s, holds):
    present = [b for b in range(len(HOLD_NAMES)) if np.any(holds & (1 << b))]
    step = float(np.median(np.diff(t_s))) if len(t_s) > 1 else 0.05
    for row, bit in enumerate(present):
        spans = beam_on_spans(t_s, (holds & (1 << bit)) != 0)
        ax.broken_barh([(a, max(b - a, step)) for a, b in spans], (row - 0.4, 0.8), color=HOLD_COLOURS[bit],
                       label=HOLD_NAMES[bit])
    ax.set_yticks(range(len(present)))
    ax.set_yticklabels([HOLD_NAMES[b] for b in present], fontsize=7)
    ax.set_ylim(-0.6, max(len(present), 1) - 0.4)
    ax.set_ylabel("hold reasons")
    return present


def frame_rows(table, start_s=0.0, seconds=0.0):
    """The rows of decisions made on a frame within [start_s, start_s + seconds] of the first
    (seconds 0: to the end), and their times in seconds."""
    keep = np.asarray(table.get("has_frame", np.ones(len(table["t_ns"]), dtype=bool)), dtype=bool)
    t_ns = np.asarray(table["t_ns"], dtype=np.int64)
    t_s = (t_ns - (t_ns[keep][0] if np.any(keep) else 0)) * 1e-9
    keep &= t_s >= start_s
    if seconds > 0:
        keep &= t_s <= start_s + seconds
    return {k: np.asarray(v)[keep] for k, v in table.items()}, t_s[keep]


def build_figure(table, title="", start_s=0.0, seconds=0.0):
    """The matplotlib Figure of a table (Session.signal_columns() or read_replay_csv())."""
    import matplotlib.pyplot as plt

    table, t_s = frame_rows(table, start_s, seconds)
    if len(t_s) == 0:
        raise ValueError("no decisions on frames in the range shown")
    names = region_names(table)
    modes = _text_column(table, "mode", len(t_s))
    phase_mode = modes == "phase"
    has_phase_panel = bool(np.any(phase_mode)) and "phase_lower" in table
    holds = np.asarray(table["hold_reasons"], dtype=np.int64)
    present = [b for b in range(len(HOLD_NAMES)) if np.any(holds & (1 << b))]
    panels = len(names) + 1 + int(has_phase_panel) + 1
    ratios = [2] * (panels - 1) + [max(1.0, len(present) * 0.4)]
    fig, axes = plt.subplots(panels, 1, sharex=True, figsize=(12, 2.2 * panels + 1),
                             gridspec_kw={"height_ratios": ratios}, squeeze=False)
    axes = axes[:, 0]
    spans = beam_on_spans(t_s, np.asarray(table["beam_enable"], dtype=bool))
    for ax, name in zip(axes, names):
        _region_panel(ax, t_s, table, name)
    _amplitude_panel(axes[len(names)], t_s, table, ~phase_mode, spans)
    if has_phase_panel:
        _phase_panel(axes[len(names) + 1], t_s, table, phase_mode, spans)
    _hold_panel(axes[-1], t_s, holds)
    axes[-1].set_xlabel("time (s) from the first frame")
    on_share = 100.0 * float(np.mean(np.asarray(table["beam_enable"], dtype=bool)))
    fig.suptitle(f"{title}\nbeam on {on_share:.1f} % of {len(t_s)} frames", fontsize=9)
    fig.tight_layout()
    return fig


def load_table(paths):
    """(table, issues) of a replay CSV (a name ending .csv) or of session files (one, or the
    files of one session recorded into several: session.open_many), with their damage
    reports (Issue(offset, message, path))."""
    paths = [paths] if isinstance(paths, str) else list(paths)
    if len(paths) == 1 and paths[0].endswith(".csv"):
        from .replay_csv import read_replay_csv
        return read_replay_csv(paths[0]), []
    from . import session
    s = session.open(paths[0]) if len(paths) == 1 else session.open_many(paths)
    table = s.signal_columns()
    if not table:
        raise ValueError(f"{', '.join(paths)}: no SIGNALS records (was it recorded by respgated?)")
    return table, s.issues
