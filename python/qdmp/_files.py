"""Every file qdmp writes goes through here: the C++ core's safe writer
replaces a regular (or new) file atomically, writes a terminal, /dev/null or
a pipe with a reader in place, and refuses anything else (a device, a
directory, a write-protected file) with an OSError that says why."""

import io
import os
from typing import Any, Callable, Union

import numpy as np

from . import _core

__all__ = ["write_bytes", "write_text", "write_with"]

PathLike = Union[str, os.PathLike]


def write_bytes(path: PathLike, data: bytes) -> None:
    _core.write_file(os.fspath(path), data)


def write_text(path: PathLike, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def write_with(path: PathLike, writer: Callable[[Any], None]) -> None:
    """Writes what `writer(buffer)` puts into a binary buffer (np.save, np.savetxt, savefig)."""
    buffer = io.BytesIO()
    writer(buffer)
    write_bytes(path, buffer.getvalue())


def save_array(path: PathLike, table: np.ndarray) -> None:
    write_with(path, lambda b: np.save(b, table))
