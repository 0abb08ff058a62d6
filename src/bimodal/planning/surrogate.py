"""The planner's model of what a segment does: a small ensemble sweep map, cached.

A **segment** starts with the robot at rest: the motor ramps at T_Md toward the speed
of F_Md (through omega_Md), brakes at T_Md from ``t_brake`` on, and the robot is left
``SETTLE`` seconds to come to rest. Low T_Md gives vibration propulsion (crawling or
micro-hopping), high T_Md a rotational hop (Fig. 17). The map runs exactly such
segments: axes ``force`` x ``torque`` x ``command.t_brake``, each cell from
``PHASES`` initial eccentric phases (``sweep(..., phases=N)``), every cell for the
same fixed duration; per cell it keeps the mean and spread of the displacement, the
energy, and the fraction of phases that end tipped over.

The map is cached under the user's cache directory (``BIMODAL_CACHE_DIR`` overrides
it), keyed by a hash of the configuration, the grid and the package version, so a
changed config (terrain, gravity, robot) builds a new one.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bimodal.analysis.hop import TIP_ANGLE, tipped_over  # noqa: F401  (the planner's names)
from bimodal.model.params import Config, ConfigError

FORCES = (0.25, 1.0, 2.0, 8.0)
"""F_Md of the map (N)."""
TORQUES = (0.0015, 0.003, 0.02)
"""T_Md of the map (N m): a fine and a gentle ramp for crawling, a hop (Fig. 17)."""
BRAKE_TIMES = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
"""Braking start t_brake of the map (s): the length of the drive phase."""
PHASES = 4
"""Initial eccentric phases per cell (the ensemble behind each mean and spread)."""
SETTLE = 3.0
"""Seconds after the rotor stops before the next segment (and at the end of a cell)."""
STEADY_WINDOW = 24.0
"""Seconds of drive after the motor ramp in the steady-drive runs (the window MSER cuts)."""
STEADY_MIN = 8.0
"""Least length of the steady window (s) for a steady speed to be used beyond the map."""
CLASS_SEEDS = (100, 101, 102, 103, 104, 105)
"""Terrain realizations of a rough ground's class map (:func:`class_map_inputs`): not the
seeds a trip is measured on (0, 1, ...), so every trip runs on ground the map never saw.
Six: on 2 mm RMS ground a crawl from rest stalls at the first bump on some realizations
and runs free on others (measured with two, 100 and 101: both stalled within 15-25 mm at
every force, where the trips' own grounds let a 16 s drive run 600 mm)."""
CLASS_PHASES = 2
"""Initial eccentric phases per realization in a class map (members = seeds x phases)."""
CLASS_TORQUES = TORQUES[:2]
"""T_Md of a class map: the crawling ramps (on 2 mm RMS ground the 20 mN m pulses tipped
the robot over in half of the map's runs and in 2 of 3 trips that used them)."""
@dataclass(frozen=True)
class SurrogateGrid:
    """The axes of the planning map."""

    forces: tuple[float, ...] = FORCES
    torques: tuple[float, ...] = TORQUES
    brake_times: tuple[float, ...] = BRAKE_TIMES
    phases: int = PHASES
    settle: float = SETTLE
    terrain_seeds: tuple[int, ...] = ()
    """Terrain realizations the map's members run on (a terrain class's map; empty: the
    config's own ground only). Each cell's members are the phases on every seed."""

    def __post_init__(self) -> None:
        for name in ("forces", "torques", "brake_times"):
            v = getattr(self, name)
            if not v or any(not (math.isfinite(x) and x > 0) for x in v):
                raise ConfigError(f"surrogate grid {name} = {v!r}: must be positive numbers")
            if list(v) != sorted(set(v)):
                raise ConfigError(f"surrogate grid {name} = {v!r}: must be increasing")
        s = self.terrain_seeds
        if any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in s) or \
                list(s) != sorted(set(s)):
            raise ConfigError(f"surrogate grid terrain_seeds = {s!r}: must be increasing"
                              " integers >= 0")
        if not (isinstance(self.phases, int) and 2 <= self.phases <= 64):
            raise ConfigError(f"surrogate grid phases = {self.phases!r}: must be 2 to 64"
                              " (a spread needs two)")

    def to_json(self) -> dict[str, Any]:
        d = {"forces": list(self.forces), "torques": list(self.torques),
             "brake_times": list(self.brake_times), "phases": self.phases,
             "settle": self.settle}
        if self.terrain_seeds:   # absent for a map of one ground (its key is unchanged)
            d["terrain_seeds"] = list(self.terrain_seeds)
        return d


