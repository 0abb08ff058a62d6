"""The terrain study (issue 14, docs/terrain.md): both locomotion modes on slopes, rough
ground and steps, as ensemble means over initial eccentric phases.

Run::

    python -m bimodal.apps.terrain_study OUT_DIR [--phases 4] [--workers 2] [--quick]

It writes ``terrain_study.json`` (every member's numbers and the ensemble statistics)
and three figures (``terrain_slope.png``, ``terrain_rough.png``, ``terrain_step.png``)
into OUT_DIR. With 4 phases it takes a few minutes on 2 cores.

Measured, at 1.25e-3 G with the presets of Sec. 3.1.1 (vibration, F_Md = 0.219 N) and
Sec. 4.2.1 (hopping, T_Md = 0.132 N m):

- vibration: mean velocity along the ground against slope and against roughness (RMS
  height, correlation length 10 mm, one ground per phase), and the mode of each member;
- hopping: hop distance along the ground (lift-off to first landing) and hop angle from
  the local ground against slope and roughness;
- steps: the fraction of members that get onto a step of each height (crawling: both
  rod tips on the upper level at the end; hopping: the CoM lands on the upper level).

Every number is over the members (phases evenly spread over a turn, as in
:mod:`bimodal.simulation.ensemble`), reported as mean and standard deviation, never one run.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bimodal.model.params import Config, hopping_preset, vibration_preset
from bimodal.simulation.ensemble import member_config, plan_members

STEP_X = 0.09
"""x of the step's face (m): 1.0 cm ahead of the body's front corner at the start (1.7 cm
with the previous geometry)."""

VIB_DURATION = 20.0
HOP_DURATION = 30.0
STEP_VIB_DURATION = 45.0
STEP_HOP_DURATION = 30.0


def _cases(quick: bool, correlation_length: float = 0.01
           ) -> dict[str, list[tuple[str, float, dict[str, Any]]]]:
    """Study name -> [(mode, axis value, config changes)]."""
    slopes = [-10.0, 0.0, 10.0, 20.0] if quick else [-20.0, -10.0, -5.0, 0.0, 5.0, 10.0, 12.5,
                                                    15.0, 17.5, 20.0, 25.0, 30.0]
    rms = [0.0, 1e-3, 3e-3] if quick else [0.0, 2.5e-4, 5e-4, 1e-3, 2e-3, 3e-3, 5e-3]
    vib_steps = [1e-3, 5e-3] if quick else [5e-4, 1e-3, 2e-3, 3e-3, 5e-3, 7.5e-3, 1e-2, 1.5e-2,
                                            2e-2]
    hop_steps = [0.02, 0.1] if quick else [0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3]
    out: dict[str, list[tuple[str, float, dict[str, Any]]]] = {
        "slope": [], "rough": [], "step": []}
    for mode in ("vibration", "hopping"):
        for d in slopes:
            out["slope"].append((mode, d, {"terrain.kind": "slope", "terrain.slope_deg": d}))
        for r in rms:
            out["rough"].append((mode, r, {"terrain.kind": "rough", "terrain.rms": r,
                                           "terrain.correlation_length": correlation_length}))
    for h in vib_steps:
        out["step"].append(("vibration", h, {"terrain.kind": "step", "terrain.step_height": h,
                                             "terrain.step_x": STEP_X}))
    for h in hop_steps:
        out["step"].append(("hopping", h, {"terrain.kind": "step", "terrain.step_height": h,
                                           "terrain.step_x": STEP_X}))
    return out


def _base(mode: str, study: str) -> Config:
    if mode == "vibration":
        cfg = vibration_preset(0.219)
        return cfg.replace(**{"sim.duration": STEP_VIB_DURATION if study == "step"
                              else VIB_DURATION})
    cfg = hopping_preset(0.132)
    return cfg.replace(**{"sim.duration": STEP_HOP_DURATION if study == "step"
                          else HOP_DURATION})


def run_member(task: tuple[str, str, float, dict[str, Any], int, int]) -> dict[str, Any]:
    """One member: simulate and measure (a pool task; plain data in and out)."""
    from bimodal.simulation.engine import SimulationDiverged, simulate

    study, mode, value, changes, phases, index = task
    cfg = _base(mode, study).replace(**changes)
    member = plan_members(cfg, phases)[index]
    cfg = member_config(cfg, member)
    if study == "rough":
        cfg = cfg.replace(**{"terrain.seed": index})   # one ground per member
    rec: dict[str, Any] = {"study": study, "mode": mode, "value": value, "phase": member.phase,
                           "index": index}
    t0 = time.perf_counter()
    try:
        r = simulate(cfg)
    except SimulationDiverged as exc:
        rec.update(status="diverged", message=str(exc))
        return rec
    m = r.metrics()
    rec.update(status="ok", locomotion=m.mode, velocity_ground=m.velocity_ground,
               hop_distance=m.hop_distance, wall=time.perf_counter() - t0)
    if m.hop:
        rec["hop_angle_deg"] = m.hop["angle_deg"]
        rec["hop_velocity"] = m.hop["velocity"]
    if study == "step":
        rec["cleared"] = bool(_cleared(r, m, mode, value))
    return rec


def _cleared(r: Any, m: Any, mode: str, height: float) -> bool:
    """On the upper level: crawling, both rod tips past the face and on top at the end;
    hopping, the first landing with the CoM past the face and the body still past it at
    the end (it bounces on at this gravity, so its final contact state is not a test)."""
    t = r.config.terrain
    top = t.step_x + 0.5 * t.step_width
    if mode == "vibration":
        tips_x = r["tip_x"].values[-1]
        tips_y = r["tip_y"].values[-1]
        return bool((tips_x > top).all() and (tips_y > height - 1e-3).all())
    land = (m.hop or {}).get("landing_x")
    return bool(land is not None and land > top and r["x"].values[-1] > top)


def _stats(values: list[float]) -> dict[str, float]:
    a = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"mean": math.nan, "std": math.nan, "n": 0}
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "n": int(a.size)}


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Ensemble statistics per (study, mode, value)."""
    groups: dict[tuple[str, str, float], list[dict[str, Any]]] = {}
    for rec in records:
        groups.setdefault((rec["study"], rec["mode"], rec["value"]), []).append(rec)
    rows = []
    for (study, mode, value), recs in sorted(groups.items()):
        ok = [r for r in recs if r["status"] == "ok"]
        modes: dict[str, int] = {}
        for r in ok:
            modes[r["locomotion"]] = modes.get(r["locomotion"], 0) + 1
        row = {"study": study, "mode": mode, "value": value, "members": len(recs),
               "diverged": len(recs) - len(ok), "modes": modes,
               "velocity_ground": _stats([r["velocity_ground"] for r in ok]),
               "hop_distance": _stats([r["hop_distance"] for r in ok]),
               "hop_angle_deg": _stats([r.get("hop_angle_deg", math.nan) for r in ok])}
        if study == "step":
            row["cleared_fraction"] = (sum(r["cleared"] for r in ok) / len(ok)) if ok else 0.0
        rows.append(row)
    return {"rows": rows, "findings": findings(rows)}


