#!/usr/bin/python3
"""An independent implementation of the respgate session recording format, version 1 (.rgrec),
written from the format's description alone (docs/recording-format.md), not from the C++ code:
the Python standard library (struct, zlib, json) and numpy. tests/recording/test_recording_interop.cpp runs it (as /usr/bin/python3)
both ways:

  independent_writer.py write OUT.rgrec
      writes the known test file described below and prints, as JSON, where its records and
      its two defects (a run of garbage, a cut-off last record) are;
  independent_writer.py read FILE.rgrec
      reads any recording and prints a JSON summary with every value: the header as parsed,
      each good record decoded, and the problems met (offset, message).

The content of the test file (the C++ test computes the same values on its own):
  header: the doubles of HEADER below (some given in hex, all need 17 digits), plus unknown keys;
  for k in 0, 1, 2: FRAME seq 1000 + k (6x4 pixels, depth[i] = (i*40503 + seq*977) & 0xffff,
      amplitude[i] = ((i*7919 + seq*31) ^ 0xa5a5) & 0xffff, uint32 arithmetic), t_ns = T0 + k*DT,
      then TRUTH of that seq with float32(0.1 + k), float32(-0.0025 * (k + 1)), float32(k / 4);
  after FRAME 1000: EVENT {"kind": "cough", ...} at T0 + DT/2, SIGNALS at T0 + DT/2 + 1;
  after the frames: RAW_PHASE seq 2000 (3x2, c_k[i] = (k*16411 + i*2731 + 40000 + seq) & 0xffff),
      a record of unknown type 42, 5 bytes of garbage, and FRAME seq 1003 cut off in its pixels.
"""
import json
import struct
import sys
import zlib

import numpy as np

MAGIC = b"RGREC1\r\n"
SYNC = 0x43455247
SYNC_BYTES = struct.pack("<I", SYNC)  # b"GREC"
RECORD_HEAD = struct.Struct("<IHHIq")  # sync, type, flags, payload_len, t_ns
FRAME, TRUTH, EVENT, SIGNALS, RAW_PHASE = 1, 2, 3, 4, 5
NAMES = {FRAME: "FRAME", TRUTH: "TRUTH", EVENT: "EVENT", SIGNALS: "SIGNALS", RAW_PHASE: "RAW_PHASE"}

T0 = 1_700_000_000_123_456_789
DT = 33_366_667
W, H = 6, 4

HEADER = {
    "format_version": 1,
    "created_utc": "2024-05-01T12:34:56.789Z",
    "room_id": "Raum \u00fc-3 \u2713",
    "source": {"kind": "sim", "model": "independent-py", "serial": "PY-0001",
               "notes": "written by independent_writer.py", "firmware": "unknown key"},
    "camera": {
        "width": W, "height": H,
        "fx": float.fromhex("0x1.13456789abcdfp+8"),
        "fy": 275.0 / 3.0,
        "cx": 2.5000000000000004,
        "cy": 1.4999999999999998,
        "k1": -0.12345678901234567,
        "k2": 1e-300,
        "k3": -0.0,
        "p1": 5e-324,
        "p2": float.fromhex("-0x1.fffffffffffffp+1023"),
        "depth_unit_mm": 0.25,
        "depth_kind": "z",
        "modulation_hz": 20e6 + 0.1,
        "lens": "unknown key",
    },
    "frame_rate_hz": 30000.0 / 1001.0,
    "truth_channels": ["thorax.displacement_mm", "abdomen.volume_ml", "phase"],
    "future": {"nested": [1, 2.5, None]},
}


def depth_pattern(n, seq):
    i = np.arange(n, dtype=np.uint32)
    return ((i * np.uint32(40503) + np.uint32(seq * 977)) & np.uint32(0xFFFF)).astype("<u2")


def amplitude_pattern(n, seq):
    i = np.arange(n, dtype=np.uint32)
    return (((i * np.uint32(7919) + np.uint32(seq * 31)) ^ np.uint32(0xA5A5)) & np.uint32(0xFFFF)).astype("<u2")


def raw_pattern(n, seq):
    i = np.arange(n, dtype=np.uint32)
    return [((np.uint32(k * 16411) + i * np.uint32(2731) + np.uint32(40000 + seq)) & np.uint32(0xFFFF)).astype("<u2")
            for k in range(4)]


def record(rtype, t_ns, payload, flags=0):
    body = struct.pack("<HHIq", rtype, flags, len(payload), t_ns) + payload
    return SYNC_BYTES + body + struct.pack("<I", zlib.crc32(body))


def frame_payload(seq, w, h):
    n = w * h
    return struct.pack("<QII", seq, w, h) + depth_pattern(n, seq).tobytes() + amplitude_pattern(n, seq).tobytes()


