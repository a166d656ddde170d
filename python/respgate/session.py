"""Session files (.rgrec) for research: the header as a dict and streaming access to frames,
decisions, signals and events (docs/recording-format.md).

    s = respgate.session.open(path)         # reads and checks the header only
    s.header["camera"]["width"]             # the header as written, keys a newer writer adds too
    for frame in s.frames(): frame.depth_mm()  # (height, width) float32, NaN where invalid
    for d in s.decisions(): d["beam_enable"]  # each SIGNALS record as a dict
    table = s.signal_columns()              # the decisions as numpy columns
    many = respgate.session.open_many(paths)  # one session in several files, by file_index

Every iteration reads the file anew, record by record (at most two records in memory), and
collects the damage it meets in s.issues (Issue(offset, message, path)); damaged records are
skipped as core/recording/recording_reader.cpp skips them.
"""
import builtins
import collections
import itertools
import struct
import tomllib

import numpy as np

from . import columns as _columns
from .header import check_header
from .records import (EVENT, FRAME, IMAGE_HEAD_BYTES, RAW_PHASE, SIGNALS, TRUTH, TRUTH_HEAD_BYTES, Issue,
                      RecordReader, SessionError, parse_json_object, read_file_header)

__all__ = ["open", "open_many", "Session", "SessionSet", "Frame", "RawPhaseFrame", "Truth", "Issue", "SessionError",
           "FRAME", "TRUTH", "EVENT", "SIGNALS", "RAW_PHASE"]

MAX_STORED_ISSUES = 10000
DEFAULT_CHUNK_ROWS = 4096

Truth = collections.namedtuple("Truth", "seq t_ns values")
Truth.__doc__ = "A TRUTH record: the values of the header's truth_channels for frame seq."
RawPhaseFrame = collections.namedtuple("RawPhaseFrame", "seq t_ns samples truth")
RawPhaseFrame.__doc__ = "A RAW_PHASE record: samples (4, height, width) uint16 (c0..c3), truth as in Frame."


class Frame:
    """A FRAME record: depth and amplitude (height, width) uint16, in the header's depth unit;
    truth the values of its TRUTH record (float32, the header's truth_channels order) or None."""
    __slots__ = ("seq", "t_ns", "depth", "amplitude", "depth_unit_mm", "truth")

    def __init__(self, seq, t_ns, depth, amplitude, depth_unit_mm, truth=None):
        self.seq, self.t_ns, self.depth, self.amplitude = seq, t_ns, depth, amplitude
        self.depth_unit_mm, self.truth = depth_unit_mm, truth

    def depth_mm(self):
        """The radial depth in mm, NaN where the pixel is invalid (depth 0)."""
        out = self.depth.astype(np.float32) * np.float32(self.depth_unit_mm)
        out[self.depth == 0] = np.nan
        return out


def _image(payload, planes):
    seq, width, height = struct.unpack_from("<QII", payload)
    data = np.frombuffer(payload, dtype="<u2", offset=IMAGE_HEAD_BYTES).reshape(planes, height, width)
    return seq, width, height, data.astype(np.uint16)  # a copy in native order, not a view of the record


def _truth(payload):
    seq, n = struct.unpack_from("<QI", payload)
    return seq, np.frombuffer(payload, dtype="<f4", count=n, offset=TRUTH_HEAD_BYTES).astype(np.float32)


GATE_DEFAULTS = {"mode": "amplitude", "phase_lower": 0.35, "phase_upper": 0.65}  # respgated's


def initial_gate(header):
    """The gate's mode and phase window at the session's start: the [gate] table of the
    header's effective configuration (config_toml) where it sets them, else respgated's
    defaults."""
    gate = dict(GATE_DEFAULTS)
    text = header.get("config_toml")
    if isinstance(text, str):
        try:
            table = tomllib.loads(text).get("gate", {})
        except tomllib.TOMLDecodeError:
            table = {}
        gate.update({k: table[k] for k in gate if k in table})
    return gate


