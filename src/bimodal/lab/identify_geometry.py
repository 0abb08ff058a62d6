"""``bimodal identify geometry``: the robot's unpublished numbers, identified reproducibly.

The paper does not give where on the side the rods are attached, where the CoM sits in the
square or where the motor axis is, and it assumes the corner's tangential stiffness ratio
and damping. This module searches those seven numbers (:mod:`~bimodal.lab.geometry_space`),
and nothing the paper states, against the paper's claims computed on ensemble means over
initial eccentric phases (:mod:`~bimodal.lab.geometry_claims`); the report, the trade-off
and the uniqueness of the answer are in :mod:`~bimodal.lab.geometry_report`.

The optimiser is scipy's :func:`~scipy.optimize.differential_evolution` (bounded continuous
box, no derivatives, deterministic under a seed, and its ``workers=`` takes a map callable,
so each generation runs on the sweep executors). The scalar it minimises is
:func:`~bimodal.lab.geometry_claims.objective`: the number of failed claims plus the mean
squashed distance outside the bands (below 1, so one more failed claim always costs more
than any distance). Every evaluated candidate is written to a JSON-lines checkpoint; with
the same seed DE proposes the same candidates again, so a resumed run reads their scores
back and ends bit-identically where an uninterrupted one does. See docs/identification.md.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bimodal.errors import CheckpointError
from bimodal.lab.geometry_claims import (  # noqa: F401 - the public face of the search
    FULL_GRID,
    MAP_CLAIMS_MODES,
    NOT_SCORED,
    PROXY,
    SCORED,
    CandidateTask,
    Settings,
    band_distance,
    band_scale,
    claims_from_ensembles,
    claims_from_maps,
    evaluate,
    measured_on,
    n_failed,
    objective,
    run_maps,
)
from bimodal.lab.geometry_space import (  # noqa: F401
    KEYS,
    NAMES,
    UNITS,
    apply_geometry,
    axis_limit,
    bounds,
    check_geometry,
    check_in_bounds,
    describe,
    geometry_of,
    population_size,
    roots_at,
    side_limit,
)
from bimodal.model.params import Config, ConfigError

# --- checkpoint ---------------------------------------------------------------------------

FORMAT = "bimodal-identify-geometry-checkpoint"
FORMAT_VERSION = 2


def make_header(vib_base: Config, hop_base: Config, settings: Settings, seed: int,
                popsize: int, box: Sequence[tuple[float, float]], x0: Sequence[float] | None,
                version: str) -> dict[str, Any]:
    """Header of a checkpoint; its fingerprint is what must match for ``--resume``.

    The budget is not part of it: DE proposes the same candidates whatever the budget,
    so a run can be resumed with a larger one.
    """
    from bimodal.model.config_io import to_toml

    h: dict[str, Any] = {"format": FORMAT, "format_version": FORMAT_VERSION,
                         "bimodal_version": version, "vibration_config": to_toml(vib_base),
                         "hopping_config": to_toml(hop_base), "settings": settings.to_json(),
                         "seed": seed, "popsize": popsize, "bounds": [list(b) for b in box],
                         "x0": None if x0 is None else list(x0), "names": list(NAMES)}
    # what the candidates' scores depend on: the physics the core sees and the run settings,
    # not the TOML text (a new config section at its neutral default must not void a resume)
    key = {k: v for k, v in h.items()
           if k not in ("format", "vibration_config", "hopping_config", "bimodal_version")}
    from bimodal.core import source_digest

    key["core"] = source_digest()  # the kernels themselves: changed code, new scores
    # the searched keys and the initial phase are set by each candidate and member, so the
    # base's own values of them change no score (a preset adopting a result keeps resumes)
    key["vibration_physics"] = physics_fingerprint(searched_out(vib_base, box))
    key["hopping_physics"] = physics_fingerprint(searched_out(hop_base, box))
    h["fingerprint"] = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
    return h


def searched_out(config: Config, box: Sequence[tuple[float, float]]) -> Config:
    """``config`` with what a candidate sets replaced by neutral values: the geometry by the
    middle of the search box, the initial phase by 0."""
    mid = [0.5 * (lo + hi) for lo, hi in box]
    return apply_geometry(config, mid).replace(**{"motor.theta_M0": 0.0})


def physics_fingerprint(config: Config) -> str:
    """SHA-256 of what a run of ``config`` depends on: the core's packed arrays (SI units,
    algorithm codes, the ground profile) and the run settings that are not packed."""
    import numpy as np

    from bimodal.simulation.engine import pack

    inp = pack(config)
    d = hashlib.sha256()
    for a in (inp.p, inp.rods, inp.corners, inp.prof):
        d.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    extra = {"sim": config.to_dict()["sim"], "command": config.to_dict()["command"],
             "theta_M0": config.motor.theta_M0}
    d.update(json.dumps(extra, sort_keys=True, default=str).encode())
    return d.hexdigest()


class Checkpoint:
    """Append-only JSON lines: the header, then one record per evaluated candidate.

    Each line is written whole, flushed and fsynced before the candidate counts as done; a
    torn last line (killed mid-write) is dropped on resume; an exclusive ``flock`` keeps a
    second run from appending to the same file.
    """

    def __init__(self, path: str | Path, header: dict[str, Any], *, resume: bool = False,
                 overwrite: bool = False):
        p = Path(path)
        if p.exists() and not (resume or overwrite):
            raise CheckpointError(f"a checkpoint exists: {p}; pass --resume to go on from it, or"
                              " --overwrite to start again")
        self.path = p
        self.records: list[dict[str, Any]] = []
        self._fh = open(p, "a+b")  # noqa: SIM115 - kept open for appends; closed by close()
        try:
            try:
                fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(f"checkpoint {p} is in use by another running"
                                  " identification") from None
            self._fh.seek(0)
            data = self._fh.read()
            if overwrite or not data.strip():
                self._fh.truncate(0)
                self._write(header)
            else:
                lines = data.split(b"\n")
                good = len(data) - len(lines[-1])
                try:
                    old = json.loads(lines[0])
                    recs = [json.loads(line) for line in lines[1:-1]]
                except (json.JSONDecodeError, IndexError, RecursionError):
                    raise ConfigError(f"checkpoint {p} is corrupt: delete it, or pass"
                                      " --overwrite") from None
                if old.get("format") != FORMAT:
                    raise ConfigError(f"{p} is not an identify-geometry checkpoint")
                if old.get("fingerprint") != header["fingerprint"]:
                    diff = [k for k in header if k != "fingerprint" and old.get(k) != header[k]]
                    raise ConfigError(f"checkpoint {p} belongs to a different identification"
                                      f" (differs in {', '.join(diff) or 'fingerprint'});"
                                      " refusing to resume: pass --overwrite to start again")
                self.records = recs
                if good != len(data):
                    self._fh.truncate(good)
                    os.fsync(self._fh.fileno())
            self._fh.seek(0, os.SEEK_END)
        except BaseException:
            self._fh.close()
            raise

    def _write(self, obj: dict[str, Any]) -> None:
        from bimodal.sweep.checkpoint import write_durable_line

        write_durable_line(self._fh, obj)

    def append(self, record: dict[str, Any]) -> None:
        """Write one evaluated candidate durably."""
        self._write(record)
        self.records.append(record)

    def close(self) -> None:
        from bimodal.sweep.checkpoint import release_and_close

        self._fh = release_and_close(self._fh)


def checkpoint_path(out: str | Path) -> Path:
    """The checkpoint beside the output TOML: ``OUT.toml.checkpoint.jsonl``."""
    p = Path(out)
    return p.with_name(p.name + ".checkpoint.jsonl")


# --- the driver ---------------------------------------------------------------------------

class Interrupted(Exception):
    """The identification stopped early (Ctrl-C, SIGTERM); the checkpoint keeps every
    evaluated candidate."""

    def __init__(self, done: int, path: Path):
        super().__init__(f"interrupted after {done} candidates; they are kept in {path}: run"
                         " the same command with --resume to go on")


class _Evaluations:
    """The map callable handed to DE as ``workers``: each generation's candidates come from
    the checkpoint when it has them (a resumed run) or run on the sweep executors."""

    def __init__(self, ck: Checkpoint, make_task: Callable[[int, tuple], CandidateTask],
                 executor: Any, max_workers: int | None, scheduler: str | None, bar: Any):
        self.ck = ck
        self.cache = {tuple(r["x"]): r for r in ck.records}
        self.make_task = make_task
        self.executor, self.max_workers, self.scheduler = executor, max_workers, scheduler
        self.bar = bar
        self.counter = 0
        self.order: list[dict[str, Any]] = []

    def __call__(self, func: Any, iterable: Any) -> list[float]:
        from bimodal.sweep.executors import iter_records

        xs = [tuple(float(v) for v in x) for x in iterable]
        recs: list[dict[str, Any] | None] = [None] * len(xs)
        tasks, slot = [], {}
        for i, x in enumerate(xs):
            k = self.counter
            self.counter += 1
            rec = self.cache.get(x)   # a resumed run (or a repeated proposal)
            if rec is not None:
                recs[i] = rec
                self.bar.update(1)
            else:
                tasks.append(self.make_task(k, x))
                slot[k] = i
        gen = iter_records(tasks, self.executor, max_workers=self.max_workers,
                           scheduler=self.scheduler, fn=evaluate)
        with contextlib.closing(gen):
            for rec in gen:   # completion order: each one durable before it counts
                self.ck.append(rec)
                self.cache.setdefault(tuple(rec["x"]), rec)
                recs[slot[rec["flat"]]] = rec
                self.bar.update(1)
        self.order.extend(recs)  # type: ignore[arg-type]  # proposal order
        return [float(r["score"]) for r in recs]  # type: ignore[index]


@dataclass
class Identification:
    """The outcome: the best candidate and every evaluated one, in proposal order."""

    best: dict[str, Any]
    records: list[dict[str, Any]]
    settings: Settings
    seed: int
    budget: int
    popsize: int
    bounds: list[tuple[float, float]]
    generations: int
    wall_time: float
    evaluated_now: int
    x0: tuple[float, ...] | None = None
    message: str = field(default="")

    def geometry(self) -> dict[str, float]:
        return dict(zip(NAMES, self.best["x"], strict=True))


def _objective_unused(x: Any) -> float:  # DE's func; the map callable never calls it
    raise RuntimeError("identify geometry evaluates candidates through its workers map")


MAX_BUDGET = 100_000
"""Most candidates a search may be asked for: each runs an ensemble of simulations, so more
is a typo, and the scores it keeps grow with it (issue 22, class 7)."""


def identify(vib_base: Config, hop_base: Config, *, seed: int, budget: int = 200,
             popsize: int = 4, settings: Settings | None = None,
             x0: Sequence[float] | None = None, checkpoint: str | Path,
             resume: bool = False, overwrite: bool = False, executor: Any = "process",
             max_workers: int | None = None, scheduler: str | None = None,
             progress: bool = True) -> Identification:
    """Identify the geometry by differential evolution; see the module docstring.

    Parameters
    ----------
    vib_base, hop_base : Config
        The vibration (Sec. 3) and hopping (Sec. 4, 5) setups each candidate's geometry is
        put into (usually :func:`~bimodal.model.params.vibration_preset` and
        :func:`~bimodal.model.params.hopping_preset`, with any user overrides).
    seed : int
        Seed of DE; the same seed gives the same candidates and result.
    budget : int
        Most candidates evaluated: ``budget // population`` generations of the population
        (``population_size(popsize)``), the first the Latin-hypercube start.
    popsize : int
        scipy's ``popsize`` (population = popsize x 5).
    settings : Settings, optional
        What each candidate runs (default :class:`Settings`).
    x0 : sequence of float, optional
        A starting geometry (replaces one member of the first generation).
    checkpoint : path
        JSON-lines file of every evaluated candidate.
    resume, overwrite : bool
        Go on from an existing checkpoint of the same identification / discard it.
    executor, max_workers, scheduler
        As for :func:`bimodal.sweep.sweep`.
    progress : bool
        tqdm bar on stderr.

    Raises
    ------
    ConfigError
        For bad input, before anything runs. :class:`Interrupted` on Ctrl-C.
    """
    import numpy as np
    from scipy.optimize import differential_evolution
    from tqdm.auto import tqdm

    from bimodal import __version__

    settings = settings or Settings()
    settings.validate(vib_base)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed = {seed!r} is out of range: must be an integer >= 0")
    if isinstance(popsize, bool) or not isinstance(popsize, int) or not 1 <= popsize <= 100:
        raise ConfigError(f"popsize = {popsize!r} is out of range: must be an integer from 1"
                          " to 100")
    pop = population_size(popsize)
    if (isinstance(budget, bool) or not isinstance(budget, int)
            or not pop <= budget <= MAX_BUDGET):
        raise ConfigError(f"budget = {budget!r} is out of range: must be an integer from {pop}"
                          f" (one generation of the population, popsize {popsize} x"
                          f" {len(NAMES)}) to {MAX_BUDGET}")
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite exclude each other")
    from bimodal.sweep.executors import check_executor

    check_executor(executor, max_workers, scheduler)   # before the checkpoint exists
    box = bounds(vib_base)
    if x0 is not None:
        x0 = tuple(float(v) for v in x0)
        check_in_bounds(x0, box)
        apply_geometry(vib_base, x0)
    generations = budget // pop
    header = make_header(vib_base, hop_base, settings, seed, popsize, box, x0, __version__)
    ck = Checkpoint(checkpoint, header, resume=resume, overwrite=overwrite)
    had = len(ck.records)

    def make_task(k: int, x: tuple) -> CandidateTask:
        return CandidateTask(k, x, vib_base, hop_base, settings)

    t0 = time.perf_counter()
    bar = tqdm(total=generations * pop, disable=not progress, unit="cand",
               desc="identify geometry")
    ev = _Evaluations(ck, make_task, executor, max_workers, scheduler, bar)
    try:
        res = differential_evolution(
            _objective_unused, box, rng=np.random.default_rng(seed), popsize=popsize,
            maxiter=generations - 1, polish=False, updating="deferred", workers=ev,
            x0=None if x0 is None else np.array(x0), init="latinhypercube")
    except KeyboardInterrupt:
        raise Interrupted(len(ck.records), ck.path) from None
    finally:
        bar.close()
        ck.close()
    records = ev.order
    # the lowest score, the earliest on ties: DE's best member (its selection is greedy)
    best = min(records, key=lambda r: (r["score"], r["flat"]))
    return Identification(best, records, settings, seed, budget, popsize, box,
                          int(res.nit) + 1, time.perf_counter() - t0,
                          len(ck.records) - had, x0, str(res.message))


from bimodal.lab.geometry_report import (  # noqa: E402,F401 - results of an Identification
    best_per_claim,
    claims_rows,
    geometry_toml,
    non_dominated,
    report_data,
    report_markdown,
    uniqueness,
    write_outputs,
)
