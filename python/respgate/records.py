"""Record-level reading of a session file (docs/recording-format.md, "What a reader must do").

The file is read record by record through a seekable binary file: at most one record's bytes
are held at a time, so memory stays bounded whatever the file's size. Damage is reported as
Issue(offset, message) and skipped, exactly as core/recording/recording_reader.cpp does:
- a record whose flags are not 0, whose payload_len is over its type's limit or disagrees
  with the payload's own width/height/n, whose CRC does not match, or that is cut off by the
  end of the file is damaged: reported with the offset of its sync word, then the reader
  searches for the next sync word from the byte after it;
- bytes that are not a sync word where a record should start are garbage, reported once per
  run (not after a damaged record: those bytes belong to its report);
- records of unknown types are returned (CRC-checked); callers skip them by type.
"""
import collections
import json
import struct
import zlib

MAGIC = b"RGREC1\r\n"
SYNC = b"GREC"  # the u32 0x43455247, little-endian
RECORD_HEAD_BYTES = 20  # sync, type, flags, payload_len, t_ns
CRC_BYTES = 4

FRAME, TRUTH, EVENT, SIGNALS, RAW_PHASE = 1, 2, 3, 4, 5
TYPE_NAMES = {FRAME: "FRAME", TRUTH: "TRUTH", EVENT: "EVENT", SIGNALS: "SIGNALS", RAW_PHASE: "RAW_PHASE"}

MAX_HEADER_BYTES = 1 << 20
MAX_JSON_PAYLOAD_BYTES = 1 << 20
MAX_SIDE_PX = 4096
MAX_TRUTH_VALUES = 256
MAX_UNKNOWN_PAYLOAD_BYTES = 16 << 20
IMAGE_HEAD_BYTES = 16  # u64 seq, u32 width, u32 height
TRUTH_HEAD_BYTES = 12  # u64 seq, u32 n
_SCAN_CHUNK_BYTES = 1 << 16

Record = collections.namedtuple("Record", "offset type t_ns payload")
Record.__doc__ = "One good record: offset of its sync word, type, t_ns and the payload (bytes)."
Issue = collections.namedtuple("Issue", "offset message path", defaults=(None,))


class SessionError(Exception):
    """The file cannot be read as a session at all (magic, header, CRC, JSON, required keys)."""


def type_text(rtype):
    return TYPE_NAMES.get(rtype, f"unknown {rtype}")


def _bytes_per_pixel(rtype):
    return 8 if rtype == RAW_PHASE else 4


def max_payload(rtype):
    """The largest payload_len a record of this type may have."""
    if rtype in (FRAME, RAW_PHASE):
        return IMAGE_HEAD_BYTES + MAX_SIDE_PX * MAX_SIDE_PX * _bytes_per_pixel(rtype)
    if rtype == TRUTH:
        return TRUTH_HEAD_BYTES + 4 * MAX_TRUTH_VALUES
    if rtype in (EVENT, SIGNALS):
        return MAX_JSON_PAYLOAD_BYTES
    return MAX_UNKNOWN_PAYLOAD_BYTES


def min_payload(rtype):
    """The fixed head a payload needs before its length can be checked against its fields."""
    if rtype in (FRAME, RAW_PHASE):
        return IMAGE_HEAD_BYTES
    return TRUTH_HEAD_BYTES if rtype == TRUTH else 0


def check_payload_head(rtype, head, payload_len):
    """None when payload_len agrees with the payload's own fields, else the problem."""
    if rtype in (FRAME, RAW_PHASE):
        width, height = struct.unpack_from("<II", head, 8)
        if not (1 <= width <= MAX_SIDE_PX and 1 <= height <= MAX_SIDE_PX):
            return f"{type_text(rtype)} size {width}x{height} is outside 1x1 .. {MAX_SIDE_PX}x{MAX_SIDE_PX}"
        expected = IMAGE_HEAD_BYTES + width * height * _bytes_per_pixel(rtype)
        if payload_len != expected:
            return (f"payload_len {payload_len} does not match {type_text(rtype)} size {width}x{height} "
                    f"(expected {expected})")
    elif rtype == TRUTH:
        (n,) = struct.unpack_from("<I", head, 8)
        if n > MAX_TRUTH_VALUES:
            return f"TRUTH n = {n} is over the limit of {MAX_TRUTH_VALUES}"
        if payload_len != TRUTH_HEAD_BYTES + 4 * n:
            return f"payload_len {payload_len} does not match TRUTH n = {n} (expected {TRUTH_HEAD_BYTES + 4 * n})"
    return None


def _reject_constant(name):
    raise ValueError(f"{name} is not a JSON number")


def parse_json_object(data, what):
    """A UTF-8 JSON object (NaN and infinities refused, as the C++ reader does)."""
    try:
        value = json.loads(data.decode("utf-8"), parse_constant=_reject_constant)
    except (UnicodeDecodeError, ValueError) as e:
        raise ValueError(f"{what} is not valid JSON: {e}") from None
    if not isinstance(value, dict):
        raise ValueError(f"{what} is not a JSON object")
    return value


