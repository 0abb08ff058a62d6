"""Configuration you can read: every key with its unit, default, allowed range and the
paper's symbol, as commented TOML (``bimodal config show``) or as the reference table
``docs/config.md`` (``bimodal config docs``; a test keeps the file in sync).

Units, ranges and descriptions come from the field metadata in :mod:`bimodal.model.params`;
only the paper's symbols are listed here (keys the paper does not have show ``-``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import tomli_w

from .fields import INF
from .params import SECTIONS, Config

SYMBOLS: dict[str, str] = {
    "body.M": "M (Table 1)", "body.I": "I (Table 1)",
    "motor.m_e": "m_e (Table 1)", "motor.r_e": "r_e (Table 1)", "motor.J_M": "J_M (Table 1)",
    "motor.K_T": "K_T (Table 1)", "motor.R_M": "R_M (Table 1)",
    "motor.axis_x": "v_M (Eq. 3)", "motor.axis_y": "v_M (Eq. 3)",
    "motor.theta_M0": "theta_M at t = 0",
    "elastic.h0": "h_0 (Table 1)", "elastic.phi0": "phi_0 (Table 1)",
    "elastic.k1": "k_1 (Eq. 18)", "elastic.d1": "d_1 (Eq. 11)",
    "elastic.k2": "k_2 (Eq. 18)", "elastic.d2": "d_2 (Eq. 11)",
    "elastic.mu_s": "mu_s (Table 1)", "elastic.mu_d": "mu_d (Table 1)",
    "elastic.roots": "r_i (Eqs. 8-9)",
    "ground.k_y": "k_y (Table 2)", "ground.R_ey": "R_ey (Sec. 4.3.3)",
    "ground.d_y": "d_y (Eq. 25)", "ground.k_x": "k_x (Table 2)", "ground.d_x": "d_x (Table 2)",
    "ground.mu_es": "mu_es (Table 2)", "ground.mu_ed": "mu_ed (Table 2)",
    "environment.gravity": "g (Sec. 2.2.1)",
    "command.omega_Md": "omega_Md (Fig. 1b)", "command.T_Md": "T_Md (Fig. 1b)",
    "command.F_Md": "F_Md (Sec. 3.1.1)",
}
"""The paper's symbol (and where it is defined) of each key that has one."""

_EXTRA_DOC = {
    "elastic.roots": ("m", "rod attachment points [[x, y], ...] from the square's centre,"
                      " body frame; one per rod"),
}


def _sub(section: str) -> Any:
    return getattr(Config(), section)


def fields() -> list[tuple[str, dataclasses.Field]]:
    """(dotted key, dataclass field) of every stored key, in section order."""
    return [(f"{s}.{f.name}", f) for s in SECTIONS for f in dataclasses.fields(_sub(s))]


def _num(v: float) -> str:
    return f"{v:g}"


def range_text(meta: dict[str, Any]) -> str:
    """Allowed values of a field, as in the error messages (``> 0 and <= 10``)."""
    kind = meta.get("kind")
    if kind == "choice":
        return "one of " + ", ".join(meta["choices"])
    if kind == "int":
        return f"{meta['lo']} to {meta['hi']}"
    if kind not in ("float", "float_or"):
        return "-"
    lo, hi = meta["lo"], meta["hi"]
    left = f"{'>' if meta['lo_open'] else '>='} {_num(lo)}" if lo != -INF else ""
    right = f"{'<' if meta['hi_open'] else '<='} {_num(hi)}" if hi != INF else ""
    text = " and ".join(p for p in (left, right) if p) or "any finite number"
    if kind == "float_or":
        text = f"{meta['keyword']}, or {text}"
    if meta.get("bodies"):
        text += ", or a body name"
    return text


def describe(key: str, f: dataclasses.Field) -> dict[str, str]:
    """Unit, description, default, range and symbol of one key, as text."""
    meta = dict(f.metadata)
    unit, doc = _EXTRA_DOC.get(key, (meta.get("unit", "-"), meta.get("doc", "")))
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    if key == "elastic.roots":
        default = [list(r) for r in default]
    allowed = range_text(meta) if meta else "1 to 16 pairs, each |x|, |y| <= 1"
    return {"unit": unit if meta.get("kind") != "choice" else "-", "doc": doc,
            "default": _value(default), "range": allowed,
            "symbol": SYMBOLS.get(key, "-")}


