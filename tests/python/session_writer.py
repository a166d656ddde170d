"""Writes small session files for the tests of python/respgate: a header dict and records of
any type, as docs/recording-format.md lays them out (struct, zlib, json; independent of the
package under test)."""
import json
import struct
import zlib

import numpy as np

FRAME, TRUTH, EVENT, SIGNALS = 1, 2, 3, 4


def header(width=4, height=3, **extra):
    h = {"format_version": 1, "created_utc": "2026-12-22T05:00:00Z", "room_id": "test",
         "source": {"kind": "sim"}, "camera": {"width": width, "height": height, "fx": 100.0, "fy": 100.0,
                                               "cx": width / 2, "cy": height / 2, "k1": 0.0, "k2": 0.0,
                                               "k3": 0.0, "p1": 0.0, "p2": 0.0, "depth_unit_mm": 0.25,
                                               "depth_kind": "radial"},
         "frame_rate_hz": 20.0, "truth_channels": ["abdomen.displacement_mm", "phase"]}
    h.update(extra)
    return h


def file_header(h):
    body = json.dumps(h).encode("utf-8")
    return b"RGREC1\r\n" + struct.pack("<I", len(body)) + body + struct.pack("<I", zlib.crc32(body))


def record(rtype, t_ns, payload, flags=0):
    head = struct.pack("<HHIq", rtype, flags, len(payload), t_ns)
    return b"GREC" + head + payload + struct.pack("<I", zlib.crc32(head + payload))


def frame(seq, t_ns, width, height, depth_value=4000):
    depth = np.full(width * height, depth_value, dtype="<u2")
    depth[0] = 0  # one invalid pixel
    amplitude = np.arange(width * height, dtype="<u2")
    return record(FRAME, t_ns, struct.pack("<QII", seq, width, height) + depth.tobytes() + amplitude.tobytes())


def truth(seq, t_ns, values):
    return record(TRUTH, t_ns, struct.pack("<QI", seq, len(values)) + np.array(values, dtype="<f4").tobytes())


def json_record(rtype, t_ns, value):
    return record(rtype, t_ns, json.dumps(value).encode("utf-8"))


def decision(seq, t_ns, signal_mm, phase, beam, quantity="displacement_mm", holds=0):
    return {"seq": seq, "t_ns": t_ns, "has_frame": True, "beam_enable": beam, "hold_reasons": holds,
            "hold": "none" if holds == 0 else "out_of_window", "gating_region": "abdomen",
            "gating_quantity": quantity, "gating_signal": signal_mm, "baseline": 0.0, "window_lower": -1.0,
            "window_upper": 2.5, "breathing_rate_bpm": 15.0, "phase": phase, "alpha": None,
            "breathing_type": "unknown",
            "regions": [{"name": "abdomen", "displacement_mm": signal_mm, "volume_ml": 10.0 * signal_mm,
                         "valid_points": 500, "fit_residual_mm": 0.5, "coverage": 0.9, "energy_mm2": 1.0}]}


def breathing_session(path, frames=40, quantity="displacement_mm", first_seq=1, extra_header=None,
                      extra_decision=None):
    """frames frames at 20 Hz with their truth and a decision each: a 2 s cycle, beam on in
    its lower half; extra_decision's keys added to every decision. Returns the decisions
    written."""
    out = bytearray(file_header(header(**(extra_header or {}))))
    out += json_record(EVENT, 0, {"kind": "session_start", "region_names": ["abdomen"], "armed": True})
    written = []
    for k in range(frames):
        seq, t_ns = first_seq + k, (first_seq + k) * 50_000_000
        phase = (k % 40) / 40.0
        signal = float(2.0 * np.cos(np.pi * phase) ** 2)
        out += frame(seq, t_ns, 4, 3)
        out += truth(seq, t_ns, [2.0 * signal, phase])
        d = decision(seq, t_ns, signal, phase, signal < 1.0, quantity, 0 if signal < 1.0 else 16)
        d.update(extra_decision or {})
        out += json_record(SIGNALS, t_ns, d)
        written.append(d)
    out += json_record(EVENT, 0, {"kind": "session_end", "decisions_recorded": frames})
    with open(path, "wb") as f:
        f.write(out)
    return written
