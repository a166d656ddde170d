#!/usr/bin/python3
"""respgatectl export (docs/export.md): the CSV's columns, units and rows, and the VXP file read
back with a parser of Varian RPM's layout, against the session as python/respgate reads it.
RESPGATE_BINARY_DIR: the build; RESPGATE_PY_SESSIONS: make_sessions.sh's directory."""
import csv
import glob
import math
import os
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))

import session_writer as w  # noqa: E402
from respgate import session  # noqa: E402

BUILD = os.environ.get("RESPGATE_BINARY_DIR", "")
SESSIONS = os.environ.get("RESPGATE_PY_SESSIONS", "")
RESPGATECTL = os.path.join(BUILD, "daemon", "respgatectl", "respgatectl")

CSV_COLUMNS = ["seq", "t_ns", "time_s", "has_frame", "beam_enable", "hold_reasons", "hold", "gate_mode",
               "gating_region", "gating_quantity", "gating_unit", "gating_signal", "baseline", "window_lower",
               "window_upper", "phase", "phase_lower", "phase_upper", "breathing_rate_bpm", "breath_hold_state",
               "hold_time_s", "hold_time_left_s", "breath_holds"]
VXP_HEADER_KEYS = ["CRC", "Version", "Data_layout", "Patient_ID", "Date", "Total_study_time", "Samples_per_second",
                   "Scale_factor"]


def export(session_path, out, fmt, *extra):
    return subprocess.run([RESPGATECTL, "export", session_path, "-o", out, "--format", fmt, *extra],
                          capture_output=True, text=True)


def read_vxp(path):
    """(header {key: text} in file order, rows of (amplitude, phase, timestamp, validflag, ttlin,
    mark, ttlout)) of a VXP 1.6 file; raises ValueError on anything else."""
    with open(path, newline="") as f:
        lines = f.read().split("\n")
    if lines[0] != "[Header]":
        raise ValueError("no [Header]")
    header, i = {}, 1
    while lines[i] != "[Data]":
        key, sep, value = lines[i].partition("=")
        if not sep:
            raise ValueError(f"header line {lines[i]!r}")
        header[key] = value
        i += 1
    rows = []
    for line in lines[i + 1:]:
        if not line:
            continue
        a, p, t, valid, ttlin, mark, ttlout = line.split(",")
        if mark not in ("", "Z", "P"):
            raise ValueError(f"mark {mark!r}")
        rows.append((float(a), float(p), int(t), int(valid), int(ttlin), mark, int(ttlout)))
    return header, rows


