"""Access to the reference data shipped in ``taichi_sph/reference``.

The files are copied unchanged from their public sources (see ``reference/PROVENANCE.md``), so
the readers here adapt to their small differences in format (spaces after commas, headerless
files) instead of the files being normalised. Values are returned in the order stored: several
digitisations are not monotone in time, and sorting is left to the metric that needs it.
"""

import csv
import pathlib

import numpy as np

from ..io.run_folder import read_text
from ..io.reference_files import REFERENCE_DIR, reference_path  # noqa: F401 (re-exported)


def _read_rows(path: pathlib.Path) -> list[list[str]]:
    """Non-empty CSV rows of a file, each field stripped of surrounding spaces."""
    lines = read_text(path).splitlines()
    return [[field.strip() for field in row] for row in csv.reader(lines) if row]


def _column_index(header: list[str], column: str | int, path: pathlib.Path) -> int:
    """Position of a column given by header name or by position."""
    if isinstance(column, int):
        if not -len(header) <= column < len(header):
            raise IndexError(f"{path.name} has {len(header)} columns {header}; asked for {column}")
        return column
    if column not in header:
        raise KeyError(f"{path.name} has no column {column!r}; columns are {header}")
    return header.index(column)


def _to_float(rows: list[list[str]], index: int, path: pathlib.Path) -> np.ndarray:
    """One column of rows converted to float, naming the file and line on a bad value."""
    values = np.empty(len(rows))
    for k, row in enumerate(rows):
        try:
            values[k] = float(row[index])
        except (ValueError, IndexError) as error:
            raise ValueError(f"{path.name}: bad value in data row {k + 1}: {row}") from error
    return values


def load_series(
    relative: str | pathlib.PurePath,
    x_column: str | int | None = None,
    y_column: str | int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Read two columns of a reference CSV that has a header line.

    Columns are chosen by header name (spaces around names are ignored, as in jax-sph's
    ``x, y``) or by position; by default the first two columns. Rows are returned as stored,
    without sorting.
    """
    path = reference_path(relative)
    header, *rows = _read_rows(path)
    ix = _column_index(header, 0 if x_column is None else x_column, path)
    iy = _column_index(header, 1 if y_column is None else y_column, path)
    return _to_float(rows, ix, path), _to_float(rows, iy, path)


def load_points(relative: str | pathlib.PurePath) -> tuple[np.ndarray, np.ndarray]:
    """Read a headerless ``x,y`` reference file (the soil-collapse data) as arrays (x, y).

    Rows are returned as stored, without sorting.
    """
    path = reference_path(relative)
    rows = _read_rows(path)
    return _to_float(rows, 0, path), _to_float(rows, 1, path)
