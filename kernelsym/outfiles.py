"""Output files: deterministic JSON text, atomic writes, output-path checks, generated files.

The one place that knows how the toolkit writes a file, used by the generated-code cache, the pair
loops, figures, the report and the CLIs:

* :func:`write_atomic` writes to a temporary name in the target's folder, flushes it to disk
  (``fsync``) and renames it over the target with :func:`os.replace`, so an interrupt or a crash
  never leaves a half-written file. A symlink is written *through* (its target is replaced, the
  link stays); a device or a FIFO (``/dev/stdout``, a named pipe) is written directly, never
  replaced (also a pipe: ``--json /dev/stdout | cat``, and this process's own stdout when it is
  a file, appended to, never replaced); a missing parent folder is an error, never created
  silently. The temporary name is ``.partial-<pid>-...``: one a killed process left is removed
  by the next run (:func:`kernelsym.orphans.reclaim`). The file keeps the
  permissions of the file it replaces, else gets the usual ones (0666 less the umask).
* :func:`check_target` says *before* any work whether a path can be written, so that a bad
  ``--json``/``--plot``/``--out`` fails in a second instead of after the computation;
  :func:`identity` says which file an output lands in, so that two outputs of one command are
  never the same file (``kernelsym.cli.common.check_outputs``).
* :func:`write_generated` and :func:`read_verified` are the writer and reader of generated source
  files named by a digest of their own text (``..._<sha256 prefix>.py``): a file whose text does
  not match its name (truncated, garbage, edited) is reported as absent, so it is regenerated,
  never imported.
"""

from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import re
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from kernelsym.errors import KernelError


def _clean(value):
    """JSON cannot hold NaN or infinity: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        return _clean(value.item())
    return value


def dumps(data) -> str:
    """Deterministic JSON text (keys in insertion order, no NaN: non-finite floats become null)."""
    return json.dumps(_clean(data), indent=2, allow_nan=False) + "\n"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _resolved(path: Path) -> Path:
    """The file a write to ``path`` lands in: a symlink's (final) target, else ``path`` itself."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (best effort: not every file system allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _std_stream(st: os.stat_result):
    """This process's stdout or stderr when ``st`` is the file it writes to (``/dev/stdout > file``), else None."""
    import sys

    for fd, stream in ((1, sys.stdout), (2, sys.stderr)):
        try:
            own = os.fstat(fd)
        except OSError:
            continue
        if (own.st_dev, own.st_ino) == (st.st_dev, st.st_ino):
            return fd, stream
    return None