@unittest.skipUnless(os.path.exists(RESPGATECTL), "respgatectl not built")
class Export(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def out(self, name):
        return os.path.join(self.dir.name, name)

    def recorded(self, mode="amplitude"):
        if not SESSIONS:
            self.skipTest("no recorded sessions (make_sessions.sh)")
        return sorted(glob.glob(os.path.join(SESSIONS, mode, "*.rgrec")))[0]

    def test_csv_has_the_documented_columns_one_row_per_decision(self):
        path = self.recorded()
        s = session.open(path)
        decisions = list(s.decisions())
        r = export(path, self.out("s.csv"), "csv")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.out("s.csv"), newline="") as f:
            rows = list(csv.reader(f))
        regions = [reg["name"] for reg in next(d for d in decisions if d.get("regions"))["regions"]]
        self.assertEqual(rows[0], CSV_COLUMNS + [f"{n}.{q}" for n in regions for q in ("displacement_mm", "volume_ml")])
        self.assertEqual(len(rows) - 1, len(decisions))
        col = {name: i for i, name in enumerate(rows[0])}
        times = []
        for row, d in zip(rows[1:], decisions):
            self.assertEqual(int(row[col["seq"]]), d["seq"])
            self.assertEqual(row[col["beam_enable"]], "1" if d["beam_enable"] else "0")
            self.assertEqual(int(row[col["hold_reasons"]]), d["hold_reasons"])
            if d["gating_signal"] is not None:
                self.assertEqual(float(row[col["gating_signal"]]), d["gating_signal"])  # shortest exact form
            if d["gating_quantity"] == "displacement_mm":
                self.assertEqual(row[col["gating_unit"]], "mm")
            self.assertEqual(row[col["gate_mode"]], "amplitude")
            if d["has_frame"]:
                times.append(float(row[col["time_s"]]))
            else:
                self.assertEqual(row[col["time_s"]], "")
        self.assertEqual(times[0], 0.0)
        self.assertTrue(all(b > a for a, b in zip(times, times[1:])), "time_s does not increase")
        self.assertAlmostEqual(times[1] - times[0], 1.0 / s.header["frame_rate_hz"], places=6)

    def phase_rows(self, path):
        self.assertEqual(export(path, self.out("p.csv"), "csv").returncode, 0)
        with open(self.out("p.csv"), newline="") as f:
            return list(csv.DictReader(f))

    def test_csv_of_a_recorded_phase_session_says_so(self):
        path = self.recorded("phase")
        self.assertIn("config_toml", session.open(path).header, "respgated records its configuration")
        rows = self.phase_rows(path)
        self.assertEqual({r["gate_mode"] for r in rows}, {"phase"})
        self.assertEqual({(r["phase_lower"], r["phase_upper"]) for r in rows}, {("0.4", "0.7")})

    def test_the_gate_comes_from_config_toml_then_from_commands(self):
        path = self.out("p.rgrec")
        config = '[gate]\nmode = "phase"\nphase_lower = 0.5\nphase_upper = 0.9\n'
        w.breathing_session(path, frames=10, extra_header={"config_toml": config})
        with open(path, "rb") as f:
            data = f.read()
        sixth = [r.offset for r in session.open(path).records()][1 + 3 * 5]
        command = {"kind": "command", "accepted": True,
                   "state": {"mode": "amplitude", "phase_lower": 0.2, "phase_upper": 0.3}}
        with open(path, "wb") as f:
            f.write(data[:sixth] + w.json_record(w.EVENT, 0, command) + data[sixth:])
        rows = self.phase_rows(path)
        self.assertEqual([(r["gate_mode"], r["phase_lower"], r["phase_upper"]) for r in rows],
                         [("phase", "0.5", "0.9")] * 5 + [("amplitude", "0.2", "0.3")] * 5)

    def test_a_record_that_names_its_gate_mode_is_exported_in_it(self):
        path = self.out("m.rgrec")
        w.breathing_session(path, frames=4, extra_header={"config_toml": '[gate]\nmode = "phase"\n'},
                            extra_decision={"gate_mode": "breath_hold"})
        rows = self.phase_rows(path)
        self.assertEqual([r["gate_mode"] for r in rows], ["breath_hold"] * 4)

    def test_a_refused_config_toml_is_said_and_the_defaults_assumed(self):
        path = self.out("r.rgrec")
        w.breathing_session(path, frames=3, extra_header={"config_toml": '[gate]\nphase_upper = 0.9\n'})
        r = export(path, self.out("r.csv"), "csv")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("config_toml is refused", r.stderr)
        self.assertIn("phase_max_width", r.stderr)

    def test_vxp_reads_back_as_rpm_writes_it(self):
        path = self.recorded()
        s = session.open(path)
        frames = [d for d in s.decisions() if d["has_frame"]]
        r = export(path, self.out("s.vxp"), "vxp", "--patient-id", "QA-PHANTOM")
        self.assertEqual(r.returncode, 0, r.stderr)
        header, rows = read_vxp(self.out("s.vxp"))
        self.assertEqual(list(header), VXP_HEADER_KEYS)
        self.assertEqual(header["Version"], "1.6")
        self.assertEqual(header["Data_layout"], "amplitude,phase,timestamp,validflag,ttlin,mark,ttlout")
        self.assertEqual(header["Patient_ID"], "QA-PHANTOM")
        y, m, d = s.header["created_utc"][:10].split("-")
        self.assertEqual(header["Date"], f"{m}-{d}-{y}")
        self.assertEqual(float(header["Samples_per_second"]), s.header["frame_rate_hz"])
        self.assertEqual(float(header["Scale_factor"]), 10.0)
        self.assertAlmostEqual(float(header["Total_study_time"]), (frames[-1]["t_ns"] - frames[0]["t_ns"]) * 1e-9,
                               places=3)
        self.assertEqual(len(rows), len(frames))
        for (amp_cm, phase_rad, t_ms, valid, ttlin, _mark, ttlout), dec in zip(rows, frames):
            self.assertEqual(t_ms, round((dec["t_ns"] - frames[0]["t_ns"]) / 1e6))
            self.assertEqual(ttlout, 1 if dec["beam_enable"] else 0)
            self.assertEqual(ttlin, 0)
            self.assertIn(valid, (0, -1, -2))
            if valid == 0:
                self.assertAlmostEqual(amp_cm * 10.0, dec["gating_signal"], delta=6e-4)
                self.assertAlmostEqual(phase_rad, 2 * math.pi * dec["phase"], delta=6e-5)
                self.assertTrue(0.0 <= phase_rad < 2 * math.pi + 1e-4)
        self.assertTrue(any(row[6] == 1 for row in rows), "the beam never enabled in the fixture")
        marks = [row[5] for row in rows if row[5]]
        self.assertGreater(len(marks), 10)  # 40 s of breathing at about 15/min: ten cycles
        self.assertTrue(all(a != b for a, b in zip(marks, marks[1:])), f"Z and P do not alternate: {marks}")
        for row in rows:
            if row[5] == "Z":
                self.assertTrue(row[1] < 0.4 or row[1] > 2 * math.pi - 0.4, row)
            if row[5] == "P":
                self.assertLess(abs(row[1] - math.pi), 0.4, row)

    def test_a_session_without_decisions_is_refused(self):
        if not SESSIONS:
            self.skipTest("no recorded sessions (make_sessions.sh)")
        r = export(os.path.join(SESSIONS, "sim.rgrec"), self.out("x.csv"), "csv")
        self.assertEqual(r.returncode, 2)
        self.assertIn("no SIGNALS records", r.stderr)
        self.assertFalse(os.path.exists(self.out("x.csv")))

    def test_vxp_refuses_a_volume_surrogate(self):
        path = self.out("v.rgrec")
        w.breathing_session(path, frames=10, quantity="volume_ml")
        r = export(path, self.out("v.vxp"), "vxp")
        self.assertEqual(r.returncode, 2)
        self.assertIn("volume_ml", r.stderr)
        self.assertFalse(os.path.exists(self.out("v.vxp")))
        self.assertEqual(export(path, self.out("v.csv"), "csv").returncode, 0)
        with open(self.out("v.csv"), newline="") as f:
            self.assertEqual({r["gating_unit"] for r in csv.DictReader(f)}, {"ml"})

    def test_damage_is_reported_with_its_offset_and_left_out(self):
        path = self.out("d.rgrec")
        w.breathing_session(path, frames=10)
        with open(path, "rb") as f:
            data = bytearray(f.read())
        offsets = [r.offset for r in session.open(path).records() if r.type == w.SIGNALS]
        data[offsets[3] + 30] ^= 0xFF
        with open(path, "wb") as f:
            f.write(data)
        r = export(path, self.out("d.csv"), "csv")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stderr, rf"byte {offsets[3]}: record CRC mismatch")
        with open(self.out("d.csv"), newline="") as f:
            self.assertEqual(len(list(csv.reader(f))) - 1, 9)

    def test_bad_arguments_name_the_problem(self):
        path = self.out("b.rgrec")
        w.breathing_session(path, frames=3)
        r = export(path, self.out("b.x"), "xls")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("xls", r.stderr + r.stdout)
        r = export(path, os.path.join(self.dir.name, "missing", "b.csv"), "csv")
        self.assertEqual(r.returncode, 1)
        self.assertIn("cannot write", r.stderr)
        r = export(path, self.out("b.vxp"), "vxp", "--patient-id", "two\nlines")
        self.assertEqual(r.returncode, 2)
        self.assertTrue(re.search("one line", r.stderr), r.stderr)


if __name__ == "__main__":
    unittest.main()
