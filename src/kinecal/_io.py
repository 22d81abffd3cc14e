"""Reading and writing files safely: text checks, atomic replacement."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ._errors import InputError


def read_text(path) -> str:
    """The text of a file; InputError if missing, a directory, empty or not text."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{path}: no such file")
    if p.is_dir():
        raise InputError(f"{path}: is a directory, not a file")
    data = p.read_bytes()
    if not data.strip():
        raise InputError(f"{path}: the file is empty")
    if b"\x00" in data[:65536]:
        raise InputError(f"{path}: not a text file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        try:
            text = data.decode("latin-1")
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes any byte
            raise InputError(f"{path}: not a text file") from None
    return text


def write_atomic(path, content, mode="w") -> None:
    """Write ``content`` to a temporary file beside ``path`` and rename it over ``path``.

    An interrupted or failed write leaves no partial file and an earlier ``path`` intact.
    """
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    if not directory.exists():
        raise InputError(f"{path}: folder {directory} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, mode) as fh:
            fh.write(content)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def sha256_file(path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
