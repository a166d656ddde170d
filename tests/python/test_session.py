#!/usr/bin/python3
"""python/respgate/session.py: the header, streaming access, damage reports and
resynchronisation as docs/recording-format.md says, bounded memory on a large file, rotated
files. Run by CTest (label python) as /usr/bin/python3; RESPGATE_PY_SESSIONS, when set, is the
directory of sessions recorded by respgated (make_sessions.sh)."""
import glob
import json
import os
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "python"))
sys.path.insert(0, os.path.join(HERE, "..", "recording"))

import independent_writer  # noqa: E402 (the format's independent implementation, as a second opinion)
import session_writer as w  # noqa: E402
from respgate import session  # noqa: E402


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def offsets(s):
    """(good record offsets, issue offsets) of a pass over s."""
    good = [r.offset for r in s.records()]
    return good, [i.offset for i in s.issues]


class Temp(unittest.TestCase):
    def setUp(self):
        # In memory where there is one: the damage test writes a file per case.
        self.dir = tempfile.TemporaryDirectory(dir="/dev/shm" if os.access("/dev/shm", os.W_OK) else None)

    def tearDown(self):
        self.dir.cleanup()

    def path(self, name):
        return os.path.join(self.dir.name, name)


class IndependentFile(Temp):
    """The independent writer's test file: known records, a run of garbage, a cut-off record."""

    def setUp(self):
        super().setUp()
        self.file = self.path("independent.rgrec")
        out = subprocess.run([sys.executable, os.path.join(HERE, "..", "recording", "independent_writer.py"),
                              "write", self.file], check=True, capture_output=True, text=True)
        self.layout = json.loads(out.stdout)

    def test_records_and_issues_are_where_the_writer_put_them(self):
        s = session.open(self.file)
        good, issues = offsets(s)
        self.assertEqual(good, [r["offset"] for r in self.layout["records"]])
        self.assertEqual(issues, [self.layout["garbage_offset"], self.layout["truncated_offset"]])
        self.assertIn("garbage", s.issues[0].message)
        self.assertIn("cut off", s.issues[1].message)
        self.assertEqual([r.type for r in s.records()][-1], 42)  # an unknown type is returned, not an error

    def test_header_is_read_generically(self):
        s = session.open(self.file)
        self.assertEqual(s.header["future"], {"nested": [1, 2.5, None]})
        self.assertEqual(s.header["camera"]["fx"], independent_writer.HEADER["camera"]["fx"])
        self.assertEqual(s.truth_channels, ["thorax.displacement_mm", "abdomen.volume_ml", "phase"])

    def test_frames_carry_their_pixels_and_truth(self):
        frames = list(session.open(self.file).frames())
        self.assertEqual([f.seq for f in frames], [1000, 1001, 1002])
        n = independent_writer.W * independent_writer.H
        for k, f in enumerate(frames):
            self.assertEqual(f.depth.shape, (independent_writer.H, independent_writer.W))
            np.testing.assert_array_equal(f.depth.ravel(), independent_writer.depth_pattern(n, f.seq))
            np.testing.assert_array_equal(f.amplitude.ravel(), independent_writer.amplitude_pattern(n, f.seq))
            np.testing.assert_allclose(f.truth, np.array([0.1 + k, -0.0025 * (k + 1), k / 4], dtype=np.float32))
        self.assertEqual(frames[0].t_ns, independent_writer.T0)

    def test_every_damage_is_read_as_the_independent_reader_reads_it(self):
        data = read_bytes(self.file)
        (header_len,) = struct.unpack_from("<I", data, 8)
        first = 16 + header_len
        damaged = self.path("damaged.rgrec")
        cases = [("flip", i) for i in range(first, len(data))] + [("cut", n) for n in range(first, len(data))]
        for kind, at in cases:
            with self.subTest(kind=kind, at=at):
                copy = bytearray(data)
                if kind == "flip":
                    copy[at] ^= 0x40
                else:
                    del copy[at:]
                with open(damaged, "wb") as f:
                    f.write(copy)
                expected = independent_writer.read(damaged)
                good, issues = offsets(session.open(damaged))
                self.assertEqual(good, [r["offset"] for r in expected["records"]])
                self.assertEqual(issues, [i["offset"] for i in expected["issues"]])


