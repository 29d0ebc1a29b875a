"""Saving and loading trained DMPs: the versioned JSON model format of the C++
core (``cpp/include/qdmp/io/model_json.hpp``, described in ``docs/model-format.md``),
so that a model saved here runs unchanged in ``qdmp-rt`` or any C++ program.

``load`` rejects anything but a valid model with ``ValueError`` naming the
file and the field; ``save`` writes a temporary file beside the target and
renames it (through a symlink to its target, keeping an existing file's
permissions), so a failure never leaves a half-written model.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Union

from . import _core
from .dmp import CartesianDMP, OrientationDMP, PositionDMP, wrap
from .rhythmic import RhythmicCartesianDMP, RhythmicOrientationDMP, RhythmicPositionDMP

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "save", "load", "to_dict", "from_dict", "to_json", "from_json"]

FORMAT_NAME: str = _core.MODEL_FORMAT
FORMAT_VERSION: int = _core.MODEL_FORMAT_VERSION

AnyDMP = Union[OrientationDMP, PositionDMP, CartesianDMP, RhythmicPositionDMP, RhythmicOrientationDMP,
               RhythmicCartesianDMP]


def _checked(dmp: Any) -> Any:
    if not isinstance(dmp, (OrientationDMP, PositionDMP, CartesianDMP, RhythmicPositionDMP, RhythmicOrientationDMP,
                            RhythmicCartesianDMP)):
        raise ValueError(f"dmp: must be a qdmp DMP, got {type(dmp).__name__}")
    dmp._require_fitted()
    return dmp._core


def to_json(dmp: AnyDMP) -> str:
    """The model file's text of a trained DMP."""
    return _core.to_json(_checked(dmp))


def from_json(text: str, where: str = "model") -> AnyDMP:
    """The DMP of a model file's text; ValueError (naming ``where``) for anything else."""
    if not isinstance(text, str):
        raise ValueError(f"{where}: must be JSON text (str), got {type(text).__name__}")
    return wrap(_core.from_json(text, where))


def to_dict(dmp: AnyDMP) -> Dict[str, Any]:
    """The model as a JSON-ready dict (what :func:`save` writes)."""
    return json.loads(to_json(dmp))


def from_dict(d: Any, where: str = "model") -> AnyDMP:
    """Rebuilds a DMP from :func:`to_dict`'s output; ValueError on anything else."""
    try:
        text = json.dumps(d, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: is not JSON data ({exc})") from None
    return from_json(text, where)


def save(dmp: AnyDMP, path: Union[str, os.PathLike]) -> None:
    """Writes ``dmp`` to ``path`` as JSON: a regular or new file is replaced atomically, a terminal or pipe
    is written in place, anything else is refused (OSError; docs/model-format.md, Writing)."""
    _checked(dmp)
    dmp.save(path)


def load(path: Union[str, os.PathLike]) -> AnyDMP:
    """Reads a model written by ``save`` (or by C++): ValueError for a corrupt,
    truncated, oversized or unknown file, OSError when it cannot be read."""
    path = os.fspath(path)
    raw = _core.read_model_file(path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: is not a qdmp model file (not UTF-8 text: {exc})") from None
    return from_json(text, path)