class Session:
    """One session file. Use open(path)."""

    def __init__(self, path, on_issue=None):
        self.path = str(path)
        self._on_issue = on_issue
        self.issues = []
        self.issues_reported = 0
        with builtins.open(self.path, "rb") as f:
            header, self._first_record = read_file_header(f, self.path)
        check_header(header, self.path)
        self.header = header

    def __repr__(self):
        return f"<respgate session {self.path!r}>"

    @property
    def camera_size(self):
        """(width, height) in pixels."""
        return self.header["camera"]["width"], self.header["camera"]["height"]

    @property
    def truth_channels(self):
        return list(self.header.get("truth_channels", []))

    def report(self, offset, message):
        issue = Issue(offset, message, self.path)
        self.issues_reported += 1
        if self._on_issue is not None:
            self._on_issue(issue)
        elif len(self.issues) < MAX_STORED_ISSUES:
            self.issues.append(issue)

    def records(self):
        """Every good record (Record: offset, type, t_ns, payload bytes) in file order, unknown
        types included. Issues met are those of this pass: s.issues starts empty each pass."""
        self.issues, self.issues_reported = [], 0
        with builtins.open(self.path, "rb") as f:
            yield from RecordReader(f, self._first_record, lambda issue: self.report(*issue[:2]))

    def _json_records(self, rtype):
        for record in self.records():
            if record.type == rtype:
                try:
                    value = parse_json_object(record.payload, "payload")
                except ValueError as e:
                    self.report(record.offset, f"{'EVENT' if rtype == EVENT else 'SIGNALS'} record: {e}")
                    continue
                yield record, value

    def events(self):
        """The EVENT records as dicts (with "kind"), in file order; t_ns is the record's."""
        for record, event in self._json_records(EVENT):
            event.setdefault("t_ns", record.t_ns)
            yield event

    def decisions(self):
        """The SIGNALS records (one published decision each) as dicts, in file order."""
        for record, decision in self._json_records(SIGNALS):
            decision.setdefault("t_ns", record.t_ns)
            yield decision

    def truths(self):
        """The TRUTH records as Truth(seq, t_ns, values float32), without decoding any frame."""
        for record in self.records():
            if record.type == TRUTH:
                seq, values = _truth(record.payload)
                yield Truth(seq, record.t_ns, values)

    def _images(self, image_type, planes, build):
        """FRAME or RAW_PHASE records of the header's size with the truth of their seq attached
        (TRUTH directly after its frame, as respgated writes, or directly before)."""
        width, height = self.camera_size
        pending, early_truth = None, None
        for record in self.records():
            if record.type == TRUTH:
                seq, values = _truth(record.payload)
                if pending is not None and pending.seq == seq and pending.truth is None:
                    pending.truth = values
                    yield build(pending)
                    pending = None
                else:
                    early_truth = (seq, values)
                continue
            if pending is not None:
                yield build(pending)
                pending = None
            if record.type != image_type:
                continue
            seq, w, h, data = _image(record.payload, planes)
            if (w, h) != (width, height):
                self.report(record.offset, f"frame {seq} is {w}x{h}, the header's camera {width}x{height}: skipped")
                continue
            truth = early_truth[1] if early_truth is not None and early_truth[0] == seq else None
            pending = _Pending(seq, record.t_ns, data, truth)
            early_truth = None
        if pending is not None:
            yield build(pending)

    def frames(self):
        """The FRAME records as Frame objects (seq, t_ns, depth, amplitude, truth), in file order."""
        unit = float(self.header["camera"]["depth_unit_mm"])
        return self._images(FRAME, 2, lambda p: Frame(p.seq, p.t_ns, p.data[0], p.data[1], unit, p.truth))

    def raw_phase_frames(self):
        """The RAW_PHASE records (the four correlation samples), in file order."""
        return self._images(RAW_PHASE, 4, lambda p: RawPhaseFrame(p.seq, p.t_ns, p.data, p.truth))

    def signals(self, chunk_rows=DEFAULT_CHUNK_ROWS):
        """The decisions as chunks of numpy columns (dicts of arrays, at most chunk_rows rows
        each): signal_row()'s keys."""
        return _chunks(self._signal_rows(), chunk_rows)

    def signal_columns(self):
        """All decisions as one table of numpy columns (see signal_row)."""
        return _columns.concatenate(self.signals())


    def _signal_rows(self, gate=None):
        """The decisions as signal_row()s; gate (updated in place by accepted commands) is the
        gate at the start, initial_gate(header) when None."""
        gate = initial_gate(self.header) if gate is None else gate
        channels = self.truth_channels
        truths = collections.OrderedDict()  # the truth of the last few frames, by seq
        for record in self.records():
            if record.type == TRUTH:
                seq, values = _truth(record.payload)
                truths[seq] = values
                while len(truths) > 64:
                    truths.popitem(last=False)
                continue
            if record.type not in (EVENT, SIGNALS):
                continue
            try:
                value = parse_json_object(record.payload, "payload")
            except ValueError as e:
                self.report(record.offset, f"{'EVENT' if record.type == EVENT else 'SIGNALS'} record: {e}")
                continue
            if record.type == EVENT:
                state = value.get("state")
                if value.get("kind") == "command" and value.get("accepted") and isinstance(state, dict):
                    gate.update({k: state[k] for k in gate if state.get(k) is not None})
                continue
            value.setdefault("t_ns", record.t_ns)
            truth = truths.get(value.get("seq")) if value.get("has_frame", True) else None
            yield signal_row(value, gate, channels, truth)


def _chunks(rows, chunk_rows):
    builder = _columns.ColumnBuilder()
    for row in rows:
        builder.add(row)
        if builder.rows >= chunk_rows:
            yield builder.take()
    if builder.rows:
        yield builder.take()


class _Pending:
    __slots__ = ("seq", "t_ns", "data", "truth")

    def __init__(self, seq, t_ns, data, truth):
        self.seq, self.t_ns, self.data, self.truth = seq, t_ns, data, truth