def read_file_header(f, path):
    """Reads magic, header_len, the header JSON and its CRC; returns (header dict, first record offset)."""
    magic = f.read(len(MAGIC))
    if len(magic) < len(MAGIC):
        raise SessionError(f"{path}: not a recording: {len(magic)} bytes at offset 0, shorter than the magic")
    if magic != MAGIC:
        if magic[:5] == MAGIC[:5]:
            raise SessionError(f"{path}: unsupported format version: magic {magic!r} at offset 0 "
                               f"(this reader reads {MAGIC!r})")
        raise SessionError(f"{path}: bad magic at offset 0: not a respgate recording (expected {MAGIC!r})")
    raw_len = f.read(4)
    if len(raw_len) < 4:
        raise SessionError(f"{path}: file cut off at offset 8, inside header_len")
    (header_len,) = struct.unpack("<I", raw_len)
    if header_len > MAX_HEADER_BYTES:
        raise SessionError(f"{path}: session header_len {header_len} at offset 8 is over the limit of "
                           f"{MAX_HEADER_BYTES} bytes")
    body = f.read(header_len + 4)
    if len(body) < header_len + 4:
        raise SessionError(f"{path}: file cut off inside the session header at offset 12 "
                           f"({len(body)} of {header_len + 4} bytes of JSON and CRC present)")
    (stored,) = struct.unpack_from("<I", body, header_len)
    computed = zlib.crc32(body[:header_len])
    if stored != computed:
        raise SessionError(f"{path}: session header CRC mismatch at offset {12 + header_len} "
                           f"(stored 0x{stored:08x}, computed 0x{computed:08x})")
    try:
        header = parse_json_object(body[:header_len], "session header")
    except ValueError as e:
        raise SessionError(f"{path}: session header at offset 12: {e}") from None
    return header, 12 + header_len + 4


class RecordReader:
    """Iterates the good records of an open file from offset on, reporting damage to report(Issue)."""

    def __init__(self, f, offset, report):
        self._f = f
        self._offset = offset
        self._report = report
        self._at_boundary = True  # where a record must start: after the header or a good record

    def _read_at(self, offset, size):
        self._f.seek(offset)
        return self._f.read(size)

    def _find_sync(self, start):
        """The offset of the next sync word at or after start, or None (then the end's offset is in _end)."""
        pos = start
        while True:
            chunk = self._read_at(pos, _SCAN_CHUNK_BYTES)
            i = chunk.find(SYNC)
            if i >= 0:
                return pos + i
            if len(chunk) < _SCAN_CHUNK_BYTES:
                self._end = pos + len(chunk)
                return None
            pos += len(chunk) - (len(SYNC) - 1)  # a sync word may straddle the chunks

    def __iter__(self):
        while True:
            offset = self._offset
            start = self._read_at(offset, len(SYNC))
            if len(start) < len(SYNC):
                self._end_of_data(offset, start)
                return
            if start != SYNC:
                after_good, self._at_boundary = self._at_boundary, False
                found = self._find_sync(offset + 1)
                if after_good:
                    end = found if found is not None else self._end
                    where = "before the next sync word" if found is not None else \
                        "without a sync word up to the end of the data"
                    self._report(Issue(offset, f"{end - offset} bytes of garbage {where}"))
                if found is None:
                    return
                self._offset = found
                continue
            record, problem = self._read_record(offset)
            if record is not None:
                self._offset = offset + RECORD_HEAD_BYTES + len(record.payload) + CRC_BYTES
                self._at_boundary = True
                yield record
                continue
            self._at_boundary = False
            found = self._find_sync(offset + 1)
            if found is None:
                self._report(Issue(offset, f"{problem}; no sync word in the {self._end - offset} bytes to the "
                                           "end of the data"))
                return
            self._report(Issue(offset, f"{problem}; resynchronised {found - offset} bytes later"))
            self._offset = found

    def _end_of_data(self, offset, left):
        if left and self._at_boundary:
            if SYNC.startswith(left):
                self._report(Issue(offset, f"record cut off at the end of the data ({len(left)} of its "
                                           f"{RECORD_HEAD_BYTES} header bytes present)"))
            else:
                self._report(Issue(offset, f"{len(left)} bytes of garbage at the end of the data"))

    def _read_record(self, offset):
        """(Record, None) for a good record at offset, else (None, problem)."""
        head = self._read_at(offset, RECORD_HEAD_BYTES)
        if len(head) < RECORD_HEAD_BYTES:
            return None, (f"record cut off at the end of the data ({len(head)} of its {RECORD_HEAD_BYTES} "
                          "header bytes present)")
        _, rtype, flags, payload_len, t_ns = struct.unpack("<IHHIq", head)
        total = RECORD_HEAD_BYTES + payload_len + CRC_BYTES
        cut_off = (f"record cut off at the end of the data (type {type_text(rtype)}, payload_len {payload_len}: "
                   "{present} of " + f"{total} bytes present)")
        if flags != 0:
            return None, f"record flags 0x{flags:04x} are not 0 (type {type_text(rtype)})"
        if payload_len < min_payload(rtype):
            return None, (f"payload_len {payload_len} is too short for {type_text(rtype)} "
                          f"(at least {min_payload(rtype)})")
        if payload_len > max_payload(rtype):
            return None, (f"payload_len {payload_len} of a {type_text(rtype)} record is over the limit of "
                          f"{max_payload(rtype)} bytes")
        # Only a length that agrees with the payload's own fields is read in full.
        payload_head = self._f.read(min_payload(rtype))
        if len(payload_head) < min_payload(rtype):
            return None, cut_off.format(present=RECORD_HEAD_BYTES + len(payload_head))
        problem = check_payload_head(rtype, payload_head, payload_len)
        if problem:
            return None, problem
        rest = self._f.read(payload_len - len(payload_head) + CRC_BYTES)
        body = payload_head + rest
        if len(body) < payload_len + CRC_BYTES:
            return None, cut_off.format(present=RECORD_HEAD_BYTES + len(body))
        (stored,) = struct.unpack_from("<I", body, payload_len)
        computed = zlib.crc32(body[:payload_len], zlib.crc32(head[4:]))
        if stored != computed:
            return None, (f"record CRC mismatch (type {type_text(rtype)}, payload_len {payload_len}: "
                          f"stored 0x{stored:08x}, computed 0x{computed:08x})")
        return Record(offset, rtype, t_ns, body[:payload_len]), None