class Header(Temp):
    def write(self, data):
        path = self.path("h.rgrec")
        with open(path, "wb") as f:
            f.write(data)
        return path

    def refused(self, data):
        with self.assertRaises(session.SessionError) as e:
            session.open(self.write(data))
        return str(e.exception)

    def test_refusals_name_the_problem(self):
        good = w.file_header(w.header())
        self.assertIn("bad magic", self.refused(b"XXXXXXXX" + good[8:]))
        self.assertIn("unsupported format version", self.refused(b"RGREC2\r\n" + good[8:]))
        self.assertIn("header CRC mismatch", self.refused(good[:-1] + bytes([good[-1] ^ 1])))
        self.assertIn("over the limit", self.refused(good[:8] + struct.pack("<I", 2 << 20) + good[12:]))
        self.assertIn("cut off inside the session header", self.refused(good[:20]))
        h = w.header()
        del h["camera"]["fx"]
        self.assertIn("camera.fx is missing", self.refused(w.file_header(h)))
        self.assertIn("format_version 2", self.refused(w.file_header(w.header(format_version=2))))
        h = w.header()
        del h["frame_rate_hz"]
        self.assertIn("frame_rate_hz is missing", self.refused(w.file_header(h)))
        self.assertIn("camera.width", self.refused(w.file_header(w.header(width=5000))))
        body = b'{"format_version": NaN}'
        self.assertIn("not valid JSON", self.refused(b"RGREC1\r\n" + struct.pack("<I", len(body)) + body +
                                                     struct.pack("<I", zlib.crc32(body))))

    def test_unknown_keys_are_kept(self):
        config = '[gate]\nmode = "phase"\nphase_upper = 0.9\n[daemon]\nrealtime = false\n'
        path = self.write(w.file_header(w.header(config_toml=config, software_version="respgated 9.9")))
        s = session.open(path)
        self.assertEqual(s.header["software_version"], "respgated 9.9")
        self.assertEqual(session.initial_gate(s.header), {"mode": "phase", "phase_lower": 0.35, "phase_upper": 0.9})
        self.assertEqual(session.initial_gate(w.header(config_toml="[gate\n"))["mode"], "amplitude")


class Decisions(Temp):
    def test_decisions_signals_and_truth(self):
        path = self.path("b.rgrec")
        written = w.breathing_session(path, frames=40)
        s = session.open(path)
        self.assertEqual(list(s.decisions()), written)
        kinds = [e["kind"] for e in s.events()]
        self.assertEqual(kinds, ["session_start", "session_end"])
        table = s.signal_columns()
        self.assertEqual(len(table["seq"]), 40)
        np.testing.assert_allclose(table["gating_signal"], [d["gating_signal"] for d in written])
        np.testing.assert_allclose(table["abdomen.volume_ml"], 10.0 * table["abdomen.displacement_mm"])
        np.testing.assert_allclose(table["truth.abdomen.displacement_mm"], 2.0 * table["gating_signal"], rtol=1e-6)
        self.assertEqual(table["beam_enable"].dtype, bool)
        self.assertEqual(set(table["mode"]), {"amplitude"})
        chunks = list(s.signals(chunk_rows=16))
        self.assertEqual([len(c["seq"]) for c in chunks], [16, 16, 8])
        frames = list(s.frames())
        self.assertEqual(len(frames), 40)
        self.assertTrue(np.isnan(frames[0].depth_mm()[0, 0]))
        self.assertEqual(frames[0].depth_mm()[0, 1], 1000.0)  # 4000 LSB of 0.25 mm

    def test_the_gate_follows_accepted_commands(self):
        path = self.path("c.rgrec")
        w.breathing_session(path, frames=10)
        data = read_bytes(path)
        records = list(session.open(path).records())
        fifth = records[1 + 3 * 5].offset  # session_start, then frame, truth, signals per frame
        command = {"kind": "command", "command": "set_phase_window", "accepted": True,
                   "state": {"mode": "phase", "phase_lower": 0.8, "phase_upper": 0.2}}
        refused = dict(command, accepted=False, state={"mode": "amplitude"})
        with open(path, "wb") as f:
            f.write(data[:fifth] + w.json_record(w.EVENT, 0, command) + w.json_record(w.EVENT, 0, refused) +
                    data[fifth:])
        table = session.open(path).signal_columns()
        self.assertEqual(list(table["mode"]), ["amplitude"] * 5 + ["phase"] * 5)
        self.assertEqual(list(table["phase_lower"]), [0.35] * 5 + [0.8] * 5)

    def test_bad_json_is_reported_and_skipped(self):
        path = self.path("j.rgrec")
        with open(path, "wb") as f:
            f.write(w.file_header(w.header()) + w.record(w.SIGNALS, 1, b"{not json") +
                    w.json_record(w.SIGNALS, 2, {"seq": 2}))
        seen = []
        s = session.open(path, on_issue=seen.append)
        self.assertEqual([d["seq"] for d in s.decisions()], [2])
        self.assertEqual(len(seen), 1)
        self.assertIn("not valid JSON", seen[0].message)

    def test_frames_of_another_size_are_skipped(self):
        path = self.path("size.rgrec")
        with open(path, "wb") as f:
            f.write(w.file_header(w.header()) + w.frame(1, 1, 4, 3) + w.frame(2, 2, 5, 3) + w.frame(3, 3, 4, 3))
        s = session.open(path)
        self.assertEqual([f.seq for f in s.frames()], [1, 3])
        self.assertIn("frame 2 is 5x3", s.issues[0].message)


