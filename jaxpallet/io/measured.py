"""Reading measured data: CSV files with named columns, checked cell by cell.

Lines starting with ``#`` are comments (the shipped synthetic files say there how they
were made). The first other line is the header. Every problem is one line naming the file,
the line number and the column, raised as :class:`~jaxpallet.errors.DataFileError`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from jaxpallet.errors import DataFileError
from jaxpallet.io.files import atomic_write


def read_columns(
    path: str | Path,
    required: Sequence[str],
    optional: Sequence[str] = (),
    min_rows: int = 1,
    increasing: str | None = None,
    nonnegative: Sequence[str] = (),
) -> dict[str, np.ndarray]:
    """Numeric columns of a CSV file as float64 arrays.

    Args:
      required: columns that must be present.
      optional: columns read when present.
      min_rows: the fewest data rows that make sense for the use.
      increasing: a column that must increase strictly from row to row (time).
      nonnegative: columns whose values must be >= 0.

    Raises:
      DataFileError: the file is missing or empty, a column is missing, a cell is not a
        finite number, there are too few rows, or ``increasing`` does not increase.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: no such file")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = [(i, line) for i, line in enumerate(fh, 1) if line.strip() and not line.lstrip().startswith("#")]
    except UnicodeDecodeError as exc:
        raise DataFileError(f"{path}: not a text (UTF-8) CSV file: byte {exc.start} is {exc.object[exc.start : exc.start + 1]!r}") from None
    if not lines:
        raise DataFileError(f"{path}: no header line (the file is empty)")
    header_line, header = lines[0]
    names = [h.strip() for h in next(csv.reader([header]))]
    for col in required:
        if col not in names:
            raise DataFileError(f"{path}: line {header_line}: missing column {col!r} (found: {', '.join(names)})")
    wanted = [c for c in (*required, *optional) if c in names]
    index = {c: names.index(c) for c in wanted}
    data: dict[str, list[float]] = {c: [] for c in wanted}
    for line_no, line in lines[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(names):
            raise DataFileError(f"{path}: line {line_no}: {len(cells)} cells, the header has {len(names)}")
        for c in wanted:
            text = cells[index[c]].strip()
            try:
                value = float(text)
            except ValueError:
                raise DataFileError(f"{path}: line {line_no}, column {c!r}: {text!r} is not a number") from None
            if not math.isfinite(value):
                raise DataFileError(f"{path}: line {line_no}, column {c!r}: {text!r} is not finite")
            if c in nonnegative and value < 0:
                raise DataFileError(f"{path}: line {line_no}, column {c!r}: {text!r} must be >= 0")
            data[c].append(value)
    rows = len(lines) - 1
    if rows < min_rows:
        raise DataFileError(f"{path}: {rows} data rows, need at least {min_rows}")
    out = {c: np.asarray(v, dtype=np.float64) for c, v in data.items()}
    if increasing is not None:
        x = out[increasing]
        bad = np.flatnonzero(np.diff(x) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise DataFileError(
                f"{path}: line {lines[k + 1][0]}, column {increasing!r}: {x[k]:g} does not increase on the row before ({x[k - 1]:g})"
            )
    return out


def write_columns(path: str | Path, columns: dict[str, np.ndarray], comments: Sequence[str] = (), digits: int = 10) -> Path:
    """Write float columns as CSV with ``# `` comment lines first (atomically)."""
    names = list(columns)
    n = len(next(iter(columns.values())))
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf)
    w.writerow(names)
    for i in range(n):
        w.writerow([f"{float(columns[c][i]):.{digits}g}" for c in names])
    return atomic_write(Path(path), buf.getvalue())
