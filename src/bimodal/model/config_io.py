"""TOML load and save of a :class:`~.params.Config`, and ``section.key=value`` overrides."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from bimodal.util.outputs import check_input

from .params import Config, ConfigError, preset

MAX_CONFIG_BYTES = 1 << 20
"""Largest TOML config file read (bytes): a config is a few kB; /dev/zero is not one."""

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


MAX_TOML_DEPTH = 32
"""Deepest nesting of arrays and tables in a config (a config nests 3 levels; the parser
recurses, so a file of 100 000 brackets would overflow the stack)."""


def loads_toml(text: str, what: str = "config") -> dict[str, Any]:
    """``tomllib.loads`` with one clear error for text nested too deeply (the parser
    recurses: 100 000 brackets overflow the stack)."""
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ConfigError(f"{what} nests arrays or tables too deeply to read: at most"
                          f" {MAX_TOML_DEPTH} levels are allowed (a config needs 4)") from None
    depth = _depth(data)
    if depth > MAX_TOML_DEPTH:
        raise ConfigError(f"{what} nests arrays or tables {depth} levels deep: at most"
                          f" {MAX_TOML_DEPTH} are allowed (a config needs 4)")
    return data


def read_toml_file(path: str | Path, flag: str, hint: str) -> dict[str, Any]:
    """The tables of a user's TOML file given as ``flag`` (``--design``, ``--terrain``):
    checked as every reader checks a file (not a FIFO, at most :data:`MAX_CONFIG_BYTES`),
    each failure a one-line :class:`ConfigError` naming ``flag`` and the file, ending with
    ``hint`` where it helps."""
    p = Path(path)
    where = f"{flag} {str(p)!r}"
    check_input(p, flag, where=where, max_bytes=MAX_CONFIG_BYTES, error=ConfigError,
                hint=hint)
    try:
        return loads_toml(p.read_text(encoding="utf-8"), where)
    except FileNotFoundError:
        raise ConfigError(f"{where} does not exist: {hint}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where} cannot be read as text: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where} is not valid TOML: {exc}") from None


def _depth(v: Any) -> int:
    """Nesting depth of parsed TOML (iterative: as deep as the parser allowed)."""
    best, todo = 0, [(v, 0)]
    while todo:
        x, d = todo.pop()
        if isinstance(x, dict):
            todo.extend((y, d + 1) for y in x.values())
        elif isinstance(x, list):
            todo.extend((y, d + 1) for y in x)
        else:
            continue
        best = max(best, d + 1)
    return best


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML file; keys it does not name keep ``base`` (default: the plain defaults).

    A run or a map saved by bimodal (``.nc``, or a run's ``.csv``) is accepted too: its stored
    configuration is used (a map's is the base every cell changed), so ``--config run.nc``
    repeats a run. Only regular files are read (a FIFO would block), at most
    :data:`MAX_CONFIG_BYTES` of TOML.
    """
    p = Path(path)
    check_input(p, "--config", where=f"config file {str(p)!r}", error=ConfigError,
                hint="give a TOML file")
    stored = _stored_config(p)
    if stored is not None:
        return Config.from_dict(loads_toml(stored, f"config file {str(p)!r}"), base)
    try:
        if p.is_file() and p.stat().st_size > MAX_CONFIG_BYTES:
            raise ConfigError(f"config file {str(p)!r} is {p.stat().st_size} bytes: a TOML config"
                              f" is at most {MAX_CONFIG_BYTES} bytes")
        data = loads_toml(p.read_text(encoding="utf-8"), f"config file {str(p)!r}")
    except FileNotFoundError:
        raise ConfigError(f"config file {str(p)!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"config file {str(p)!r} is a folder, not a TOML file") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file {str(p)!r} is not UTF-8 text (byte {exc.start}):"
                          " is it a TOML file?") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(p)!r} cannot be read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(p)!r} is not valid TOML: {exc}") from None
    return Config.from_dict(data, base)


def _stored_config(p: Path) -> str | None:
    """The TOML a run or map file saved by bimodal carries, or None for any other file."""
    try:
        with open(p, "rb") as fh:
            head = fh.read(10)
    except OSError:
        return None
    if head[:8] == HDF5_SIGNATURE:
        import xarray as xr

        try:
            with xr.open_dataset(p, engine="h5netcdf") as ds:
                text = ds.attrs.get("config")
        except Exception as exc:   # h5py and xarray raise many kinds for a foreign file
            raise ConfigError(f"config file {str(p)!r} is an HDF5 file but not a run or map"
                              f" saved by bimodal ({type(exc).__name__})") from None
        if not isinstance(text, str):
            raise ConfigError(f"config file {str(p)!r} is a netCDF file with no stored"
                              " configuration: not a run or map saved by bimodal")
        return text
    if p.suffix.lower() == ".csv" and head.startswith(b"# bimodal "):  # a saved run's CSV
        lines = []
        with open(p, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if not line.startswith("#"):
                    break
                if line.startswith("# config: "):
                    lines.append(line[len("# config: "):].rstrip("\n"))
                elif line.startswith("# config:"):
                    lines.append("")
        return "\n".join(lines)
    return None


def to_toml(config: Config) -> str:
    """The full configuration as TOML text (every key, so a run can be repeated)."""
    return tomli_w.dumps(config.to_dict())


def from_toml(text: str) -> Config:
    """Inverse of :func:`to_toml`."""
    return Config.from_dict(loads_toml(text, "the stored config"))


def save_config(config: Config, path: str | Path) -> None:
    """Write the full configuration as TOML."""
    from bimodal.util.outputs import write_text

    write_text(path, to_toml(config))


def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML literal (``4.3``, ``"pid"``, ``[[0.06, -0.07]]``) or a string."""
    try:
        return loads_toml(f"v = {text}", f"--set value {text[:20]!r}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(config: Config, items: list[str]) -> Config:
    """Apply ``section.key=value`` strings: a key given twice takes its last value, and all
    are applied together (:meth:`Config.replace`), so a coupled pair can change in any order."""
    changes: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r} must look like section.key=value")
        changes.pop(key.strip(), None)   # keep the order of the last setting
        changes[key.strip()] = parse_value(value.strip())
    return config.replace(**changes)


def build_config(preset_name: str | None = None, config_file: str | Path | None = None,
                 overrides: list[str] | None = None) -> Config:
    """Preset, then file, then overrides: the order the CLI applies them in."""
    # '' is a typo to name, not a request for the defaults (preset() refuses it)
    cfg = preset(preset_name) if preset_name is not None else Config()
    if config_file is not None:
        cfg = load_config(config_file, cfg)
    return apply_overrides(cfg, overrides or [])
