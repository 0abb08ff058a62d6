"""Durable, append-only record of finished cells, so a sweep can resume after a crash.

The checkpoint is a JSON-lines file (``map.nc.checkpoint.jsonl`` beside ``map.nc``):

- line 1, the header: ``{"format": "bimodal-sweep-checkpoint", "format_version": 1,
  "fingerprint": ..., "grid": [...], "config": "<TOML>", "policy": {...}, ...}``;
- then one line per finished cell: the cell's record (see :mod:`bimodal.sweep.cell`)
  with ``flat`` (C-order cell number) and ``index`` (one index per axis).

Each line is written whole, flushed and fsynced before the next cell is counted as
done, so after a crash, SIGKILL or power cut the file holds every cell reported
finished; a torn last line (killed mid-write) is dropped on resume. The fingerprint
(SHA-256 of grid, base config, duration policy, package version, the core's sources and
the contents of every input file the config names, such as ``terrain.file``)
must match for ``resume``; otherwise the checkpoint belongs to another sweep and is refused. Only
the sweep's own process writes the file, under an exclusive ``flock``, so two sweeps
cannot append to one checkpoint.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

FORMAT = "bimodal-sweep-checkpoint"


FORMAT_VERSION = 1


from bimodal.errors import CheckpointError  # noqa: E402


def fingerprint(header: dict[str, Any]) -> str:
    """SHA-256 of the parts of a header that define the sweep."""
    key = {k: header[k] for k in ("grid", "config", "policy", "bimodal_version")}
    if "core" in header:  # the kernels' sources (headers before it had none)
        key["core"] = header["core"]
    if header.get("inputs"):  # the contents of the files the config names
        key["inputs"] = header["inputs"]
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()


def release_and_close(fh: Any) -> None:
    """Release a checkpoint file's ``flock`` and close it (None: nothing open); returns None."""
    if fh is not None:
        with contextlib.suppress(OSError):
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
        # close flushes what a failed write left in the buffer: that fails again (a full
        # disk) and must not hide the error the sweep is reporting; every record that
        # counts was flushed and fsynced when it was appended
        with contextlib.suppress(OSError):
            fh.close()
    return None


