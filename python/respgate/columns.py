"""Rows of named values collected into numpy columns, for keys that may appear only in later
rows (a region known only once the session's geometry is found, a new header key)."""
import numpy as np


class ColumnBuilder:
    def __init__(self):
        self._columns = {}
        self.rows = 0

    def add(self, row):
        for key, value in row.items():
            column = self._columns.get(key)
            if column is None:
                column = self._columns[key] = [None] * self.rows
            column.append(value)
        self.rows += 1
        for column in self._columns.values():
            if len(column) < self.rows:
                column.append(None)

    def take(self):
        """The rows so far as {key: array}, and an empty builder for the next ones. None is NaN
        in a numeric column and "" in a text one."""
        out = {key: to_array(values) for key, values in self._columns.items()}
        self._columns, self.rows = {}, 0
        return out


def to_array(values):
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present) and len(present) == len(values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present) and len(present) == len(values):
        return np.array(values, dtype=np.int64)
    if all(isinstance(v, (int, float)) for v in present):
        return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    return np.array(["" if v is None else str(v) for v in values], dtype=object)


def concatenate(chunks):
    """One table of the chunks of take(). A key missing from some chunk: NaN there (the column
    becomes float) or "" (text)."""
    chunks = [c for c in chunks if c]
    keys = list(dict.fromkeys(k for c in chunks for k in c))
    out = {}
    for key in keys:
        kinds = {c[key].dtype.kind for c in chunks if key in c}
        everywhere = all(key in c for c in chunks)
        kind = "O" if "O" in kinds else (kinds.pop() if len(kinds) == 1 and everywhere else "f")
        parts = []
        for c in chunks:
            rows = len(next(iter(c.values())))
            if key not in c:
                parts.append(np.full(rows, "" if kind == "O" else np.nan, dtype=object if kind == "O" else float))
            else:
                parts.append(c[key].astype(object if kind == "O" else c[key].dtype if kind != "f" else float))
        out[key] = np.concatenate(parts)
    return out