def _write_direct(path: Path, st: os.stat_result, raw: bytes) -> None:
    """Write ``raw`` to a device, a FIFO, or this process's own stdout/stderr, without replacing anything."""
    std = _std_stream(st)
    if std is not None:  # /dev/stdout, /dev/fd/1 ...: append to the stream, after what it already holds
        fd, stream = std
        if stream is not None:
            stream.flush()
        view = memoryview(raw)
        while view:
            view = view[os.write(fd, view):]
        return
    with open(path, "wb") as fh:  # open() follows /proc/self/fd links to the pipe itself
        fh.write(raw)


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` so that an interrupt never leaves it half written.

    Raises :class:`OSError` (``FileNotFoundError`` for a missing parent folder, ``IsADirectoryError``
    for a folder) like :func:`open` does; the CLI turns it into a one-line error. A device, a FIFO,
    a pipe (``/dev/stdout | cat``) or this process's own stdout/stderr is written directly.
    """
    path = Path(path)
    raw = data if isinstance(data, bytes) else data.encode("utf-8")
    try:
        st = os.stat(path)  # follows symlinks, /dev/stdout -> /proc/self/fd/1 -> a pipe included
    except FileNotFoundError:
        st = None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
    if st is not None and (not stat.S_ISREG(st.st_mode) or _std_stream(st) is not None):
        _write_direct(path, st, raw)  # replacing a device, a FIFO or our own stdout would break it
        return
    target = _resolved(path)
    folder = target.parent
    if not folder.is_dir():
        raise FileNotFoundError(errno.ENOENT, "the folder does not exist (create it first)", str(folder))
    mode = stat.S_IMODE(st.st_mode) if st is not None else 0o666 & ~_umask()
    from kernelsym.orphans import stamped

    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f"{stamped('.partial-')}{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(folder)


def same_stream(path: str | Path, fd: int = 1) -> bool:
    """True when ``path`` is the file, pipe or terminal that file descriptor ``fd`` (stdout) writes to."""
    try:
        a, b = os.stat(path), os.fstat(fd)
    except (OSError, ValueError):
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def identity(path: str | Path | None) -> tuple:
    """What ``path`` names as an output: ``("file", dev, ino)`` when it exists (symlinks and
    ``/dev/stdout`` followed), else ``("path", real path)``; ``None`` (``--json -``) is stdout."""
    try:
        st = os.fstat(1) if path is None else os.stat(path)
        return ("file", st.st_dev, st.st_ino)
    except (OSError, ValueError):
        return ("path", os.path.realpath(path if path is not None else "/dev/stdout"))


def discards(path: str | Path) -> bool:
    """True for the null device (two outputs may both be sent there)."""
    try:
        a, b = os.stat(path), os.stat(os.devnull)
    except OSError:
        return False
    return stat.S_ISCHR(a.st_mode) and a.st_rdev == b.st_rdev


# -- checks before the work ---------------------------------------------------------------------

def _probe(folder: Path, what: str) -> None:
    """KernelError unless a file can be created in ``folder`` (tried: permission bits lie to root)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".kernelsym-probe-")
    except OSError as exc:
        raise KernelError(f"{what}: cannot write into the folder {str(folder)!r} ({exc.strerror or exc}): "
                          "give a writable place") from None
    os.close(fd)
    os.unlink(tmp)


def _existing_folder(folder: Path, what: str) -> None:
    if not folder.exists():
        raise KernelError(f"{what}: the folder {str(folder)!r} does not exist: create it first "
                          "(missing folders are not created silently)")
    if not folder.is_dir():
        raise KernelError(f"{what}: {str(folder)!r} is not a folder")


def check_target(path: str | Path, what: str, kind: str = "file", suffixes: tuple[str, ...] | None = None) -> Path:
    """Check that ``path`` can be written (``kind`` "file") or written into (``kind`` "dir"), before any work.

    ``what`` names the option in the message (e.g. ``"--plot 'out.xyz'"``); ``suffixes`` are the
    allowed extensions of a file (lower case, with the dot; ``""`` allows none). A file may be new (its folder must
    exist and be writable), an existing regular file (replaced atomically), a symlink (its target
    is checked) or a device/FIFO (written directly). A folder may exist (it must be writable) or
    be new (its parent must exist and be writable; it is created when the results are written).
    Returns the path; raises :class:`KernelError` with the reason otherwise.
    """
    path = Path(path)
    if str(path) == "" or "\0" in str(path):
        raise KernelError(f"{what}: give a file name")
    if kind == "file":
        if suffixes and path.suffix.lower() not in suffixes:
            named = [s for s in suffixes if s]
            bare = " (or no extension)" if "" in suffixes else ""
            raise KernelError(f"{what}: the file name must end in {' or '.join(named)}{bare}: "
                              "the extension says the format written")
        try:
            st = os.stat(path)  # follows symlinks and /dev/stdout -> /proc/self/fd/1 -> a pipe
        except OSError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise KernelError(f"{what} is a folder: give a file name")
        if st is not None and not stat.S_ISREG(st.st_mode):  # device, FIFO or pipe: written directly
            if not os.access(path, os.W_OK):
                raise KernelError(f"{what}: not writable")
            return path
        target = _resolved(path)
        if st is not None and not os.access(target, os.W_OK):
            raise KernelError(f"{what}: the file exists and is not writable")
        _existing_folder(target.parent, what)
        _probe(target.parent, what)
        return path
    if kind != "dir":
        raise ValueError(f"kind must be 'file' or 'dir', not {kind!r}")
    if path.exists():
        if not path.is_dir():
            raise KernelError(f"{what} is a file: give a folder")
        _probe(path, what)
        return path
    _existing_folder(path.parent if str(path.parent) else Path("."), what)
    _probe(path.parent, what)
    return path


def make_folder(path: str | Path) -> Path:
    """Create the output folder ``path`` (its parent must exist: nothing is created silently above it)."""
    path = Path(path)
    path.mkdir(exist_ok=True)
    return path


@contextmanager
def whole_folder(path: str | Path):
    """The folder to write ``path``'s files into, so that an interrupted command leaves no half-written folder.

    A folder that exists is written in place (each file atomic, :func:`write_atomic`). A new one is staged under
    a pid-stamped ``.partial-`` name beside it and renamed to ``path`` when the block ends; an exception (Ctrl-C
    included) removes the stage, and one a killed process left is removed by the next call
    (:func:`kernelsym.orphans.reclaim`)."""
    import shutil

    from kernelsym.orphans import reclaim, stamped

    path = Path(path)
    if path.is_dir():
        yield path
        return
    reclaim(path.parent)
    stage = path.parent / f"{stamped('.partial-')}{path.name}"
    stage.mkdir()
    try:
        yield stage
        os.rename(stage, path)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    _fsync_dir(path.parent)


# -- generated files ------------------------------------------------------------------------------

_DIGEST = re.compile(r"_([0-9a-f]{8,64})$")


def digest(text: str) -> str:
    """The SHA-256 hex digest of ``text`` (UTF-8): the key a generated file is named by."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def read_verified(path: str | Path) -> str | None:
    """The text of the generated file ``path`` if it matches the digest in its name (``stem_<hex>``), else None.

    None for a missing, unreadable, non-UTF-8, truncated or edited file: the caller regenerates it.
    """
    path = Path(path)
    found = _DIGEST.search(path.stem)
    if found is None:
        raise ValueError(f"{path.name}: a generated file is named '..._<hex digest>'")
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    return text if digest(text).startswith(found.group(1)) else None


def write_generated(path: str | Path, text: str) -> None:
    """Write the generated ``text`` to ``path`` (named ``stem_<digest prefix>``) unless it is already there intact.

    An intact file is never rewritten (numba's on-disk cache is keyed by the source file's time
    stamp); a damaged one is replaced atomically.
    """
    path = Path(path)
    if read_verified(path) == text:
        return
    write_atomic(path, text)
