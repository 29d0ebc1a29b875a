"""Saving and loading trained DMPs as versioned JSON (never pickle).

The file holds the format name and version, the kind of DMP, its gains,
formulation, gate, modulation, weights, tau, start and goal: everything
needed to roll out identically. ``load`` rejects anything else with
``ValueError``; ``save`` writes a temporary file and renames it, so a crash
never leaves a half-written model.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from typing import Any, Dict, Union

import numpy as np

from . import _core
from .dmp import _COUPLINGS, _FORMULATIONS, _GATES, _STOPS, CartesianDMP, OrientationDMP, PositionDMP, _name_of

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "save", "load", "to_dict", "from_dict"]

FORMAT_NAME = "qdmp-model"
FORMAT_VERSION = 1

AnyDMP = Union[OrientationDMP, PositionDMP, CartesianDMP]


def _common(dmp: Any) -> Dict[str, Any]:
    return {
        "n_kernels": dmp.n_kernels, "alpha_z": dmp.alpha_z, "beta_z": dmp.beta_z, "alpha_x": dmp.alpha_x,
        "gate": dmp.gate, "stop": dmp.stop, "stop_gain": dmp.stop_gain, "coupling": dmp.coupling,
        "coupling_gain": dmp.coupling_gain,
    }


def _orientation_part(model: Any) -> Dict[str, Any]:
    return {"tau": model.tau, "q0": np.asarray(model.q0).tolist(), "goal": np.asarray(model.goal).tolist(),
            "scaled": [bool(s) for s in np.asarray(model.scaled)], "weights": np.asarray(model.weights).tolist()}


def _position_part(model: Any) -> Dict[str, Any]:
    return {"tau": model.tau, "y0": np.asarray(model.y0).tolist(), "goal": np.asarray(model.goal).tolist(),
            "scaled": [bool(s) for s in np.asarray(model.scaled)], "weights": np.asarray(model.weights).tolist()}


def to_dict(dmp: AnyDMP) -> Dict[str, Any]:
    """The JSON-ready description of a trained DMP."""
    if not isinstance(dmp, (OrientationDMP, PositionDMP, CartesianDMP)):
        raise ValueError(f"dmp: must be a qdmp DMP, got {type(dmp).__name__}")
    dmp._require_fitted()
    out: Dict[str, Any] = {"format": FORMAT_NAME, "version": FORMAT_VERSION}
    out.update(_common(dmp))
    if isinstance(dmp, OrientationDMP):
        out.update(kind="orientation", formulation=dmp.formulation, **_orientation_part(dmp._core.model))
    elif isinstance(dmp, PositionDMP):
        out.update(kind="position", **_position_part(dmp._core.model))
    else:
        out.update(kind="cartesian", formulation=dmp.formulation,
                   position=_position_part(dmp._core.position_model),
                   orientation=_orientation_part(dmp._core.orientation_model))
    return out


def save(dmp: AnyDMP, path: Union[str, os.PathLike]) -> None:
    """Writes ``dmp`` to ``path`` as JSON, atomically."""
    text = json.dumps(to_dict(dmp), indent=1, allow_nan=False)
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".qdmp-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _get(d: Dict[str, Any], key: str, kind: type, where: str) -> Any:
    if key not in d:
        raise ValueError(f"{where}: missing field {key!r}")
    value = d[key]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"{where}: field {key!r} must be a finite number, got {value!r}")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where}: field {key!r} must be an integer, got {value!r}")
        return value
    if not isinstance(value, kind):
        raise ValueError(f"{where}: field {key!r} must be of type {kind.__name__}, got {type(value).__name__}")
    return value


def _array(d: Dict[str, Any], key: str, shape: tuple, where: str) -> np.ndarray:
    raw = _get(d, key, list, where)
    try:
        arr = np.array(raw, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: field {key!r} must be an array of numbers") from None
    if arr.shape != shape:
        raise ValueError(f"{where}: field {key!r} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: field {key!r} contains NaN or Inf")
    return arr


def _scaled(d: Dict[str, Any], size: int, where: str) -> np.ndarray:
    raw = _get(d, "scaled", list, where)
    if len(raw) != size or not all(isinstance(v, bool) for v in raw):
        raise ValueError(f"{where}: field 'scaled' must be a list of {size} booleans")
    return np.array(raw, dtype=bool)


def _fill_orientation(model: Any, d: Dict[str, Any], n_kernels: int, where: str) -> None:
    model.tau = _get(d, "tau", float, where)
    model.q0 = _array(d, "q0", (4,), where)
    model.goal = _array(d, "goal", (4,), where)
    model.scaled = _scaled(d, 3, where)
    model.weights = _array(d, "weights", (n_kernels, 3), where)


def _fill_position(model: Any, d: Dict[str, Any], n_kernels: int, where: str) -> None:
    model.tau = _get(d, "tau", float, where)
    y0 = _get(d, "y0", list, where)
    dims = len(y0)
    if dims < 1:
        raise ValueError(f"{where}: field 'y0' must not be empty")
    model.y0 = _array(d, "y0", (dims,), where)
    model.goal = _array(d, "goal", (dims,), where)
    model.scaled = _scaled(d, dims, where)
    model.weights = _array(d, "weights", (n_kernels, dims), where)


def from_dict(d: Any, where: str = "model") -> AnyDMP:
    """Rebuilds a DMP from :func:`to_dict`'s output; ValueError on anything else."""
    if not isinstance(d, dict):
        raise ValueError(f"{where}: must be a JSON object, got {type(d).__name__}")
    if d.get("format") != FORMAT_NAME:
        raise ValueError(f"{where}: not a qdmp model (format {d.get('format')!r}, expected {FORMAT_NAME!r})")
    version = d.get("version")
    if version != FORMAT_VERSION:
        raise ValueError(f"{where}: unknown format version {version!r} (this qdmp reads version {FORMAT_VERSION})")
    kind = _get(d, "kind", str, where)
    n_kernels = _get(d, "n_kernels", int, where)
    options = dict(n_kernels=n_kernels, alpha_z=_get(d, "alpha_z", float, where),
                   beta_z=_get(d, "beta_z", float, where), alpha_x=_get(d, "alpha_x", float, where),
                   gate=_get(d, "gate", str, where), stop=d.get("stop"), stop_gain=_get(d, "stop_gain", float, where),
                   coupling=d.get("coupling"), coupling_gain=_get(d, "coupling_gain", float, where))
    for key, table in (("gate", _GATES), ("stop", _STOPS), ("coupling", _COUPLINGS)):
        if options[key] not in table:
            raise ValueError(f"{where}: field {key!r} has unknown value {options[key]!r}")
    dmp: AnyDMP
    if kind == "orientation":
        formulation = _get(d, "formulation", str, where)
        if formulation not in _FORMULATIONS:
            raise ValueError(f"{where}: field 'formulation' has unknown value {formulation!r}")
        dmp = OrientationDMP(formulation=formulation, **options)
        model = dmp._core.model
        _fill_orientation(model, d, n_kernels, where)
        _restore(dmp, lambda: setattr(dmp._core, "model", model), where)
    elif kind == "position":
        dmp = PositionDMP(**options)
        model = dmp._core.model
        _fill_position(model, d, n_kernels, where)
        _restore(dmp, lambda: setattr(dmp._core, "model", model), where)
    elif kind == "cartesian":
        formulation = _get(d, "formulation", str, where)
        if formulation not in _FORMULATIONS:
            raise ValueError(f"{where}: field 'formulation' has unknown value {formulation!r}")
        dmp = CartesianDMP(formulation=formulation, **options)
        pm, om = _core.PositionModel(), _core.OrientationModel()
        for m, part in ((pm, "position"), (om, "orientation")):
            m.n_kernels = n_kernels
            m.gains = dmp._gains
            m.gate = dmp._gate
        om.formulation = dmp._formulation
        _fill_position(pm, _get(d, "position", dict, where), n_kernels, where + ".position")
        _fill_orientation(om, _get(d, "orientation", dict, where), n_kernels, where + ".orientation")
        _restore(dmp, lambda: dmp._core.set_models(pm, om), where)
    else:
        raise ValueError(f"{where}: field 'kind' has unknown value {kind!r}")
    return dmp


def _restore(dmp: AnyDMP, apply: Any, where: str) -> None:
    try:
        apply()
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    dmp._fitted = True


def load(path: Union[str, os.PathLike]) -> AnyDMP:
    """Reads a model written by ``save``; ValueError on a corrupt, truncated or unknown file."""
    path = os.fspath(path)
    try:
        with open(path, "r", encoding="utf-8") as f:
            d = json.load(f)
    except FileNotFoundError:
        raise
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"path: {path} is not a valid qdmp model file ({exc})") from None
    return from_dict(d, where=path)