def class_map_inputs(config: Config, grid: SurrogateGrid | None = None
                     ) -> tuple[Config, SurrogateGrid]:
    """The (config, grid) of the map a trip on ``config``'s ground is planned with.

    Rough ground is a terrain *class* (kind, RMS, correlation length): a segment's outcome
    depends on where on the ground it starts, so its map is built over the realizations
    :data:`CLASS_SEEDS` with :data:`CLASS_PHASES` phases each (12 members per cell), on
    the crawling torques :data:`CLASS_TORQUES` of the grid, the config's own
    ``terrain.seed`` replaced by the first realization: every seed of one class shares
    the map, and no trip's ground is in it. Other grounds (and a grid that names its own
    seeds) are returned as they are."""
    from dataclasses import replace

    grid = grid or SurrogateGrid()
    if config.terrain.kind != "rough" or grid.terrain_seeds:
        return config, grid
    torques = tuple(T for T in grid.torques if T in CLASS_TORQUES) or grid.torques
    g = replace(grid, phases=CLASS_PHASES, terrain_seeds=CLASS_SEEDS, torques=torques)
    return config.replace(**{"terrain.seed": CLASS_SEEDS[0]}), g


def planning_config(config: Config) -> Config:
    """The config the planner simulates: F_Md through omega_Md, motor starting at t = 0."""
    return config.replace(**{"command.force_via": "omega_Md", "command.t_start": 0.0,
                             "command.t_brake": "none", "sim.stop_after_hop": "none",
                             "sim.stop_after_landing": "none"})


def omega_of(config: Config, F: float) -> float:
    """omega_Md for an effective centrifugal force F_Md (rad/s, Sec. 3.1.1)."""
    return math.sqrt(F / (config.motor.m_e * config.motor.r_e))


def stop_time(config: Config, F: float, T: float, t_brake: float) -> float:
    """Seconds the brake at T takes from the speed reached by ``t_brake`` (Fig. 1(b))."""
    jm = config.motor.J_M
    peak = min(omega_of(config, F), T * t_brake / jm)
    return jm * peak / T


def cell_duration_fixed(config: Config, grid: SurrogateGrid) -> float:
    """The one duration every cell runs: the longest drive, brake and settling (s)."""
    return max(tb + stop_time(config, F, T, tb) + grid.settle
               for F in grid.forces for T in grid.torques for tb in grid.brake_times)