class Rotated(Temp):
    def files(self, indices, session_id="room1_20261222T050000Z"):
        paths = []
        for i in indices:
            path = self.path(f"part{i}.rgrec")
            w.breathing_session(path, frames=20, first_seq=1 + 20 * i,
                                extra_header={"session_id": session_id, "file_index": i})
            paths.append(path)
        return paths

    def test_the_files_of_a_session_read_as_one_in_file_index_order(self):
        paths = self.files([0, 1, 2])
        many = session.open_many(reversed(paths))
        self.assertEqual([s.path for s in many.sessions], paths)
        self.assertEqual([d["seq"] for d in many.decisions()], list(range(1, 61)))
        self.assertEqual([f.seq for f in many.frames()], list(range(1, 61)))
        self.assertEqual(len(many.signal_columns()["seq"]), 60)
        self.assertEqual([e["kind"] for e in many.events()], ["session_start"] + ["session_end"] * 3)

    def test_the_gate_carries_over_to_the_next_file(self):
        first, second = self.files([0, 1])
        with open(first, "ab") as f:
            f.write(w.json_record(w.EVENT, 0, {"kind": "command", "accepted": True,
                                               "state": {"mode": "phase", "phase_lower": 0.1, "phase_upper": 0.3}}))
        table = session.open_many([first, second]).signal_columns()
        self.assertEqual(list(table["mode"]), ["amplitude"] * 20 + ["phase"] * 20)

    def test_a_missing_file_or_another_session_is_refused(self):
        paths = self.files([0, 2])
        with self.assertRaises(session.SessionError) as e:
            session.open_many(paths)
        self.assertIn("file_index 1", str(e.exception))
        other = self.files([1], session_id="room1_other")
        with self.assertRaises(session.SessionError) as e:
            session.open_many(paths[:1] + other)
        self.assertIn("2 sessions", str(e.exception))

    def test_files_without_an_index_keep_the_order_given(self):
        a, b = self.path("a.rgrec"), self.path("b.rgrec")
        w.breathing_session(a, frames=5, first_seq=10)
        w.breathing_session(b, frames=5, first_seq=1)
        self.assertEqual([d["seq"] for d in session.open_many([a, b]).decisions()], [10, 11, 12, 13, 14, 1, 2, 3, 4, 5])

    def test_files_of_another_camera_are_refused(self):
        a, b = self.path("a.rgrec"), self.path("b.rgrec")
        w.breathing_session(a, frames=2)
        with open(b, "wb") as f:
            f.write(w.file_header(w.header(width=8)))
        with self.assertRaises(session.SessionError) as e:
            session.open_many([a, b])
        self.assertIn("differs", str(e.exception))


PEAK_RSS_CHILD = r"""
import resource, sys
sys.path.insert(0, sys.argv[2])
from respgate import session
s = session.open(sys.argv[1])
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
n = total = 0
for f in s.frames():
    n += 1
    total += int(f.depth[0, 1])
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(n, total, before, after, len(s.issues))
"""


class BoundedMemory(Temp):
    def test_a_large_file_streams_in_bounded_memory(self):
        width, height, frames = 320, 240, 200  # 307 kB per frame, 61 MB in all
        path = self.path("large.rgrec")
        with open(path, "wb") as f:
            f.write(w.file_header(w.header(width=width, height=height)))
            for seq in range(frames):
                f.write(w.frame(seq, seq, width, height, depth_value=seq))
        size_kb = os.path.getsize(path) // 1024
        out = subprocess.run([sys.executable, "-c", PEAK_RSS_CHILD, path, os.path.join(HERE, "..", "..", "python")],
                             check=True, capture_output=True, text=True).stdout.split()
        n, total, before_kb, after_kb, issues = map(int, out)
        self.assertEqual((n, total, issues), (frames, sum(range(frames)), 0))
        # A few frames' worth of buffers at most, not the file.
        self.assertLess(after_kb - before_kb, 8 * 1024, f"peak RSS grew by {after_kb - before_kb} kB "
                                                        f"reading {size_kb} kB")


@unittest.skipUnless(os.environ.get("RESPGATE_PY_SESSIONS"), "no recorded sessions (make_sessions.sh)")
class RecordedByRespgated(unittest.TestCase):
    def test_a_recorded_session_reads_whole(self):
        directory = os.environ["RESPGATE_PY_SESSIONS"]
        path = sorted(glob.glob(os.path.join(directory, "amplitude", "*.rgrec")))[0]
        s = session.open(path)
        events = list(s.events())
        end = events[-1]
        self.assertEqual(end["kind"], "session_end")
        table = s.signal_columns()
        self.assertEqual(len(table["seq"]), end["decisions_recorded"])
        frames = 0
        for f in s.frames():
            frames += 1
            self.assertEqual(f.depth.shape, (s.header["camera"]["height"], s.header["camera"]["width"]))
            self.assertEqual(len(f.truth), len(s.truth_channels))
        self.assertEqual(frames, end["frames_recorded"])
        self.assertEqual(s.issues, [])
        self.assertIn("thorax.displacement_mm", table)
        self.assertIn("truth.abdomen.displacement_mm", table)


if __name__ == "__main__":
    unittest.main()
