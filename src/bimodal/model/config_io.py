"""TOML load and save of a :class:`~.params.Config`, and ``section.key=value`` overrides."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import tomli_w

from .params import Config, ConfigError, preset


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML file; keys it does not name keep ``base`` (default: the plain defaults)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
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


def to_toml(config: Config) -> str:
    """The full configuration as TOML text (every key, so a run can be repeated)."""
    return tomli_w.dumps(config.to_dict())


def from_toml(text: str) -> Config:
    """Inverse of :func:`to_toml`."""
    return Config.from_dict(tomllib.loads(text))


def save_config(config: Config, path: str | Path) -> None:
    """Write the full configuration as TOML."""
    from bimodal.util.outputs import write_text

    write_text(path, to_toml(config))


def parse_value(text: str) -> Any:
    """A ``--set`` value: a TOML literal (``4.3``, ``"pid"``, ``[[0.06, -0.07]]``) or a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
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