def read_durable_lines(path: str | Path) -> list[dict[str, Any]]:
    """The records of a JSON-lines file of :func:`write_durable_line` after its header line
    (none if the file does not exist); a torn last line (killed mid-write) is dropped."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    for line in p.read_text().splitlines()[1:]:
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:   # a torn last line
            break
    return out


def write_durable_line(fh: Any, obj: dict[str, Any]) -> None:
    """Append ``obj`` as one JSON line to the binary file ``fh``: one write of the whole line,
    then flush and fsync, so a record counts only once it is durable."""
    fh.write((json.dumps(obj, allow_nan=True) + "\n").encode())
    fh.flush()
    os.fsync(fh.fileno())


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's contents, or a word when it cannot be read (``missing``,
    ``not a regular file``: the sweep's cells will say why)."""
    p = Path(path)
    try:
        if not p.is_file():
            return "missing" if not p.exists() else "not a regular file"
        h = hashlib.sha256()
        with open(p, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        return h.hexdigest()
    except OSError as exc:
        return f"unreadable ({exc.strerror})"


def input_digests(config: Any, grid_json: list[dict[str, Any]]) -> dict[str, str]:
    """``"KEY = PATH"`` -> :func:`file_digest` of every input file of a sweep: each file
    field (``terrain.file``) of the base config and every value of a grid axis over one.

    In the fingerprint, so that a file edited between a sweep's interruption and its
    resume refuses the resume: the cells before and after would use different inputs.
    """
    from .grid import field_meta

    files: dict[str, str] = {}
    for section, table in config.to_dict().items():
        for name, value in table.items():
            key = f"{section}.{name}"
            if isinstance(value, str) and value and field_meta(key).get("kind") == "str":
                files[f"{key} = {value}"] = file_digest(value)
    for axis in grid_json:
        key = axis.get("key", "")
        if field_meta(key).get("kind") == "str":
            for value in axis.get("values", []):
                if isinstance(value, str) and value:
                    files[f"{key} = {value}"] = file_digest(value)
    return files


class InputWatch:
    """The sweep's input files as they were when it started (:func:`input_digests`), checked
    again before each finished cell is kept: the cells read their files as they run, so an
    edit during an uninterrupted sweep would give cells on two grounds (issue 22, class 4).
    A file's size and modification time are compared first; it is hashed again only when
    they changed."""

    def __init__(self, digests: dict[str, str]):
        self.digests = dict(digests)
        self._stat = {k: self._sig(k) for k in self.digests}

    @staticmethod
    def _sig(label: str) -> tuple[int, int] | None:
        try:
            st = os.stat(label.split(" = ", 1)[1])
        except (OSError, IndexError):
            return None
        return (st.st_size, st.st_mtime_ns)

    def changed(self) -> str | None:
        """``"KEY = PATH"`` of the first input whose contents changed, else None."""
        for label, digest in self.digests.items():
            sig = self._sig(label)
            if sig == self._stat[label]:
                continue
            if file_digest(label.split(" = ", 1)[1]) != digest:
                return label
            self._stat[label] = sig   # touched, same contents
        return None


def make_header(grid_json: list[dict[str, Any]], config_toml: str, policy: dict[str, Any],
                version: str, shape: tuple[int, ...],
                inputs: dict[str, str] | None = None) -> dict[str, Any]:
    """Header of a new checkpoint (fingerprint included); ``inputs`` from
    :func:`input_digests`."""
    h: dict[str, Any] = {"format": FORMAT, "format_version": FORMAT_VERSION,
                         "bimodal_version": version, "grid": grid_json, "config": config_toml,
                         "policy": policy, "shape": list(shape)}
    if inputs:
        h["inputs"] = dict(inputs)
    from bimodal.core import source_digest

    h["core"] = source_digest()  # changed kernels, new cells: a resume must not mix them
    h["fingerprint"] = fingerprint(h)
    return h


def _differences(old: dict[str, Any], new: dict[str, Any]) -> str:
    """What makes two headers' sweeps differ, in words."""
    from bimodal.model.config_io import from_toml

    parts = []
    if old.get("grid") != new["grid"]:
        o = {a["name"]: a["values"] for a in old.get("grid", [])}
        n = {a["name"]: a["values"] for a in new["grid"]}
        if list(o) != list(n):
            parts.append(f"grid axes {list(o)} vs {list(n)}")
        else:
            parts.append("grid values of " + ", ".join(k for k in n if o[k] != n[k]))
    if old.get("config") != new["config"]:
        try:
            a, b = (from_toml(t).to_dict() for t in (old["config"], new["config"]))
            keys = [f"{s}.{k}" for s in b for k in b[s] if a.get(s, {}).get(k) != b[s][k]]
            parts.append("base config at " + ", ".join(keys[:8]) + (" ..." if len(keys) > 8
                                                                      else ""))
        except Exception:  # an unreadable old config is a difference in itself
            parts.append("base config")
    if old.get("policy") != new["policy"]:
        parts.append(f"duration policy {old.get('policy')} vs {new['policy']}")
    if old.get("bimodal_version") != new["bimodal_version"]:
        parts.append(f"bimodal version {old.get('bimodal_version')} vs"
                     f" {new['bimodal_version']}")
    if (old.get("inputs") or {}) != (new.get("inputs") or {}):
        o, n = old.get("inputs") or {}, new.get("inputs") or {}
        changed = [k for k in {**o, **n} if o.get(k) != n.get(k)]
        parts.append("the contents of " + ", ".join(changed[:4])
                     + (" ..." if len(changed) > 4 else "")
                     + " (an input file changed since the checkpoint was written)")
    if old.get("core") != new.get("core"):
        parts.append("the compiled core's sources (the kernels changed since it was written)")
    return "; ".join(parts) or "fingerprint"


class Checkpoint:
    """An open checkpoint file: the finished records, and :meth:`append` for new ones.

    Use :meth:`open`; close with :meth:`close` (or as a context manager).
    """

    def __init__(self, path: Path, header: dict[str, Any], records: dict[int, dict[str, Any]],
                 fh: Any):
        self.path = path
        self.header = header
        self.records = records
        self._fh = fh

    # --- opening ---------------------------------------------------------------
    @classmethod
    def open(cls, path: str | Path, header: dict[str, Any], *, resume: bool = False,
             overwrite: bool = False,
             rods: Callable[[int], int] | None = None) -> Checkpoint:
        """Create a checkpoint, or reopen it to resume.

        Parameters
        ----------
        path : str or Path
            Checkpoint file.
        header : dict
            From :func:`make_header` for the sweep about to run.
        resume : bool
            Reuse the finished cells of an existing checkpoint of the same sweep.
        overwrite : bool
            Discard an existing checkpoint.
        rods : callable, optional
            Cell number -> the cell's rod count; each record's per-rod lists are checked
            against it (None: only that they are lists of numbers).

        Raises
        ------
        CheckpointError
            The file exists and neither flag is set; it belongs to another sweep; it is
            locked by a running sweep; or it is corrupt.
        """
        p = Path(path)
        if not p.parent.is_dir():
            raise CheckpointError(f"checkpoint {p}: its folder {p.parent} does not exist:"
                                  " create it or choose another path")
        if p.exists() and not p.is_file():
            raise CheckpointError(f"checkpoint {p} is not a file: remove it or choose another"
                                  " --out")
        if p.exists() and not (resume or overwrite):
            data = p.read_bytes()
            if data.strip():
                # say what can work: --resume only for a readable checkpoint of this sweep
                old, records, _ = cls._parse(p, data, rods)
                if old.get("fingerprint") != header["fingerprint"]:
                    raise CheckpointError(
                        f"a checkpoint of a different sweep exists: {p}"
                        f" ({_differences(old, header)}); pass --overwrite to discard it, or"
                        " choose another --out")
                if records:
                    n = math.prod(header.get("shape", []))
                    raise CheckpointError(
                        f"a checkpoint of this sweep exists with {len(records)} of {n} cells"
                        f" done: {p}; pass --resume to finish it, or --overwrite to start"
                        " again")
            overwrite = True  # it holds no finished cell: nothing to lose
        try:
            fh = open(p, "a+b")  # noqa: SIM115 - kept open for appends; closed by close()
        except OSError as exc:
            from bimodal.util.outputs import describe_os_error

            raise CheckpointError(f"checkpoint {p}: cannot open it for writing"
                                  f" ({describe_os_error(exc)}): choose another --out")\
                from None
        try:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise CheckpointError(f"checkpoint {p} is in use by another running sweep")\
                    from None
            fh.seek(0)
            data = fh.read()
            if overwrite or not data.strip():
                records: dict[int, dict[str, Any]] = {}
                fh.truncate(0)
                cls._write_line(fh, header)
                _fsync_dir(p.parent)
            else:
                old, records, good = cls._parse(p, data, rods)
                if old.get("fingerprint") != header["fingerprint"]:
                    raise CheckpointError(
                        f"checkpoint {p} belongs to a different sweep"
                        f" ({_differences(old, header)}); refusing to resume. Delete it, or"
                        " pass --overwrite to start again")
                if good != len(data):
                    # drop a torn last line so the next record starts on a fresh line
                    fh.truncate(good)
                    os.fsync(fh.fileno())
            fh.seek(0, os.SEEK_END)
            return cls(p, header, records, fh)
        except BaseException:
            fh.close()
            raise

    @staticmethod
    def _parse(p: Path, data: bytes, rods: Callable[[int], int] | None = None,
               ) -> tuple[dict[str, Any], dict[int, dict[str, Any]], int]:
        """Header, records by cell and the byte length of the intact lines."""
        lines = data.split(b"\n")
        # the last piece lacks its newline: torn by a kill mid-write (or empty)
        complete, tail = lines[:-1], lines[-1]
        good = len(data) - len(tail)
        fix = "delete it, or pass --overwrite to start the sweep again"
        try:
            header = json.loads(complete[0])
        except (IndexError, ValueError, RecursionError):  # JSONDecodeError, binary, too deep
            raise CheckpointError(f"checkpoint {p} has no readable header (not a bimodal"
                                  f" sweep checkpoint, or damaged): {fix}") from None
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise CheckpointError(f"{p} is not a bimodal sweep checkpoint: {fix}")
        try:
            shape = tuple(int(v) for v in header["shape"])
            n_cells = math.prod(shape)
        except (KeyError, TypeError, ValueError, OverflowError):
            raise CheckpointError(f"checkpoint {p} has a damaged header (no grid shape):"
                                  f" {fix}") from None
        records: dict[int, dict[str, Any]] = {}
        for n, line in enumerate(complete[1:], start=2):
            try:
                rec = json.loads(line)
            except (ValueError, RecursionError):   # not JSON, or nested beyond the parser
                raise CheckpointError(f"checkpoint {p} line {n} is corrupt (not JSON): {fix}")\
                    from None
            problem = check_record(rec, n_cells, shape, rods)
            if problem:
                raise CheckpointError(f"checkpoint {p} line {n}: {problem}: the checkpoint is"
                                      f" damaged; {fix}")
            # one record per cell is written; should a duplicate ever appear, the first (the
            # one reported finished) wins, but only if it says the same (a cell computed
            # twice differs in its wall-clock time alone): else which one is the data?
            first = records.setdefault(rec["flat"], rec)
            if first is not rec and _without_clock(first) != _without_clock(rec):
                raise CheckpointError(f"checkpoint {p} line {n}: cell {rec['flat']} is recorded"
                                      " a second time with other data: the checkpoint is"
                                      f" damaged; {fix}")
        return header, records, good

    # --- writing ---------------------------------------------------------------
    @staticmethod
    def _write_line(fh: Any, obj: dict[str, Any]) -> None:
        write_durable_line(fh, obj)

    def append(self, record: dict[str, Any]) -> None:
        """Write one finished cell's record durably (flushed and fsynced).

        Raises
        ------
        CheckpointError
            The write failed (a full disk, a lost mount): one line naming the file and the
            cause; the records before it are kept (a torn line is dropped on resume).
        """
        try:
            self._write_line(self._fh, record)
        except OSError as exc:
            from bimodal.util.outputs import describe_os_error

            raise CheckpointError(
                f"cannot write checkpoint {self.path}: {describe_os_error(exc)}; the"
                f" {len(self.records)} cells finished before are kept in it: once the cause"
                " is fixed, run the same command with --resume to compute the rest")\
                from None
        self.records.setdefault(int(record["flat"]), record)

    def close(self) -> None:
        """Release the lock and close the file."""
        self._fh = release_and_close(self._fh)

    def __enter__(self) -> Checkpoint:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _without_clock(rec: dict[str, Any]) -> str:
    return json.dumps({k: v for k, v in rec.items() if k != "wall_time"}, sort_keys=True,
                      allow_nan=True)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def check_record(rec: Any, n_cells: int, shape: tuple[int, ...],
                 rods: Callable[[int], int] | None = None) -> str:
    """What is wrong with a checkpoint record ('' when nothing): its cell number, index,
    status, mode and every number it carries, checked before any cell runs, so that a
    damaged record can neither fail the sweep after the missing cells were computed nor
    end up in the map as data."""
    from bimodal.model.vocabulary import Mode

    from .cell import ROD_FIELDS, SCALAR_FIELDS, STATUSES

    if not isinstance(rec, dict):
        return f"the record is a JSON {type(rec).__name__}, not an object"
    if "flat" not in rec:
        return "the record has no cell number (flat)"
    flat = rec["flat"]
    if type(flat) is not int:  # true, 1.0, Infinity, "1": not a cell number
        return f"cell number flat = {json.dumps(flat, allow_nan=True)} is not an integer"
    if not 0 <= flat < n_cells:
        return (f"cell {flat} is out of range (the grid has {n_cells} cells, 0 to"
                f" {n_cells - 1})")
    status = rec.get("status")
    if status not in STATUSES:
        return f"status {status!r} is not ok, diverged or error"
    if "index" in rec:
        want = [int(i) for i in _unravel(flat, shape)]
        idx = rec["index"]
        if not (isinstance(idx, list) and all(type(i) is int for i in idx) and idx == want):
            return f"cell {flat}'s index {idx!r} is not its grid index {want}"
    mode = rec.get("mode")
    modes = [m.value for m in Mode]
    if mode is not None and mode not in modes:
        return f"cell {flat}'s mode {mode!r} is not a locomotion mode ({', '.join(modes)})"
    for k, v in rec.items():
        if (k in SCALAR_FIELDS or k.startswith("hop_")) and not _is_number(v):
            return f"cell {flat}'s {k} = {json.dumps(v, allow_nan=True)[:40]} is not a number"
    n_rod = rods(flat) if rods is not None else None
    for k in ROD_FIELDS:
        if k not in rec:
            continue
        v = rec[k]
        if not (isinstance(v, list) and all(_is_number(x) for x in v)):
            return f"cell {flat}'s {k} is not a list of numbers"
        if n_rod is not None and v and len(v) != n_rod:
            return f"cell {flat}'s {k} has {len(v)} rods; the cell has {n_rod}"
    if "message" in rec and not isinstance(rec["message"], str):
        return f"cell {flat}'s message is not text"
    if "capped" in rec and not isinstance(rec["capped"], bool):
        return f"cell {flat}'s capped = {rec['capped']!r} is not true or false"
    if status == "ok":
        missing = [k for k in (*SCALAR_FIELDS, *ROD_FIELDS) if k not in rec]
        if mode is None:
            missing.insert(0, "mode")
        if missing:
            return (f"cell {flat} is ok but has no {', '.join(missing[:4])}"
                    + (" ..." if len(missing) > 4 else ""))
        if n_rod is not None and any(len(rec[k]) != n_rod for k in ROD_FIELDS):
            return f"cell {flat} is ok but its per-rod lists do not have its {n_rod} rods"
        # a finished run's measures are finite (NaN only where a quantity is absent: no hop,
        # no cost of transport at standstill); a fraction is a fraction, a rate not negative
        for k in OK_FINITE:
            if not math.isfinite(rec[k]):
                return f"cell {flat} is ok but its {k} = {json.dumps(rec[k], allow_nan=True)}"\
                    " is not a finite number"
        for k in ROD_FIELDS:
            lo, hi = (0.0, 1.0) if k == "contact_fraction" else (0.0, math.inf)
            bad = [x for x in rec[k] if not (math.isfinite(x) and lo <= x <= hi)]
            if bad:
                top = f" and <= {hi:g}" if hi < math.inf else ""
                return (f"cell {flat} is ok but its {k} holds"
                        f" {json.dumps(bad[0], allow_nan=True)}: must be finite, >= {lo:g}{top}")
    if len(rec.get("message", "")) > MAX_MESSAGE:
        return (f"cell {flat}'s message is {len(rec['message'])} characters: at most"
                f" {MAX_MESSAGE}")
    return ""


OK_FINITE = ("velocity", "velocity_x", "velocity_ground", "max_tip_height", "energy_J",
             "duration", "end_time", "window_start", "window_end", "F_Md", "T_Md",
             "displacement", "theta_end")
"""Fields an ok cell always has as finite numbers (checked on every map of the docs)."""
MAX_MESSAGE = 10_000
"""Longest cell message read back (a one-line error is far shorter)."""


def _unravel(flat: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    out = []
    for size in reversed(shape):
        flat, i = divmod(flat, max(size, 1))
        out.append(i)
    return tuple(reversed(out))


def read_checkpoint(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Header and every complete record line, in file order (duplicates kept: for checks)."""
    p = Path(path)
    data = p.read_bytes()
    lines = data.split(b"\n")[:-1]
    header = json.loads(lines[0])
    return header, [json.loads(line) for line in lines[1:]]


def _fsync_dir(path: Path) -> None:
    """Make a new file's directory entry durable too."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