def cache_dir() -> Path:
    """Where maps are cached: ``$BIMODAL_CACHE_DIR`` or the user cache dir + /bimodal."""
    env = os.environ.get("BIMODAL_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "bimodal"


def map_key(config: Config, grid: SurrogateGrid) -> str:
    """Hash of what the map depends on: config, grid, package version and the compiled
    core's sources (a cached map built by other kernels is not reused)."""
    from bimodal import __version__
    from bimodal.core import source_digest
    from bimodal.model.config_io import to_toml

    blob = json.dumps({"config": to_toml(planning_config(config)), "grid": grid.to_json(),
                       "version": __version__, "core": source_digest(),
                       "kind": "plan-segments-1"}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Surrogate:
    """Per (F_Md, T_Md, t_brake) cell: displacement mean and spread, energy, tip risk.

    Arrays have shape (forces, torques, brake_times). ``modes`` holds the majority
    locomotion mode of each cell.
    """

    config: Config
    grid: SurrogateGrid
    d_mean: np.ndarray
    d_sd: np.ndarray
    e_mean: np.ndarray
    p_tip: np.ndarray
    modes: np.ndarray
    key: str
    source: str
    steady: dict[tuple[int, int], SteadyDrive] | None = None
    members: np.ndarray | None = None
    """Each phase's displacement, shape (forces, torques, brake_times, phases), NaN where
    the phase tipped over or failed (the tail model's scores, planning/tail.py)."""

    def with_steady(self, steady: dict[tuple[int, int], SteadyDrive]) -> Surrogate:
        """This surrogate with the steady-drive measurements (:func:`steady_drives`)."""
        from dataclasses import replace

        return replace(self, steady=steady)

    def kind(self, i: int, j: int) -> str:
        """``hop`` where most phases hop (rotational hopping or ballistic), else ``crawl``."""
        k = len(self.grid.brake_times) - 1
        return "hop" if str(self.modes[i, j, k]) in ("rotational-hopping", "ballistic") \
            else "crawl"


@dataclass(frozen=True)
class SteadyDrive:
    """What one (F_Md, T_Md) drive does past the map's longest t_brake, measured.

    From ``phases`` runs that drive for the ramp plus :data:`STEADY_WINDOW` s: the mean
    displacement ``x`` and energy ``e`` on the time grid ``t`` (s from the start, 0.5 s
    apart), the steady window's start ``t_steady`` (the latest MSER truncation of the
    phases' block velocities, never before the ramp's end), and over that window the
    steady speed ``v`` (m/s, the mean of the phases' speeds), its spread between phases
    ``v_sd`` and the steady power ``power`` (W). ``valid`` is False when the window is
    shorter than :data:`STEADY_MIN` or the speed is not positive: then nothing is
    extrapolated for this drive.
    """

    t: tuple[float, ...]
    x: tuple[float, ...]
    x_sd: tuple[float, ...]
    e: tuple[float, ...]
    ramp_end: float
    t_steady: float
    v: float
    v_sd: float
    power: float
    valid: bool

    def to_json(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> SteadyDrive:
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})

    def advance(self, t0: float, t1: float) -> tuple[float, float, float]:
        """(mean, spread, energy) of the extra displacement of driving to ``t1`` instead
        of ``t0`` (s): measured up to the runs' end, the steady speed beyond."""
        t = np.array(self.t)

        def at(tt: float) -> tuple[float, float, float]:
            if tt <= t[-1]:
                return (float(np.interp(tt, t, self.x)), float(np.interp(tt, t, self.x_sd)),
                        float(np.interp(tt, t, self.e)))
            ext = tt - t[-1]
            return (self.x[-1] + self.v * ext, math.hypot(self.x_sd[-1], self.v_sd * ext),
                    self.e[-1] + self.power * ext)

        a, b = at(t0), at(t1)
        return b[0] - a[0], math.sqrt(max(b[1] ** 2 - a[1] ** 2, 0.0)), b[2] - a[2]


def steady_drive(config: Config, F: float, T: float, phases: int,
                 terrain_seeds: tuple[int, ...] = ()) -> SteadyDrive:
    """Run ``phases`` drives at (F, T) from rest (initial phases 2 pi k / phases; on each
    of ``terrain_seeds``, if given) for the ramp plus :data:`STEADY_WINDOW` s and measure
    their steady window (MSER on block velocities, analysis/steady_state.py)."""
    from bimodal.analysis.steady_state import block_edges, mser_truncation
    from bimodal.simulation.simulator import MotorCommand, Simulator

    cfg = planning_config(config)
    w = omega_of(cfg, F)
    ramp_end = cfg.motor.J_M * w / T
    end = ramp_end + STEADY_WINDOW
    grid = np.arange(0.0, end + 1e-9, 0.5)
    edges = block_edges(ramp_end, end, 2.0 * math.pi / w)
    xs, es, vs, cuts, ps = [], [], [], [], []
    runs = [(sd, k) for sd in (terrain_seeds or (None,)) for k in range(phases)]
    for sd, k in runs:
        over: dict[str, Any] = {"motor.theta_M0": 2.0 * math.pi * k / phases}
        if sd is not None:
            over["terrain.seed"] = sd
        sim = Simulator(cfg.replace(**over))
        sim.reset()
        x0 = sim.state.x
        sim.step(end, MotorCommand(F_Md=F, T_Md=T))
        r = sim.result()
        t = r.data["time"].values
        x = r.data["x"].values - x0
        e = r.data["energy_drawn"].values
        e = e - e[0]
        xs.append(np.interp(grid, t, x))
        es.append(np.interp(grid, t, e))
        xe = np.interp(edges, t, x)
        vb = np.diff(xe) / np.diff(edges)
        d = mser_truncation(vb)
        cuts.append(float(edges[d]))
        vs.append(vb)
        ps.append(np.interp(edges, t, e))
    t_ss = max(cuts)
    k0 = int(np.searchsorted(edges, t_ss - 1e-9))
    span = float(edges[-1] - edges[k0])
    v_ph = np.array([(np.interp(edges[-1], grid, x) - np.interp(edges[k0], grid, x)) / span
                     if span > 0 else np.nan for x in xs])
    p_ph = np.array([(p[-1] - p[k0]) / span if span > 0 else np.nan for p in ps])
    X = np.array(xs)
    v = float(np.mean(v_ph))
    valid = bool(span >= STEADY_MIN and np.isfinite(v) and v > 0)
    return SteadyDrive(tuple(grid.tolist()), tuple(X.mean(0).tolist()),
                       tuple(X.std(0, ddof=1).tolist()), tuple(np.array(es).mean(0).tolist()),
                       float(ramp_end), float(t_ss), v, float(np.std(v_ph, ddof=1)),
                       float(np.mean(p_ph)), valid)


def steady_drives(s: Surrogate, *, cache: bool = True) -> dict[tuple[int, int], SteadyDrive]:
    """The steady drive of every crawling (F_Md, T_Md) pair of ``s`` (hops have none),
    cached beside the map (``plan-steady-<key>.json``)."""
    path = cache_dir() / f"plan-steady-{s.key}-2.json"  # -2: the Simulator on the ground profile
    if cache and path.exists():
        try:
            raw = json.loads(path.read_text())
            return {(int(k.split(",")[0]), int(k.split(",")[1])): SteadyDrive.from_json(v)
                    for k, v in raw.items()}
        except (ValueError, TypeError, KeyError, RecursionError):
            pass   # rebuilt below
    out = {}
    for i, F in enumerate(s.grid.forces):
        for j, T in enumerate(s.grid.torques):
            if s.kind(i, j) == "crawl":
                out[(i, j)] = steady_drive(s.config, F, T, s.grid.phases,
                                           s.grid.terrain_seeds)
    if cache:
        from bimodal.errors import OutputError
        from bimodal.util.outputs import write_text

        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_text(path, json.dumps({f"{i},{j}": v.to_json() for (i, j), v in out.items()}))
        except (OSError, OutputError) as exc:  # computed: used, only not cached
            warnings.warn(f"bimodal: the steady drives were computed but not cached: {exc}",
                          RuntimeWarning, stacklevel=2)
    return out


def build_map(config: Config, grid: SurrogateGrid, *, executor: str = "process",
              max_workers: int | None = None, progress: bool = False,
              checkpoint: Path | None = None):
    """Run the segment sweep (an xarray Dataset with ``*_mean`` and ``*_sd``).

    With ``checkpoint`` the build is resumable: the cells finished by a build that was
    stopped (Ctrl-C, a kill) are taken from it, and only the rest are run."""
    from bimodal import sweep as sw
    from bimodal.errors import CheckpointError

    cfg = planning_config(config)
    axes = {"force": list(grid.forces), "torque": list(grid.torques),
            "command.t_brake": list(grid.brake_times)}
    if grid.terrain_seeds:
        axes["terrain.seed"] = list(grid.terrain_seeds)
    kw = dict(max_workers=max_workers, progress=progress, phases=grid.phases, hop_tail=-1.0,
              duration=cell_duration_fixed(cfg, grid))
    if checkpoint is None:
        return sw.sweep(cfg, axes, executor, **kw)
    try:
        return sw.sweep(cfg, axes, executor, checkpoint=checkpoint, resume=True, **kw)
    except CheckpointError:
        # ours, and of another build (another version) or damaged: start the build again
        return sw.sweep(cfg, axes, executor, checkpoint=checkpoint, overwrite=True, **kw)


def _cache_writable(folder: Path) -> str:
    """'' when the cache folder can be written (created if missing), else why not."""
    import tempfile

    from bimodal.util.outputs import describe_os_error

    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=".bimodal-probe-", dir=folder)
    except OSError as exc:
        return describe_os_error(exc)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return ""


