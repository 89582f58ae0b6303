"""Output files written whole or not at all: a temporary file beside the target, then a rename.

A reader (or a second run writing the same path) sees either the previous file or the
complete new one, never half of one: every output is written under a unique temporary
name in the target's folder and renamed into place with :func:`os.replace` (atomic on
one file system). If the writing fails or is interrupted, the temporary file is removed
and the previous file is left as it was.
"""

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from sim.errors import BadInput


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``.

    The temporary name is unique (two writers never share it), hidden (``.`` first) and
    keeps ``path``'s suffix (``np.savez`` and rerun look at it).

    Args:
        path: the file to write; its folder is created.

    Yields:
        The temporary file's path (it exists, empty).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes it private (0600)
        with open(temporary, "rb+") as handle:
            os.fsync(handle.fileno())  # the data is on disk before the name points at it
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`replacing`)."""
    with replacing(path) as temporary:
        temporary.write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`replacing`)."""
    write_bytes(path, text.encode("utf-8"))


def check_writable(path: Path) -> None:
    """Fail before simulating if an output file cannot be written."""
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise BadInput(f"output path {str(path)!r} is a directory")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = parent / f".{path.name}.probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise BadInput(f"cannot write {str(path)!r}: {err.strerror or err}") from None