def findings(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The headline numbers: where crawling stops climbing, the highest step cleared."""
    out: dict[str, Any] = {}
    vib = [r for r in rows if r["study"] == "slope" and r["mode"] == "vibration"]
    vib.sort(key=lambda r: r["value"])
    stop = None
    for a, b in itertools.pairwise(vib):
        va, vb = a["velocity_ground"]["mean"], b["velocity_ground"]["mean"]
        if va > 0.0 >= vb:
            stop = a["value"] + (b["value"] - a["value"]) * va / (va - vb)
            break
    out["vibration_stops_climbing_deg"] = stop
    for mode in ("vibration", "hopping"):
        steps = sorted((r for r in rows if r["study"] == "step" and r["mode"] == mode),
                       key=lambda r: r["value"])
        all_clear = [r["value"] for r in steps if r["cleared_fraction"] == 1.0]
        some = [r["value"] for r in steps if r["cleared_fraction"] > 0.0]
        out[f"{mode}_highest_step_all_members_m"] = max(all_clear) if all_clear else None
        out[f"{mode}_highest_step_any_member_m"] = max(some) if some else None
    return out


def plot(summary: dict[str, Any], out_dir: Path) -> list[Path]:
    """The three figures (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bimodal.util.outputs import save_figure

    rows = summary["rows"]
    paths = []

    def series(study: str, mode: str, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sel = sorted((r for r in rows if r["study"] == study and r["mode"] == mode),
                     key=lambda r: r["value"])
        return (np.array([r["value"] for r in sel]),
                np.array([r[key]["mean"] for r in sel]), np.array([r[key]["std"] for r in sel]))

    ell = summary.get("correlation_length", 0.01) * 1e3
    for study, xlabel, scale in (("slope", "slope (deg, uphill +X)", 1.0),
                                 ("rough", f"RMS roughness (mm), correlation length {ell:g} mm",
                                  1e3)):
        if not any(r["study"] == study for r in rows):
            continue
        fig, ((ax1, ax2), (ax3, ax4)) = plt.subplots(2, 2, figsize=(10, 7),
                                                     height_ratios=(3, 2))
        x, m, s = series(study, "vibration", "velocity_ground")
        ax1.errorbar(x * scale, m * 1e3, yerr=s * 1e3, marker="o", capsize=3)
        ax1.axhline(0.0, color="0.6", lw=0.8)
        ax1.set(xlabel=xlabel, ylabel="velocity along the ground (mm/s)",
                title="vibration propulsion (F_Md = 0.219 N)")
        x, m, s = series(study, "hopping", "hop_distance")
        ax2.errorbar(x * scale, m, yerr=s, marker="s", capsize=3, color="C1")
        ax2.set(xlabel=xlabel, ylabel="hop distance along the ground (m)",
                title="rotational hopping (T_Md = 0.132 N m)")
        for ax, mode in ((ax3, "vibration"), (ax4, "hopping")):
            _mode_bars(ax, [r for r in rows if r["study"] == study and r["mode"] == mode],
                       scale, xlabel)
        for ax in (ax1, ax2):
            ax.grid(alpha=0.3)
        fig.suptitle(f"ensemble mean +- std over initial phases, 1.25e-3 G ({study})")
        fig.tight_layout()
        p = out_dir / f"terrain_{study}.png"
        save_figure(fig, p, dpi=110)
        plt.close(fig)
        paths.append(p)
    if not any(r["study"] == "step" for r in rows):
        return paths
    fig, ax = plt.subplots(figsize=(6, 4))
    for mode, marker in (("vibration", "o"), ("hopping", "s")):
        sel = sorted((r for r in rows if r["study"] == "step" and r["mode"] == mode),
                     key=lambda r: r["value"])
        ax.semilogx([r["value"] * 1e3 for r in sel], [r["cleared_fraction"] for r in sel],
                    marker=marker, label=mode)
    ax.set(xlabel="step height (mm)", ylabel="fraction of members on top at the end",
           title="steps at 1.25e-3 G", ylim=(-0.05, 1.05))
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    p = out_dir / "terrain_step.png"
    save_figure(fig, p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


MODE_COLOURS = {"stationary": "0.7", "crawling": "C2", "micro-hopping": "C0",
                "rotational-hopping": "C1", "ballistic": "C3"}


def _mode_bars(ax: Any, rows: list[dict[str, Any]], scale: float, xlabel: str) -> None:
    """Stacked fraction of members in each locomotion mode, per axis value."""
    rows = sorted(rows, key=lambda r: r["value"])
    xs = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    for name, colour in MODE_COLOURS.items():
        frac = np.array([r["modes"].get(name, 0) / max(1, r["members"]) for r in rows])
        if frac.any():
            ax.bar(xs, frac, bottom=bottom, color=colour, label=name)
            bottom += frac
    ax.set_xticks(xs, [f"{r['value'] * scale:g}" for r in rows])
    ax.set(xlabel=xlabel, ylabel="fraction of members", ylim=(0, 1))
    ax.legend(fontsize=7, loc="lower left")


STUDIES = ("slope", "rough", "step")
MAX_PHASES = 1024
MAX_WORKERS = 256


def check_study(out_dir: str | Path, phases: int, workers: int, only: tuple[str, ...],
                correlation_length: float) -> Path:
    """Refuse bad arguments before any work, each with a one-line
    :class:`~bimodal.errors.ConfigError` naming the value and what is allowed; returns the
    output folder (checked writable, not created)."""
    from bimodal.errors import ConfigError
    from bimodal.model.params import Config
    from bimodal.util.outputs import check_output

    for name, v, hi in (("phases", phases, MAX_PHASES), ("workers", workers, MAX_WORKERS)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= hi:
            raise ConfigError(f"--{name} = {v!r}: must be a whole number from 1 to {hi}")
    bad = [o for o in only if o not in STUDIES]
    if bad or not only:
        raise ConfigError(f"--only = {','.join(only)!r}: choose one or more of"
                          f" {', '.join(STUDIES)} (comma-separated)")
    try:   # the terrain's own bounds and cross-checks (knots over the ground's length)
        Config().replace(**{"terrain.kind": "rough",
                            "terrain.correlation_length": correlation_length})
    except ConfigError as exc:
        raise ConfigError(f"--correlation-length: {exc}") from None
    return check_output(out_dir, "OUT_DIR", directory=True)


@dataclass(frozen=True)
class _MemberTask:
    """One member as a task of :func:`bimodal.sweep.executors.iter_records`."""

    flat: int
    member: tuple[str, str, float, dict[str, Any], int, int]


def _run_task(task: _MemberTask) -> dict[str, Any]:
    return {"flat": task.flat, **run_member(task.member)}


def run_study(out_dir: str | Path, phases: int = 4, workers: int = 2, quick: bool = False,
              only: tuple[str, ...] = STUDIES,
              correlation_length: float = 0.01, progress: bool = False) -> dict[str, Any]:
    """Run every member (the sweep's process pool of ``workers``; serial for 1), write the
    JSON and the figures.

    ``only`` picks studies; ``correlation_length`` (m) is that of the rough grounds. Bad
    arguments raise :class:`~bimodal.errors.ConfigError` before any run. On Ctrl-C the
    running members are stopped and the finished ones are written to
    ``terrain_study.json`` with ``"interrupted": true`` (no statistics, no figures), then
    ``KeyboardInterrupt`` is raised again. ``progress``: a bar of the members on stderr."""
    from tqdm.auto import tqdm

    from bimodal.sweep.executors import iter_records
    from bimodal.util.outputs import write_text

    out = check_study(out_dir, phases, workers, tuple(only), correlation_length)
    tasks = [_MemberTask(k, t) for k, t in enumerate(
        (study, mode, value, changes, phases, i)
        for study, cases in _cases(quick, correlation_length).items() if study in only
        for mode, value, changes in cases for i in range(phases))]
    t0 = time.perf_counter()
    done: dict[int, dict[str, Any]] = {}
    gen = iter_records(tasks, "process" if workers > 1 else "serial", max_workers=workers,
                       fn=_run_task)
    bar = tqdm(total=len(tasks), disable=not progress, unit="member", desc="terrain_study",
               dynamic_ncols=True)
    try:
        with contextlib.closing(gen), bar:
            for rec in gen:
                done[rec.pop("flat")] = rec
                bar.update(1)
    except KeyboardInterrupt:
        out.mkdir(exist_ok=True)
        write_text(out / "terrain_study.json", json.dumps(
            {"interrupted": True, "phases": phases, "members": len(tasks),
             "finished": len(done), "correlation_length": correlation_length,
             "records": [done[k] for k in sorted(done)]}, indent=1, default=str))
        raise
    records = [done[k] for k in sorted(done)]   # the order of the tasks, whatever finished first
    summary = summarise(records)
    summary.update({"phases": phases, "members": len(records),
                    "correlation_length": correlation_length,
                    "wall_s": time.perf_counter() - t0, "records": records})
    out.mkdir(exist_ok=True)
    write_text(out / "terrain_study.json", json.dumps(summary, indent=1, default=str))
    plot(summary, out)
    return summary


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--phases", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a few values per axis")
    ap.add_argument("--only", default="slope,rough,step", help="studies, comma-separated")
    ap.add_argument("--correlation-length", type=float, default=0.01,
                    help="correlation length of the rough grounds (m)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    a = ap.parse_args(argv)
    from bimodal.errors import BimodalError

    try:
        s = run_study(a.out_dir, a.phases, a.workers, a.quick,
                      tuple(o for o in a.only.split(",") if o), a.correlation_length,
                      progress=not a.no_progress)
    except BimodalError as exc:
        print(f"terrain_study: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(f"terrain_study: interrupted; the finished members are in"
              f" {str(Path(a.out_dir) / 'terrain_study.json')!r}", file=sys.stderr)
        sys.exit(130)
    for row in s["rows"]:
        v, d = row["velocity_ground"], row["hop_distance"]
        extra = f" cleared {row['cleared_fraction']:.2f}" if "cleared_fraction" in row else ""
        print(f"{row['study']:5s} {row['mode']:9s} {row['value']:8.4g}  v {v['mean'] * 1e3:8.3f}"
              f" +- {v['std'] * 1e3:6.3f} mm/s  hop {d['mean']:7.4f} +- {d['std']:6.4f} m"
              f"  modes {row['modes']}{extra}")
    print("findings:", json.dumps(s["findings"]))
    print(f"{s['members']} members in {s['wall_s']:.0f} s; wrote {a.out_dir}")


if __name__ == "__main__":
    # run from the module under its own name, not __main__: the pool's workers unpickle
    # its member tasks by that name (they do not import the main script: sweep/executors.py)
    from bimodal.apps.terrain_study import main as _main

    _main()
