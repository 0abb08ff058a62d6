"""Output files: checked before any work starts, written atomically.

Every command that writes a file calls :func:`check_output` while it validates its
input, so a bad path (missing folder, a directory, a read-only place, an unknown
suffix) is refused with a one-line error before a long computation, not after it.
Every writer goes through :func:`atomic_path` (or :func:`write_bytes` /
:func:`write_text`): the data go to a temporary file in the same folder, which is
renamed over the final name only when complete. A failed write (full disk, killed
process) therefore never leaves a truncated file under the final name, and the
temporary file is removed; the failure is raised as :class:`OutputError`, one line
naming the path and the cause.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from bimodal.errors import ConfigError

FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".jpg", ".jpeg", ".tif", ".tiff", ".webp",
                   ".eps", ".ps")
"""Figure formats the plotting commands accept (matplotlib's Agg, PDF, SVG, PS)."""


from bimodal.errors import OutputError  # noqa: E402


def describe_os_error(exc: BaseException) -> str:
    """The cause of an OS error in words (``No space left on device``), no traceback."""
    if isinstance(exc, OSError) and exc.errno is not None:
        return os.strerror(exc.errno)
    text = str(exc).strip()
    if "No space left" in text or "ENOSPC" in text:
        return os.strerror(errno.ENOSPC)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


_INPUTS: dict[str, str] | None = None
"""Files the current command has read (their real paths), each with what it was read as;
None while no command is tracking (the API: a script may load a map and save over it)."""


def track_inputs(on: bool = True) -> None:
    """Start a command's record of its inputs, empty (the CLI calls it for every command);
    ``on=False`` ends it (the command is done: its reads are no longer inputs)."""
    global _INPUTS
    _INPUTS = {} if on else None


def note_input(path: str | Path, what: str) -> None:
    """Record that the current command reads ``path`` (as ``what``: ``terrain.file``,
    ``--config``, ...), so that none of its outputs may replace it (:func:`refuse_input`).

    Every reader of a user's file calls it: a run written over its own terrain file, or a
    map over the map it was plotted from, would destroy the input.
    """
    if _INPUTS is None:
        return
    with contextlib.suppress(OSError, ValueError):
        _INPUTS.setdefault(os.path.realpath(path), what)
    with contextlib.suppress(OSError, ValueError):  # a hard link is another name of it
        st = os.stat(path)
        _INPUTS.setdefault(f"inode:{st.st_dev}:{st.st_ino}", what)


def check_input(path: str | Path, what: str, *, where: str | None = None,
                max_bytes: int | None = None, error: type[Exception] | None = None,
                hint: str = "give a file") -> Path:
    """Note ``path`` as an input of the command (:func:`note_input`) and refuse, before it is
    read, what cannot be read safely: a FIFO, a device or a socket (reading blocks forever,
    or never ends: ``/dev/zero``) and, with ``max_bytes``, a file larger than that. The one
    check every reader of a user's file makes (issue 22, class 9).

    ``what`` is what it is read as (``terrain.file``, ``--config``, ``run``), ``where`` how
    the message names it (default ``what 'path'``); ``error`` is the exception raised
    (default :class:`~bimodal.errors.InputFileError`). A missing file or a folder is left to
    the reader, which says so in its own words.
    """
    from bimodal.errors import InputFileError

    err = error or InputFileError
    p = Path(path)
    where = where or f"{what} {str(p)!r}"
    note_input(p, what)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return p   # missing: the reader says so in its own words
    except (OSError, ValueError) as exc:   # a name too long, a loop of links, a NUL byte
        raise err(f"{where} cannot be read: {describe_os_error(exc)}") from None
    if stat.S_ISDIR(st.st_mode):
        return p
    if not stat.S_ISREG(st.st_mode):
        raise err(f"{where} is not a regular file (a FIFO, a device or a socket): {hint}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise err(f"{where} is {st.st_size} bytes: at most {max_bytes} bytes are read"
                  f" ({max_bytes / 2**20:g} MiB)")
    return p


def forget_input(path: str | Path) -> None:
    """Undo :func:`note_input` for a file read only to decide whether to replace it (a map's
    fingerprint before ``--overwrite``, an unreadable cache before its rebuild)."""
    if _INPUTS is None:
        return
    with contextlib.suppress(OSError, ValueError):
        _INPUTS.pop(os.path.realpath(path), None)
        st = os.stat(path)
        _INPUTS.pop(f"inode:{st.st_dev}:{st.st_ino}", None)


def refuse_input(path: str | Path, option: str = "--out") -> None:
    """ConfigError if ``path`` (resolved: links, ``..``; or a hard link: the same inode) is
    a file this process reads."""
    what = None
    if _INPUTS is None:
        return
    with contextlib.suppress(OSError, ValueError):  # ConfigError is a ValueError: raised below
        what = _INPUTS.get(os.path.realpath(path))
    if what is None:
        with contextlib.suppress(OSError, ValueError):  # a hard link to an input
            st = os.stat(path)
            what = _INPUTS.get(f"inode:{st.st_dev}:{st.st_ino}")
    if what is not None:
        raise ConfigError(f"{option} {str(path)!r} is an input of this command ({what}):"
                          " writing it would destroy it; choose another name")


def check_output(path: str | Path, option: str = "--out", suffixes: Iterable[str] | None = None,
                 *, directory: bool = False) -> Path:
    """Refuse an output path that cannot be written, before any work is done.

    Parameters
    ----------
    path : str or Path
        The file (or, with ``directory``, the folder) to be written.
    option : str
        The option that gave it, for the message.
    suffixes : iterable of str, optional
        Allowed suffixes (``.nc``, ...); None allows any.
    directory : bool
        The output is a folder (created if missing, parents must exist), not a file.

    Raises
    ------
    ConfigError
        Naming the option, the path and what is wrong with it.
    """
    p = Path(path)
    where = f"{option} {str(p)!r}"
    refuse_input(p, option)
    allowed = tuple(suffixes) if suffixes is not None else ()
    if allowed and p.suffix.lower() not in allowed:
        raise ConfigError(f"{where}: the suffix must be {_or(allowed)}")
    # first: a name beyond the file system's limit makes even is_dir() raise ENAMETOOLONG
    check_name(p, where, extra=0 if directory else TEMP_EXTRA)
    if directory:
        if p.exists() and not p.is_dir():
            raise ConfigError(f"{where} is a file, not a folder: give a folder")
        folder = p if p.is_dir() else p.parent
    else:
        if p.is_dir() and p.suffix.lower() != ".zarr":
            example = p / ("out" + (allowed[0] if allowed else ""))
            raise ConfigError(f"{where} is a folder: give a file name, e.g. {str(example)!r}")
        if p.exists() and p.suffix.lower() == ".zarr" and not p.is_dir():
            raise ConfigError(f"{where} exists and is not a zarr folder")
        folder = p.parent
    folder = folder if str(folder) else Path(".")
    if not folder.exists():
        raise ConfigError(f"{where}: the folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise ConfigError(f"{where}: {str(folder)!r} is not a folder")
    _probe_writable(folder, where)
    return p


@contextlib.contextmanager
def made_folder(path: str | Path, *, parents: bool = False) -> Iterator[Path]:
    """Create the output folder ``path`` (if missing) for the block's writes; if the block
    fails and this call created the folder, remove it again when it is still empty (a full
    disk or a Ctrl-C then leaves nothing behind, not an empty folder under the final name).
    Files the block finished are whole (each written atomically) and are kept."""
    p = Path(path)
    created = not p.exists()
    try:
        p.mkdir(parents=parents, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder {str(p)!r}:"
                          f" {describe_os_error(exc)}") from None
    try:
        yield p
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                p.rmdir()  # only if empty
        raise


@contextlib.contextmanager
def all_or_none(*paths: str | Path) -> Iterator[None]:
    """Outputs that belong together (a plan's JSON and its figure): if the block fails, the
    ones it already wrote are removed again, so that no half of a pair is left to be taken
    for the whole (each file is written atomically; this makes the pair so)."""
    def ident(p: Path) -> tuple[int, int] | None:
        try:
            st = os.stat(p)
        except OSError:
            return None
        return (st.st_ino, st.st_mtime_ns)

    ps = [Path(p) for p in paths]
    before = {p: ident(p) for p in ps}
    try:
        yield
    except BaseException:
        for p in ps:
            now = ident(p)
            if now is not None and now != before[p]:
                with contextlib.suppress(OSError):
                    p.unlink()
        raise


TEMP_EXTRA = len(".") + len(".") + 8 + len(".tmp")
"""Characters the temporary name of :func:`atomic_path` adds to the final name."""


def name_max(folder: Path) -> int:
    """Longest file name the folder's file system takes (255 on most)."""
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def check_name(path: str | Path, where: str | None = None, extra: int = TEMP_EXTRA) -> None:
    """ConfigError if ``path``'s name, or the temporary name it is written through (``extra``
    characters longer), is too long for its file system: found before the work, not by the
    write after it (ENAMETOOLONG)."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    limit = name_max(folder)
    n = len(os.fsencode(p.name))
    if n + extra > limit:
        where = where or f"output {str(p)!r}"
        raise ConfigError(f"{where}: the file name is too long ({n} bytes; at most"
                          f" {limit - extra} here, as it is written through a temporary name"
                          f" {extra} bytes longer): choose a shorter name")


def _or(items: tuple[str, ...]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]


def _probe_writable(folder: Path, where: str) -> None:
    # os.access says yes to root on a read-only mount: creating a file is the real test
    try:
        fd, name = tempfile.mkstemp(prefix=".bimodal-probe-", dir=folder)
    except OSError as exc:
        raise ConfigError(f"{where}: cannot write in the folder {str(folder)!r}"
                          f" ({describe_os_error(exc)})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def _umask() -> int:
    # read without changing it for long; only the process's own files are affected
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _temp_name(p: Path) -> Path:
    # same folder (so the rename is atomic), same suffix (writers pick the format by it)
    fd, name = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=".tmp" + p.suffix, dir=p.parent)
    try:
        # mkstemp makes it private (0600); the final file gets the usual permissions
        os.fchmod(fd, 0o666 & ~_umask())
    finally:
        os.close(fd)
    return Path(name)


def _remove(p: Path) -> None:
    with contextlib.suppress(OSError):
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


@contextlib.contextmanager
def atomic_path(path: str | Path, *, is_dir: bool = False) -> Iterator[Path]:
    """A temporary path to write ``path`` through; renamed to ``path`` on success.

    On any exception the temporary file is removed; an ``OSError`` (full disk,
    permission, ...) is re-raised as :class:`OutputError` naming ``path``. With
    ``is_dir`` (zarr stores) the temporary path is a folder name not yet created.
    """
    p = Path(path)
    try:
        refuse_input(p, "output")  # the last net: an input noted after the path was checked
    except ConfigError as exc:
        raise OutputError(str(exc)) from None
    try:
        tmp = _temp_name(p)
    except OSError as exc:
        raise OutputError(f"cannot write {str(p)!r}: {describe_os_error(exc)}") from None
    if is_dir:
        tmp.unlink()
    try:
        yield tmp
        if is_dir and p.is_dir():
            _remove(p)
        os.replace(tmp, p)
    except OutputError:
        _remove(tmp)
        raise
    except OSError as exc:
        _remove(tmp)
        raise OutputError(f"cannot write {str(p)!r}: {describe_os_error(exc)}") from None
    except BaseException:
        _remove(tmp)
        raise


def write_bytes(path: str | Path, data: bytes | memoryview) -> Path:
    """Write ``data`` to ``path`` atomically (flushed and fsynced before the rename)."""
    p = Path(path)
    with atomic_path(p) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    return p


def plain_json(o):
    """Plain JSON values: NaN and infinities become None, numpy scalars Python ones, dict keys
    strings (so ``json.dumps`` writes standard JSON)."""
    if type(o).__module__ == "numpy" and hasattr(o, "item"):
        o = o.item()
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {str(k): plain_json(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [plain_json(v) for v in o]
    return o


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def save_figure(fig, path: str | Path, **kwargs) -> Path:
    """``fig.savefig`` through a temporary file (format from the final suffix)."""
    p = Path(path)
    fmt = kwargs.pop("format", None) or (p.suffix[1:].lower() or None)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return p