def from_map(config: Config, grid: SurrogateGrid, ds: Any, key: str, source: str) -> Surrogate:
    """The surrogate arrays from a segment map."""
    from bimodal.sweep import decode

    cells = ("force", "torque", "command.t_brake")

    def members(da: Any) -> np.ndarray:
        # (F, T, tb, member); a terrain class's map: its realizations are members too
        if "terrain.seed" in da.dims:
            v = da.transpose(*cells, "terrain.seed", "member").values
            return v.reshape((*v.shape[:3], -1))
        return da.transpose(*cells, "member").values

    disp = members(ds["displacement"])
    theta = members(ds["theta_end"])
    energy = members(ds["energy_J"])
    failed = ~np.isfinite(disp)
    tipped = failed | tipped_over(np.nan_to_num(theta, nan=np.pi))
    n_members = tipped.shape[-1]
    p_tip = tipped.mean(axis=-1)
    # a rotational hop lands in a chaotic attitude: with a handful of members, seeing no
    # tip-over does not show the risk is small, so every cell of a (F_Md, T_Md) pair that
    # hops at some t_brake gets a rule of succession: (n_tipped + 2 p_pair) / (n + 2), the
    # prior p_pair being Laplace's rule over all the pair's cells, (N_tipped + 1) / (N + 2)
    # (a pair that tipped in none of its 24 runs is not given the 1/6 of one cell's four
    # phases: on rough ground every pair "hops" over the bumps at long drives); pairs that
    # never hop keep the observed fraction
    hops = np.isin(np.asarray(members(decode(ds["mode"])), dtype=object),
                   ["rotational-hopping", "ballistic"])
    hop_cell = np.broadcast_to(hops.any(axis=(-1, -2))[..., None], p_tip.shape)
    n_pair = tipped.shape[-1] * tipped.shape[-2]
    p_pair = (tipped.sum(axis=(-1, -2)) + 1.0) / (n_pair + 2.0)
    p_tip = np.where(hop_cell, (tipped.sum(axis=-1) + 2.0 * p_pair[..., None])
                     / (n_members + 2.0), p_tip)
    ok = ~tipped
    with np.errstate(invalid="ignore", divide="ignore"):
        n = ok.sum(axis=-1)
        d_mean = np.where(n > 0, np.where(ok, disp, 0.0).sum(-1) / np.maximum(n, 1), np.nan)
        dev = np.where(ok, disp - d_mean[..., None], 0.0)
        d_sd = np.where(n > 1, np.sqrt((dev * dev).sum(-1) / np.maximum(n - 1, 1)), np.nan)
    e_mean = np.nanmean(np.where(np.isfinite(energy), energy, np.nan), axis=-1)
    mm = decode(ds["mode_majority"])
    if "terrain.seed" in mm.dims:   # the class's majority: the first realization's
        mm = mm.isel({"terrain.seed": 0})
    modes = np.asarray(mm.transpose(*cells).values)
    return Surrogate(config, grid, d_mean, np.nan_to_num(d_sd, nan=0.0), e_mean, p_tip,
                     modes, key, source, members=np.where(ok, disp, np.nan))


