"""The CSV of `respgatectl replay --csv` (daemon/respgatectl/replay_csv.hpp) as the same table
of numpy columns as Session.signal_columns(): one row per frame, read line by line."""
import csv

import numpy as np

from .columns import ColumnBuilder, concatenate

_INTEGER_COLUMNS = ("seq", "t_ns", "hold_reasons", "breath_holds")
_TEXT_COLUMNS = ("breathing_type", "gating_region", "gating_quantity", "gate_mode", "breath_hold_state")
_RENAMED = {"gate_mode": "mode"}  # the CSV's name -> the session table's


def _number(text):
    return None if text in ("", "nan") else float(text)


def _cell(name, text):
    if name in _TEXT_COLUMNS:
        return text or None
    if name in _INTEGER_COLUMNS:
        return int(text) if text else None
    if name == "beam_enable":
        return text == "1"
    return _number(text)


def read_replay_csv(path, chunk_rows=4096):
    """{column: array} of a replay CSV. Raises ValueError naming the file and line of a row
    whose cell count differs from the header's or whose number does not parse."""
    chunks, builder = [], ColumnBuilder()
    with open(path, newline="") as f:
        rows = csv.reader(f)
        names = next(rows, None)
        if not names or "t_ns" not in names:
            raise ValueError(f"{path}: not a replay CSV (no header line with t_ns)")
        keys = [_RENAMED.get(n, n) for n in names]
        for line, cells in enumerate(rows, start=2):
            if len(cells) != len(names):
                raise ValueError(f"{path}:{line}: {len(cells)} cells, the header has {len(names)}")
            try:
                builder.add({k: _cell(n, c) for k, n, c in zip(keys, names, cells)})
            except ValueError as e:
                raise ValueError(f"{path}:{line}: {e}") from None
            if builder.rows >= chunk_rows:
                chunks.append(builder.take())
    chunks.append(builder.take())
    table = concatenate(chunks) or {k: np.array([]) for k in keys}
    table.setdefault("has_frame", table["t_ns"] == table["t_ns"])  # every CSV row is a frame
    return table
