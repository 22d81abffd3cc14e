"""Reading and writing files safely: text checks, atomic replacement, inputs never written.

Every file kinecal reads goes through :func:`read_text` (or :func:`read_bytes`); every file it
writes through :func:`write_atomic`. Within :func:`protect_inputs` (one command-line run)
a file that was read is never written over.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ._errors import InputError

_inputs = None  # within protect_inputs: the real paths of the files read so far


def _real(path) -> str:
    return os.path.realpath(os.fspath(path))


@contextlib.contextmanager
def protect_inputs():
    """Within this block, :func:`write_atomic` refuses to write over a file that was read."""
    global _inputs
    saved, _inputs = _inputs, set()
    try:
        yield
    finally:
        _inputs = saved


def note_input(path) -> None:
    """Record ``path`` as an input of this run (done by :func:`read_bytes`)."""
    if _inputs is not None:
        _inputs.add(_real(path))


def read_bytes(path) -> bytes:
    """The bytes of a file; InputError if missing, a directory or unreadable."""
    from ._validate import check_readable
    check_readable(path)
    try:
        data = Path(path).read_bytes()
    except PermissionError:
        raise InputError(f"{path}: permission denied") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    note_input(path)
    return data


def read_text(path) -> str:
    """The text of a file; InputError if missing, a directory, empty, not UTF-8 or not text."""
    from ._validate import text_from_bytes
    return text_from_bytes(path, read_bytes(path))


def write_atomic(path, content, mode="w") -> None:
    """Write ``content`` to a temporary file beside ``path`` and rename it over ``path``.

    An interrupted or failed write leaves no partial file and an earlier ``path`` intact.
    ``mode`` is ``"w"`` (text, UTF-8) or ``"wb"`` (bytes).
    """
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"{path}: folder {directory} does not exist")
    if p.is_dir():
        raise InputError(f"{path}: is a directory; give a file name")
    if _inputs is not None and _real(p) in _inputs:
        raise InputError(f"{path}: is an input of this run; kinecal never writes over its input "
                         "(give another output file)")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=directory)
    except PermissionError:
        raise InputError(f"{path}: permission denied (cannot write in {directory})") from None
    try:
        with os.fdopen(fd, mode, **({"encoding": "utf-8"} if "b" not in mode else {})) as fh:
            fh.write(content)
            fh.flush()
            os.fsync(fh.fileno())
        if p.exists():  # keep the earlier file's permissions
            try:
                os.chmod(tmp, p.stat().st_mode & 0o7777)
            except OSError:
                pass
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, p)
        _sync_folder(directory)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, PermissionError):
            raise InputError(f"{path}: permission denied") from None
        if isinstance(exc, OSError):
            from ._errors import ComputationError
            raise ComputationError(f"{path}: cannot be written ({exc.strerror or exc}); "
                                   "an earlier file there is left as it was") from None
        raise


def sha256_file(path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _sync_folder(directory) -> None:
    """Make the rename itself durable (the folder's entry), where the system allows it."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
