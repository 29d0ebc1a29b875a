"""Demos from MATLAB ``.mat`` files (v5 up to v7.2, read with scipy.io.loadmat).

A recording is found by its variables' names, at the top level or as the
fields of a struct (``rec.t``, ``rec.quat``): a time vector (``t``, ``time``,
``stamp``, ...), the quaternions ``[w, x, y, z]`` as one N x 4 (or 4 x N)
matrix (``q``, ``quat``, ``quaternion``, ``orientation``, ...) or as vectors
``qw, qx, qy, qz``, and optionally the positions as an N x 3 (or 3 x N)
matrix (``p``, ``pos``, ``position``, ``xyz``, ...) or vectors ``x, y, z``.
A file holding one N x 5 or N x 8 matrix and nothing else is read in the
NPY layouts.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ._columns import column as _column, normalised as _normalised

__all__ = ["read_mat", "QUATERNION_NAMES", "POSITION_NAMES"]

QUATERNION_NAMES = ("q", "quat", "quats", "quaternion", "quaternions", "orientation", "orientations", "ori",
                    "rotation", "rot")
POSITION_NAMES = ("p", "pos", "position", "positions", "xyz", "translation", "trans", "trajectory")


def _variables(path: str) -> Dict[str, np.ndarray]:
    """Every numeric array of the file by name; a struct's fields as ``struct.field``."""
    try:
        from scipy.io import loadmat
    except ImportError:
        raise ImportError(f"{path}: MATLAB files are read with scipy: pip install 'qdmp[mat]'") from None
    try:
        contents = loadmat(path)
    except NotImplementedError:
        raise ValueError(f"{path}: is a MATLAB v7.3 (HDF5) file, which scipy cannot read: save it with "
                         "save(..., '-v7') in MATLAB, or export a CSV") from None
    except Exception as exc:  # scipy raises ValueError, TypeError or its own MatReadError on a damaged file
        raise ValueError(f"{path}: cannot be read as a MATLAB .mat file ({type(exc).__name__}: {exc})") from None
    found: Dict[str, np.ndarray] = {}

    def add(name: str, value: Any) -> None:
        if isinstance(value, np.ndarray) and value.dtype.names and value.size == 1:
            for fieldname in value.dtype.names:
                add(f"{name}.{fieldname}", value[fieldname].item() if value[fieldname].size == 1 else value[fieldname])
        elif isinstance(value, np.ndarray) and value.dtype.kind in "iuf" and value.size > 1:
            found[name] = value.astype(np.float64)

    for name, value in contents.items():
        if not name.startswith("__"):
            add(name, value)
    return found


def _leaf(name: str) -> str:
    return _normalised(name.rsplit(".", 1)[-1])


def _as_rows(name: str, value: np.ndarray, n: int, width: int, path: str) -> np.ndarray:
    """``value`` as (n, width), from n x width or width x n."""
    if value.ndim == 2 and value.shape == (n, width):
        return value
    if value.ndim == 2 and value.shape == (width, n):
        return value.T
    raise ValueError(f"{path}: {name} has shape {value.shape}, expected {n} x {width} or {width} x {n} to match "
                     f"the {n} time stamps")


Columns = Tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]


def read_mat(path: str, time_column: Optional[str]) -> Tuple[Optional[np.ndarray], Optional[Columns], List[str]]:
    """The recording in ``path``: ``(table, None, [])`` for a single N x 5 or N x 8 matrix (the NPY layouts),
    else ``(None, (t, q, y), ignored)`` with y None without positions; ValueError naming what is missing."""
    variables = _variables(path)
    if not variables:
        raise ValueError(f"{path}: holds no numeric variables")
    vectors = {k: v.ravel() for k, v in variables.items() if v.ndim == 2 and min(v.shape) == 1}
    if time_column is not None:
        if time_column not in vectors:
            raise ValueError(f"time_column: {time_column!r} is not a time vector of {path} (its variables: "
                             f"{', '.join(variables)})")
        times = [time_column]
    else:
        times = [k for k in vectors if _column(_leaf(k)) == "t"]
    if not times:
        matrices = [v for v in variables.values() if v.ndim == 2 and min(v.shape) > 1]
        if len(variables) == 1 and len(matrices) == 1:
            table = matrices[0]
            return (table if table.shape[1] in (5, 8) or table.shape[0] not in (5, 8) else table.T), None, []
        raise ValueError(f"{path}: no time vector among its variables ({', '.join(variables)}): name it t or time, "
                         "or give time_column= (the CLI's --time-column)")
    if len(times) > 1:
        raise ValueError(f"{path}: {' and '.join(times)} are both time vectors: pick one with time_column= "
                         "(the CLI's --time-column)")
    t = vectors[times[0]]
    n = t.size
    used = {times[0]}
    q, q_name = _block(variables, vectors, n, QUATERNION_NAMES, ("qw", "qx", "qy", "qz"), 4, path, used)
    if q is None:
        raise ValueError(f"{path}: no quaternions among its variables ({', '.join(variables)}): an N x 4 matrix "
                         f"[w, x, y, z] named one of {', '.join(QUATERNION_NAMES)}, or vectors qw, qx, qy, qz")
    y, _ = _block(variables, vectors, n, POSITION_NAMES, ("x", "y", "z"), 3, path, used)
    ignored = [k for k in variables if k not in used]
    return None, (t, q, y), ignored


def _block(variables: Dict[str, np.ndarray], vectors: Dict[str, np.ndarray], n: int, matrix_names: Tuple[str, ...],
           columns: Tuple[str, ...], width: int, path: str, used: set) -> Tuple[Optional[np.ndarray], str]:
    """The (n, width) block of one matrix named one of ``matrix_names``, or of the vectors ``columns``."""
    matrices = [k for k, v in variables.items() if _leaf(k) in matrix_names and k not in vectors and width in v.shape]
    if len(matrices) > 1:
        raise ValueError(f"{path}: {' and '.join(matrices)} could both be the {'/'.join(columns)} data: keep one")
    if matrices:
        used.add(matrices[0])
        return _as_rows(matrices[0], variables[matrices[0]], n, width, path), matrices[0]
    found: List[str] = []
    for column in columns:
        names = [k for k in vectors if k not in used and _column(_leaf(k)) == column and vectors[k].size == n]
        if names:
            found.append(names[0])
    if len(found) != width:
        return None, ""
    used.update(found)
    return np.column_stack([vectors[k] for k in found]), ",".join(found)
