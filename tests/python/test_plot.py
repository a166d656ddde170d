#!/usr/bin/python3
"""python/respgate/plot.py (scripts/plot_session.py's figure) from a session and from a replay
CSV: units on the axes, beam on in a colour no hold reason uses, the windows in force, phase
gating drawn as phase with its window, the truth labelled for what it is. Asserted through
matplotlib's objects. RESPGATE_PY_SESSIONS: make_sessions.sh's directory."""
import glob
import os
import subprocess
import sys
import tempfile
import unittest

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))

import session_writer as w  # noqa: E402
from respgate import plot, session  # noqa: E402
from respgate.holds import HOLD_NAMES, hold_names  # noqa: E402
from respgate.replay_csv import read_replay_csv  # noqa: E402

SESSIONS = os.environ.get("RESPGATE_PY_SESSIONS", "")


def same_colour(a, b):
    return np.allclose(mcolors.to_rgb(a), mcolors.to_rgb(b))


def lines_labelled(ax, label):
    return [line for line in ax.get_lines() if line.get_label() == label]


def beam_on_patches(fig):
    return [p for ax in fig.axes for p in ax.patches if same_colour(p.get_facecolor(), plot.BEAM_ON_COLOUR)]


def axis_with_ylabel(fig, text):
    found = [ax for ax in fig.axes if text in ax.get_ylabel()]
    return found[0] if found else None


class Colours(unittest.TestCase):
    def test_no_hold_reason_is_drawn_in_the_beam_on_colour(self):
        self.assertEqual(len(plot.HOLD_COLOURS), len(HOLD_NAMES))
        self.assertEqual(len(set(plot.HOLD_COLOURS)), len(HOLD_NAMES))
        for colour in plot.HOLD_COLOURS:
            self.assertFalse(same_colour(colour, plot.BEAM_ON_COLOUR), colour)


class FigureChecks:
    """Checks shared by the session and the CSV figures."""

    def check_units(self, fig):
        labels = [ax.get_ylabel() for ax in fig.axes]
        self.assertTrue(any("displacement (mm)" in t for t in labels), labels)
        self.assertTrue(any(t == "volume (ml)" for t in labels), labels)
        gating = axis_with_ylabel(fig, "gating signal")
        self.assertIsNotNone(gating)
        self.assertIn("(mm", gating.get_ylabel())
        self.assertIn("time (s)", fig.axes[-1].get_xlabel() if fig.axes[-1].get_xlabel() else
                      [ax for ax in fig.axes if ax.get_xlabel()][0].get_xlabel())

    def check_beam_on(self, fig, table):
        table, _ = plot.frame_rows(table)  # the figure draws the decisions made on frames
        on = np.asarray(table["beam_enable"], dtype=bool)
        runs = int(np.sum(np.diff(np.concatenate(([0], on.astype(int), [0]))) == 1))
        self.assertGreater(runs, 0, "the fixture's session never enabled the beam")
        panels = 2 if axis_with_ylabel(fig, "phase (cycle") else 1
        self.assertEqual(len(beam_on_patches(fig)), runs * panels)
        holds = fig.axes[-1] if fig.axes[-1].get_ylabel() == "hold reasons" else axis_with_ylabel(fig, "hold reasons")
        self.assertTrue(holds.collections, "no hold reason drawn")
        for bars in holds.collections:
            for colour in bars.get_facecolor():
                self.assertFalse(same_colour(colour[:3], plot.BEAM_ON_COLOUR))
        present = {HOLD_NAMES[b] for b in range(len(HOLD_NAMES)) if np.any(np.asarray(table["hold_reasons"]) >> b & 1)}
        self.assertEqual({t.get_text() for t in holds.get_yticklabels()}, present)