_SIGNAL_KEYS = ("seq", "t_ns", "has_frame", "beam_enable", "hold_reasons", "gating_region", "gating_quantity",
                "gating_signal", "baseline", "window_lower", "window_upper", "breathing_rate_bpm", "phase", "alpha",
                "breathing_type")
# Breath-hold mode only (respgated writes them when gate_mode is "breath_hold").
_BREATH_HOLD_KEYS = ("breath_hold_state", "hold_time_s", "hold_time_left_s", "breath_holds")
_REGION_KEYS = ("displacement_mm", "volume_ml", "valid_points", "fit_residual_mm", "coverage", "energy_mm2")


def signal_row(decision, gate, truth_channels=(), truth=None):
    """One decision as flat values: the SIGNALS keys (JSON null: None), "<region>.<quantity>"
    per region, the gate's "mode", "phase_lower", "phase_upper" in force (from the accepted
    commands' state; the phase window is not in SIGNALS records) and "truth.<channel>" of its
    frame."""
    row = {key: decision.get(key) for key in _SIGNAL_KEYS}
    row["has_frame"] = bool(decision.get("has_frame", True))
    row["beam_enable"] = bool(row["beam_enable"])
    for region in decision.get("regions") or []:
        if isinstance(region, dict) and isinstance(region.get("name"), str):
            for key in _REGION_KEYS:
                row[f"{region['name']}.{key}"] = region.get(key)
    row.update(gate)
    if isinstance(decision.get("gate_mode"), str):
        row["mode"] = decision["gate_mode"]  # the mode the decision was made in
    for key in _BREATH_HOLD_KEYS:
        if key in decision:
            row[key] = decision[key]
    for i, channel in enumerate(truth_channels):
        row[f"truth.{channel}"] = float(truth[i]) if truth is not None and i < len(truth) else None
    return row


def _in_session_order(sessions):
    """The files of one session in their order: by file_index when every header has one (all
    with one session_id, none missing), else as given."""
    if not all("file_index" in s.header for s in sessions):
        return sessions
    ids = {s.header.get("session_id") for s in sessions}
    if len(ids) > 1:
        raise SessionError(f"open_many: the files belong to {len(ids)} sessions ({', '.join(sorted(map(str, ids)))})")
    ordered = sorted(sessions, key=lambda s: s.header["file_index"])
    indices = [s.header["file_index"] for s in ordered]
    for before, after in zip(ordered, ordered[1:]):
        if after.header["file_index"] != before.header["file_index"] + 1:
            raise SessionError(f"open_many: file_index {before.header['file_index'] + 1} of session "
                               f"{ids.pop()!r} is missing between {before.path} and {after.path} (have {indices})")
    return ordered


class SessionSet:
    """The files of one session recorded into several (respgated's recording.max_file_minutes:
    each a full session file), read as one with the same methods as Session: ordered by the
    headers' file_index (or as given when they have none), the later files' session_start
    events left out, the gate's settings carried from one file to the next."""

    def __init__(self, paths, on_issue=None):
        sessions = [Session(p, on_issue) for p in paths]
        if not sessions:
            raise SessionError("open_many: no session files given")
        first = sessions[0]
        for s in sessions[1:]:
            if s.camera_size != first.camera_size:
                raise SessionError(f"{s.path}: camera {s.camera_size[0]}x{s.camera_size[1]} differs from "
                                   f"{first.path}'s {first.camera_size[0]}x{first.camera_size[1]}: not one session")
        self.sessions = _in_session_order(sessions)
        self.header = self.sessions[0].header
        self.headers = [s.header for s in self.sessions]

    @property
    def issues(self):
        return [i for s in self.sessions for i in s.issues]

    @property
    def truth_channels(self):
        return self.sessions[0].truth_channels

    def _chain(self, method):
        return itertools.chain.from_iterable(getattr(s, method)() for s in self.sessions)

    def records(self):
        return self._chain("records")

    def events(self):
        for i, s in enumerate(self.sessions):
            for event in s.events():
                if i == 0 or event.get("kind") != "session_start":
                    yield event

    def decisions(self):
        return self._chain("decisions")

    def frames(self):
        return self._chain("frames")

    def raw_phase_frames(self):
        return self._chain("raw_phase_frames")

    def truths(self):
        return self._chain("truths")

    def signals(self, chunk_rows=DEFAULT_CHUNK_ROWS):
        gate = initial_gate(self.header)
        return _chunks(itertools.chain.from_iterable(s._signal_rows(gate) for s in self.sessions), chunk_rows)

    def signal_columns(self):
        return _columns.concatenate(self.signals())


def open(path, on_issue=None):  # noqa: A001 (the module's entry point, as io.open)
    """The session file at path, its header read and checked (SessionError naming the key or
    offset when it is not a version-1 session). on_issue(Issue), when given, receives every
    damage report instead of s.issues."""
    return Session(path, on_issue)


def open_many(paths, on_issue=None):
    """The files of one session recorded into several, read as one (SessionSet). SessionError
    when they are of different sessions or cameras, or one is missing."""
    return SessionSet(list(paths), on_issue)