def load_or_build(config: Config, grid: SurrogateGrid | None = None, *, rebuild: bool = False,
                  executor: str = "process", max_workers: int | None = None,
                  progress: bool = False, cache: bool = True) -> Surrogate:
    """The surrogate of ``config``: from the cache when it holds this config's map,
    else built (and cached)."""
    from bimodal.sweep import load_map, save_map

    grid = grid or SurrogateGrid()
    key = map_key(config, grid)
    path = cache_dir() / f"plan-map-{key}.nc"
    if cache and path.exists() and not rebuild:
        try:
            ds = load_map(path)
            s = from_map(config, grid, ds, key, str(path))
        except Exception:  # an unreadable cache file is rebuilt, not fatal
            from bimodal.util.outputs import forget_input

            forget_input(path)  # it is ours to replace
        else:
            return s.with_steady(steady_drives(s, cache=cache))
    if cache:
        # checked before the build, not found by the save after it: a cache that cannot be
        # written costs the caching, never the map (issue 22, class 1)
        why = _cache_writable(path.parent)
        if why:
            warnings.warn(f"bimodal: the planning map cannot be cached in {path.parent}"
                          f" ({why}); building it without caching", RuntimeWarning,
                          stacklevel=2)
            cache = False
    ckpt = path.with_name(path.name + ".checkpoint.jsonl") if cache else None
    from bimodal.sweep import SweepInterrupted

    try:
        ds = build_map(config, grid, executor=executor, max_workers=max_workers,
                       progress=progress, checkpoint=ckpt)
    except SweepInterrupted as exc:
        if ckpt is not None and exc.done:
            exc.args = (f"planning map interrupted: {exc.done} of {exc.total} cells finished"
                        f" and kept in {ckpt}; the same command again builds only the other"
                        f" {exc.total - exc.done}",)
        raise
    if cache:
        from bimodal.errors import OutputError

        try:
            save_map(ds, path)
        except OutputError as exc:  # a full disk: the map built is used all the same
            warnings.warn(f"bimodal: the planning map was built but not cached: {exc}",
                          RuntimeWarning, stacklevel=2)
            cache = False
        else:
            ckpt.unlink(missing_ok=True)
    s = from_map(config, grid, ds, key, str(path) if cache else "built, not cached")
    return s.with_steady(steady_drives(s, cache=cache))