@unittest.skipUnless(SESSIONS, "no recorded sessions (make_sessions.sh)")
class SessionFigure(unittest.TestCase, FigureChecks):
    def table(self, mode):
        path = sorted(glob.glob(os.path.join(SESSIONS, mode, "*.rgrec")))[0]
        return session.open(path).signal_columns()

    def test_amplitude_gating(self):
        table = self.table("amplitude")
        fig = plot.build_figure(table, title="amplitude")
        self.check_units(fig)
        self.check_beam_on(fig, table)
        frames, _ = plot.frame_rows(table)
        gating = axis_with_ylabel(fig, "gating signal")
        (lower, upper) = lines_labelled(gating, "amplitude window") + [
            line for line in gating.get_lines() if line.get_label().startswith("_") and
            same_colour(line.get_color(), plot.WINDOW_COLOUR)]
        np.testing.assert_allclose(lower.get_ydata(), frames["window_lower"])
        np.testing.assert_allclose(upper.get_ydata(), frames["window_upper"])
        self.assertIsNone(axis_with_ylabel(fig, "phase (cycle"), "amplitude gating drew a phase panel")

    def test_truth_is_labelled_as_the_crest_with_its_gain(self):
        table = self.table("amplitude")
        fig = plot.build_figure(table)
        frames, _ = plot.frame_rows(table)
        for region in ("thorax", "abdomen"):
            ax = axis_with_ylabel(fig, f"{region}\ndisplacement (mm)")
            (truth,) = [line for line in ax.get_lines() if line.get_label().startswith(plot.TRUTH_LABEL)]
            measured, crest = frames[f"{region}.displacement_mm"], frames[f"truth.{region}.displacement_mm"]
            ok = np.isfinite(measured) & np.isfinite(crest)
            gain = np.polyfit(measured[ok], crest[ok], 1)[0]
            # The crest rises more than the region's mean: the phantom's bump falls to 0 at its edges.
            self.assertGreater(gain, 1.2, region)
            self.assertIn(f"{gain:.1f} x the region's mean rise", truth.get_label())
            np.testing.assert_array_equal(truth.get_ydata(), crest)

    def test_phase_gating_is_drawn_as_phase_with_its_window(self):
        path = sorted(glob.glob(os.path.join(SESSIONS, "phase", "*.rgrec")))[0]
        self.assertIn("config_toml", session.open(path).header, "respgated records its configuration")
        table = self.table("phase")
        fig = plot.build_figure(table, title="phase")
        self.check_units(fig)
        self.check_beam_on(fig, table)
        phase = axis_with_ylabel(fig, "phase (cycle")
        self.assertIsNotNone(phase)
        windows = [line for line in phase.get_lines() if same_colour(line.get_color(), plot.WINDOW_COLOUR)]
        self.assertEqual(len(windows), 2)
        np.testing.assert_allclose(np.nanmax(windows[0].get_ydata()), 0.4)  # make_sessions.sh's window
        np.testing.assert_allclose(np.nanmax(windows[1].get_ydata()), 0.7)
        gating = axis_with_ylabel(fig, "gating signal")
        self.assertEqual(lines_labelled(gating, "amplitude window"), [], "phase gating drew an amplitude window")

    def test_the_script_writes_a_png(self):
        path = sorted(glob.glob(os.path.join(SESSIONS, "amplitude", "*.rgrec")))[0]
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "s.png")
            subprocess.run([sys.executable, os.path.join(HERE, "..", "..", "scripts", "plot_session.py"), path, "-o",
                            out, "--seconds", "10"], check=True, capture_output=True)
            with open(out, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")


@unittest.skipUnless(SESSIONS, "no recorded sessions (make_sessions.sh)")
class CsvFigure(unittest.TestCase, FigureChecks):
    def test_amplitude_csv(self):
        table = read_replay_csv(os.path.join(SESSIONS, "amplitude.csv"))
        self.assertEqual(set(table["gating_quantity"]), {"displacement_mm"})
        fig = plot.build_figure(table, title="csv")
        self.check_units(fig)
        self.check_beam_on(fig, table)
        gating = axis_with_ylabel(fig, "gating signal")
        (lower,) = lines_labelled(gating, "amplitude window")
        np.testing.assert_allclose(lower.get_ydata(), table["window_lower"])
        abdomen = axis_with_ylabel(fig, "abdomen\ndisplacement")
        self.assertEqual(len([x for x in abdomen.get_lines() if x.get_label().startswith(plot.TRUTH_LABEL)]), 1)


class BreathHoldCsv(unittest.TestCase):
    def test_breath_hold_columns_are_read_with_their_types_and_drawn(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "b.csv")
            with open(path, "w") as f:
                f.write("seq,t_ns,abdomen.displacement_mm,abdomen.volume_ml,gating_signal,phase,breathing_type,"
                        "beam_enable,hold_reasons,window_lower,window_upper,gating_region,gating_quantity,gate_mode,"
                        "phase_lower,phase_upper,breath_hold_state,hold_time_s,hold_time_left_s,breath_holds\n")
                for k in range(80):
                    level = 10.0 if k >= 20 else 0.0
                    state = "in_window" if k >= 60 else ("settling" if k >= 20 else "free_breathing")
                    holds = 1 if k >= 60 else 0
                    reasons = 0 if k >= 60 else (0x80000 if k >= 20 else 0x10)
                    hold_s = (k - 20) * 0.05 if k >= 20 else 0.0
                    f.write(f"{k},{k * 50_000_000},{level},{level},{level},nan,unknown,{int(reasons == 0)},{reasons},"
                            f"8,12,abdomen,displacement_mm,breath_hold,0.35,0.65,{state},{hold_s},"
                            f"{max(0.0, 25.0 - hold_s) if k >= 20 else 0.0},{holds}\n")
            table = read_replay_csv(path)
        self.assertEqual(list(table["breath_hold_state"][[0, 30, 70]]), ["free_breathing", "settling", "in_window"])
        self.assertEqual(table["breath_holds"].dtype, np.int64)
        self.assertEqual(set(table["mode"]), {"breath_hold"})
        self.assertAlmostEqual(float(table["hold_time_left_s"][40]), 24.0)
        self.assertIn("settling", hold_names(0x80000))
        plot.build_figure(table)  # draws, the breath-hold hold bits included


class SyntheticFigure(unittest.TestCase):
    """Files made here, for what the recorded fixture cannot show: a CSV in phase mode, a
    window across the end of inhale."""

    def test_phase_csv_with_a_window_across_end_of_inhale(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.csv")
            with open(path, "w") as f:
                f.write("seq,t_ns,abdomen.displacement_mm,abdomen.volume_ml,gating_signal,phase,breathing_type,"
                        "beam_enable,hold_reasons,window_lower,window_upper,gating_region,gating_quantity,gate_mode,"
                        "phase_lower,phase_upper\n")
                for k in range(80):
                    p = (k % 40) / 40
                    on = p >= 0.8 or p <= 0.2
                    f.write(f"{k},{k * 50_000_000},{p},{p},{p},{p},chest,{int(on)},{0 if on else 16},-1,2.5,"
                            f"abdomen,displacement_mm,phase,0.8,0.2\n")
            table = read_replay_csv(path)
        fig = plot.build_figure(table)
        phase = axis_with_ylabel(fig, "phase (cycle")
        self.assertIsNotNone(phase)
        self.assertEqual(phase.get_ylim(), (-0.05, 1.05))
        windows = [line for line in phase.get_lines() if same_colour(line.get_color(), plot.WINDOW_COLOUR)]
        self.assertEqual([np.nanmax(line.get_ydata()) for line in windows], [0.8, 0.2])
        # The phase line is broken where it wraps from 1 back to 0, not drawn across the panel.
        (trace,) = lines_labelled(phase, "phase")
        self.assertEqual(int(np.sum(np.isnan(trace.get_ydata()))), 1)
        self.assertEqual(len(beam_on_patches(fig)), 2 * 3)  # three runs, on both signal panels

    def test_phase_session_from_its_configuration(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.rgrec")
            config = '[gate]\nmode = "phase"\nphase_lower = 0.45\nphase_upper = 0.55\n'
            w.breathing_session(path, frames=80, extra_header={"config_toml": config})
            fig = plot.build_figure(session.open(path).signal_columns())
        phase = axis_with_ylabel(fig, "phase (cycle")
        windows = [line for line in phase.get_lines() if same_colour(line.get_color(), plot.WINDOW_COLOUR)]
        self.assertEqual([np.nanmax(line.get_ydata()) for line in windows], [0.45, 0.55])

    def test_volume_surrogate_is_labelled_in_ml(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "v.rgrec")
            w.breathing_session(path, frames=40, quantity="volume_ml")
            fig = plot.build_figure(session.open(path).signal_columns())
        self.assertIn("(ml", axis_with_ylabel(fig, "gating signal").get_ylabel())


if __name__ == "__main__":
    unittest.main()