def _value(v: Any) -> str:
    """A value as TOML writes it (``4.32``, ``"auto"``, ``[[0.05, -0.075]]``), on one line."""
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return tomli_w.dumps({"v": v}).strip()[len("v = "):]


def annotated_toml(cfg: Config, header: list[str] | None = None) -> str:
    """The configuration as TOML, each key followed by its unit and description as a
    comment; reading it back (``--config``) gives ``cfg`` again."""
    lines = [f"# {h}" for h in header or []]
    lines += ["# Units are SI except environment.gravity (G). Every key, its range and the",
              "# paper's symbol: docs/config.md (or 'bimodal config docs').", ""]
    data = cfg.to_dict()
    info = dict(fields())
    for section in SECTIONS:
        lines.append(f"[{section}]")
        rows = []
        for name, value in data[section].items():
            key = f"{section}.{name}"
            d = describe(key, info[key])
            unit = "" if d["unit"] in ("-", "") else f"{d['unit']}; "
            rows.append((f"{name} = {_value(value)}", f"# {unit}{d['doc']}"))
        width = max(len(a) for a, _ in rows)
        lines += [f"{a:<{width}}  {b}" for a, b in rows]
        if section == "command":
            lines.append(f"# F_Md = {cfg.F_Md:.6g} N (derived: m_e r_e omega_Md^2, not stored;"
                         " --force sets it through force_via)")
        if section == "ground":
            lines.append(f"# d_y in use = {cfg.d_y:.6g} N s/m")
        lines.append("")
    return "\n".join(lines)


def markdown() -> str:
    """The reference table of every configuration key (the text of ``docs/config.md``)."""
    out = ["# Configuration reference", "",
           "<!-- generated by `bimodal config docs > docs/config.md`; tests/test_config_cli.py"
           " checks that it matches the code -->", "",
           "A run is configured by seven sections of keys, named after the paper's symbols"
           " where it has one. Give them in a TOML file (`--config FILE`) or one at a time"
           " (`--set section.key=value`); `bimodal config show` prints the effective"
           " configuration with these units and descriptions as comments. Units are SI,"
           " except `environment.gravity`, in G (1 G = 9.80665 m/s^2), which also takes a"
           " small body's name (`ryugu`, `itokawa`, `bennu`, `67p`). A value outside its"
           " range is refused before anything runs, with a message naming the key, the"
           " value and the range.", "",
           "Presets (`--preset vibration`, `--preset hopping`) change some defaults:"
           " `bimodal config show --preset hopping` lists them.", ""]
    for section in SECTIONS:
        cls = type(_sub(section))
        doc = (cls.__doc__ or "").strip().splitlines()[0]
        out += [f"## `[{section}]`", "", doc, "",
                "| key | unit | default | allowed | paper | description |",
                "|---|---|---|---|---|---|"]
        for key, f in fields():
            if not key.startswith(section + "."):
                continue
            d = describe(key, f)
            cells = [f"`{key}`", d["unit"], f"`{d['default']}`", d["range"], d["symbol"],
                     d["doc"]]
            out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        if section == "command":
            out.append("| `command.F_Md` | N | (derived) | > 0 | F_Md (Sec. 3.1.1) | effective"
                       " centrifugal force m_e r_e omega_Md^2, not stored: setting it changes"
                       " m_e or omega_Md as `command.force_via` says |")
        out.append("")
    from .physical import COUPLINGS

    out += ["## Coupled keys", "",
            "Values that pass their own range must also agree with each other; these are"
            " checked once all the changes of a file, a `--set` list or one `replace` call"
            " are in place (so a pair can change in any order):", ""]
    out += [f"- {c}" for c in COUPLINGS]
    out.append("")
    return "\n".join(out)