def write(path):
    out = bytearray(MAGIC)
    header = json.dumps(HEADER, ensure_ascii=False).encode("utf-8")
    out += struct.pack("<I", len(header)) + header + struct.pack("<I", zlib.crc32(header))
    placed = []

    def add(rtype, t_ns, payload):
        placed.append({"offset": len(out), "type": rtype, "t_ns": t_ns})
        out.extend(record(rtype, t_ns, payload))

    for k in range(3):
        seq = 1000 + k
        t_ns = T0 + k * DT
        add(FRAME, t_ns, frame_payload(seq, W, H))
        truth = np.array([0.1 + k, -0.0025 * (k + 1), k / 4], dtype="<f4")
        add(TRUTH, t_ns, struct.pack("<QI", seq, len(truth)) + truth.tobytes())
        if k == 0:
            event = {"kind": "cough", "note": "H\u00fcsteln \u2713", "seq": seq}
            add(EVENT, T0 + DT // 2, json.dumps(event, ensure_ascii=False).encode("utf-8"))
            signals = {"seq": seq, "gate": True, "signal_mm": 1.25, "phase": 0.5, "hold_reasons": []}
            add(SIGNALS, T0 + DT // 2 + 1, json.dumps(signals).encode("utf-8"))
    seq = 2000
    planes = raw_pattern(3 * 2, seq)
    add(RAW_PHASE, T0 + 3 * DT, struct.pack("<QII", seq, 3, 2) + b"".join(p.tobytes() for p in planes))
    add(42, T0 + 3 * DT + 5, b"future record type\x00\xff")
    garbage_offset = len(out)
    out += b"\x00junk"
    truncated_offset = len(out)
    tail = record(FRAME, T0 + 4 * DT, frame_payload(1003, W, H))
    out += tail[: len(tail) // 2]
    with open(path, "wb") as f:
        f.write(out)
    print(json.dumps({"records": placed, "garbage_offset": garbage_offset,
                      "truncated_offset": truncated_offset, "size": len(out)}))


def read(path):
    with open(path, "rb") as f:
        data = f.read()
    summary = {"header": None, "records": [], "issues": []}

    def issue(offset, message):
        summary["issues"].append({"offset": offset, "message": message})

    if data[:8] != MAGIC:
        issue(0, "bad magic")
        return summary
    (header_len,) = struct.unpack_from("<I", data, 8)
    header = data[12:12 + header_len]
    if len(data) < 16 + header_len:
        issue(12, "cut off inside the header")
        return summary
    (crc,) = struct.unpack_from("<I", data, 12 + header_len)
    if crc != zlib.crc32(header):
        issue(12 + header_len, "header CRC mismatch")
        return summary
    summary["header"] = json.loads(header.decode("utf-8"))
    pos = 16 + header_len
    at_boundary = True
    while pos < len(data):
        if data[pos:pos + 4] != SYNC_BYTES:
            found = data.find(SYNC_BYTES, pos + 1)
            if at_boundary:
                issue(pos, "garbage")
            at_boundary = False
            if found < 0:
                break
            pos = found
            continue
        bad = None
        if pos + RECORD_HEAD.size > len(data):
            bad = "cut off in the record header"
        else:
            _, rtype, flags, length, t_ns = RECORD_HEAD.unpack_from(data, pos)
            end = pos + RECORD_HEAD.size + length
            if flags != 0:
                bad = "flags"
            elif end + 4 > len(data):
                bad = "cut off"
            elif struct.unpack_from("<I", data, end)[0] != zlib.crc32(data[pos + 4:end]):
                bad = "CRC mismatch"
        if bad is not None:
            issue(pos, bad)
            at_boundary = False
            found = data.find(SYNC_BYTES, pos + 1)
            if found < 0:
                break
            pos = found
            continue
        payload = data[pos + RECORD_HEAD.size:end]
        rec = {"offset": pos, "type": rtype, "t_ns": t_ns, "size": length}
        if rtype in (FRAME, RAW_PHASE):
            seq, w, h = struct.unpack_from("<QII", payload)
            n = w * h
            planes = 2 if rtype == FRAME else 4
            if len(payload) != 16 + 2 * planes * n:
                issue(pos, "length does not match the size")
                pos = end + 4
                continue
            values = np.frombuffer(payload, dtype="<u2", offset=16, count=planes * n).reshape(planes, n)
            rec.update(seq=seq, width=w, height=h)
            if rtype == FRAME:
                rec.update(depth=values[0].tolist(), amplitude=values[1].tolist())
            else:
                rec.update(samples=values.tolist())
        elif rtype == TRUTH:
            seq, n = struct.unpack_from("<QI", payload)
            values = np.frombuffer(payload, dtype="<f4", offset=12, count=n)
            rec.update(seq=seq, values=[float(v) for v in values])
        elif rtype in (EVENT, SIGNALS):
            rec.update(json=json.loads(payload.decode("utf-8")), text=payload.decode("utf-8"))
        else:
            rec.update(payload_hex=payload.hex())
        summary["records"].append(rec)
        pos = end + 4
        at_boundary = True
    return summary


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in ("write", "read"):
        sys.exit(__doc__)
    if sys.argv[1] == "write":
        write(sys.argv[2])
    else:
        print(json.dumps(read(sys.argv[2])))


if __name__ == "__main__":
    main()
