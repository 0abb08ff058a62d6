"""What a design search writes in its output folder (docs/design.md, "Outputs").

- ``trials.csv``: every completed design, by index: variables, objectives, constraints
  (<= 0 is feasible), ``feasible``, and what the runs showed (modes, hop velocity, ...);
- ``pareto.csv`` and ``pareto.nc``: the feasible designs no other feasible design dominates
  (netCDF-4 via h5netcdf, one ``design`` dimension, units and meanings in the attributes);
- ``designs/design_NNN_vibration.toml`` and ``design_NNN_hop.toml``: the two runs of each
  Pareto design, full configurations that ``bimodal simulate --config`` takes;
- ``timing.csv``: the wall time of each design (the only file that differs between two
  identical searches).

Every file is written atomically (a temporary name, then a rename), after each trial, so a
kill leaves the outputs of the trials that finished.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

from .space import CATALOG, OBJECTIVES, RUNS, DesignSpec

DESIGNS = "designs"


def pareto_front(rows: list[dict[str, Any]], spec: DesignSpec) -> list[dict[str, Any]]:
    """The feasible rows no other feasible row dominates, in design order."""
    sign = {o: (1.0 if OBJECTIVES[o][0] == "minimize" else -1.0) for o in spec.objectives}
    feas = [r for r in rows if r["feasible"]]

    def cost(r):
        return [sign[o] * r[o] for o in spec.objectives]

    front = []
    for r in feas:
        cr = cost(r)
        dominated = any(all(a <= b for a, b in zip(cost(q), cr, strict=True))
                        and any(a < b for a, b in zip(cost(q), cr, strict=True))
                        for q in feas if q is not r)
        if not dominated:
            front.append(r)
    return front


def _columns(rows: list[dict[str, Any]], spec: DesignSpec) -> list[str]:
    head = ["design", *(v.name for v in spec.variables), *spec.objectives, *spec.constraints,
            "feasible"]
    rest = sorted({k for r in rows for k in r} - set(head))
    return head + rest


def to_csv(rows: list[dict[str, Any]], spec: DesignSpec) -> str:
    import csv

    buf = io.StringIO()
    cols = _columns(rows, spec)
    w = csv.DictWriter(buf, cols, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def to_dataset(front: list[dict[str, Any]], spec: DesignSpec, seed: int):
    """The front as a labelled xarray Dataset (dimension ``design``)."""
    import numpy as np
    import xarray as xr

    ds = xr.Dataset(coords={"design": ("design", np.array([r["design"] for r in front],
                                                          dtype=np.int64))})
    for v in spec.variables:
        ds[v.name] = ("design", np.array([r[v.name] for r in front], dtype=float),
                      {"units": v.unit, "long_name": CATALOG[v.name].doc, "config_key": v.key,
                       "runs": ",".join(v.runs), "search_bounds": [v.lo, v.hi]})
    for o in spec.objectives:
        direction, unit, meaning = OBJECTIVES[o]
        ds[o] = ("design", np.array([r[o] for r in front], dtype=float),
                 {"units": unit, "long_name": meaning, "direction": direction})
    for key, unit in (("hop_velocity", "m/s"), ("hop_angle_deg", "deg"),
                      ("hop_landing_time", "s"), ("F_Md_vibration", "N"), ("F_Md_hop", "N"),
                      ("unbalance", "kg m")):
        ds[key] = ("design", np.array([float(r.get(key, math.nan)) for r in front]),
                   {"units": unit})
    for key in ("vibration_mode", "hop_mode"):
        ds[f"{key}_name"] = ("design", np.array([str(r.get(key, "")) for r in front],
                                                dtype=object))
    ds.attrs.update({"title": "bimodal design: Pareto front", "gravity_G": spec.gravity,
                     "body": spec.body or "", "seed": seed, "phases": spec.phases,
                     "population": spec.population, "objectives": ",".join(spec.objectives),
                     "constraints": ",".join(spec.constraints),
                     "margin": spec.margin})
    return ds


def design_toml(cfg, header: list[str]) -> str:
    from bimodal.model.config_io import to_toml

    return "".join(f"# {line}\n" for line in header) + to_toml(cfg)


def write_outputs(out: Path, rows: list[dict[str, Any]], spec: DesignSpec, seed: int,
                  times: list[tuple[int, float]] | None = None) -> list[dict[str, Any]]:
    """Write every output file for ``rows``; returns the Pareto front."""
    from bimodal.util.outputs import write_bytes, write_text

    front = pareto_front(rows, spec)
    write_text(out / "trials.csv", to_csv(rows, spec))
    write_text(out / "pareto.csv", to_csv(front, spec))
    write_bytes(out / "pareto.nc", to_dataset(front, spec, seed).to_netcdf(engine="h5netcdf"))
    folder = out / DESIGNS
    folder.mkdir(exist_ok=True)
    keep = set()
    target = spec.body or f"{spec.gravity:g} G"
    for r in front:
        cfgs = spec.apply({v.name: r[v.name] for v in spec.variables})
        for run in RUNS:
            name = f"design_{r['design']:03d}_{run}.toml"
            keep.add(name)
            flags = f" --phases {spec.phases}" if run == "vibration" else ""
            header = [f"bimodal design: design {r['design']} at {target}, the {run} run",
                      ", ".join(f"{o} = {r[o]:.6g}" for o in spec.objectives),
                      f"rerun: bimodal simulate --config {name}{flags}"]
            write_text(folder / name, design_toml(cfgs[run], header))
    keep |= {f"design_{r['design']:03d}_map.nc" for r in front}   # --maps' files
    for old in [*folder.glob("design_*.toml"), *folder.glob("design_*_map.nc")]:
        if old.name not in keep:   # no longer on the front
            old.unlink()
    if times is not None:
        write_text(out / "timing.csv", "design,wall_time_s\n" + "".join(
            f"{k},{t:.3f}\n" for k, t in times))
    return front
