"""The multi-objective search: optuna's NSGA-II over a :class:`~.space.DesignSpec`.

State lives in a JournalStorage file (``study.journal``) under the output folder, so
``resume=True`` continues a search that stopped (Ctrl-C, a kill, a larger budget).

Determinism: trials run one at a time (n_jobs = 1), and the sampler of the k-th trial is a
fresh ``NSGAIISampler(seed=s_k)`` with ``s_k`` drawn from ``SeedSequence([seed, k])``, k
counting the *completed* trials before it. NSGA-II keeps its generations in the storage, not
in the sampler, so a resumed search asks exactly the trials an uninterrupted one would
have asked, whatever interrupted it (a trial a kill left running is marked failed and
asked again under the same k; the parents reach the children's strategy in trial order,
whether NSGA-II has just selected them or reads them from the study's cache).

Ctrl-C stops at once, keeping what finished: one at a time it interrupts the design being
evaluated, which is told failed and redone under its k on resume (as after a kill).

On a pool or Dask (``executor="process"`` / ``"dask"``, ``scheduler``) the trials of one
NSGA-II generation are asked together, evaluated in parallel on the sweep executors
(:func:`bimodal.sweep.executors.iter_records`) and told in order. That asks the same designs
as one at a time: a trial's generation and parents depend only on the completed trials of
the generations before it, and each trial's sampler is seeded by its k. Ctrl-C stops at once
there: the finished prefix of the generation is told, the rest is redone on resume.
"""

from __future__ import annotations

import contextlib
import json
import math
import signal
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bimodal.errors import ConfigError

from .objectives import CONSTRAINTS, evaluate
from .space import OBJECTIVES, DesignSpec

JOURNAL = "study.journal"
STUDY = "bimodal-design"
_IDENTITY = "bimodal.design"


@dataclass
class SearchState:
    """What a search did: its rows (one per completed trial, by trial order) and whether a
    Ctrl-C stopped it before the budget."""

    rows: list[dict[str, Any]]
    interrupted: bool
    new_trials: int
    times: list[tuple[int, float]]


def _storage(out: Path):
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # absolute: optuna's lock is a symlink to the journal's path as given, and a relative
    # one dangles, so its grace period never frees a lock a kill left behind
    path = (out / JOURNAL).resolve()
    _clear_stale_lock(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return JournalStorage(JournalFileBackend(str(path)))


def _clear_stale_lock(journal: Path, wait: float = 2.0) -> None:
    """Remove the journal's lock if it outlives ``wait`` seconds: a writer holds it for
    milliseconds, so it is a kill's leftover (one search per folder at a time)."""
    import os
    import time

    lock = journal.with_name(journal.name + ".lock")
    deadline = time.monotonic() + wait
    while os.path.lexists(lock):
        if time.monotonic() > deadline:
            lock.unlink(missing_ok=True)
            return
        time.sleep(0.05)


def trial_seed(seed: int, k: int) -> int:
    """The sampler seed of the k-th completed trial (0-based)."""
    import numpy as np

    return int(np.random.SeedSequence([seed, k]).generate_state(1)[0])


def _constraints(trial) -> list[float]:
    return list(trial.user_attrs.get("constraints", [1.0] * len(CONSTRAINTS)))


def _has_set_constraint() -> bool:
    import optuna

    return hasattr(optuna.trial.Trial, "set_constraint")   # optuna >= 5


def _sampler(spec: DesignSpec, seed: int, k: int):
    import optuna

    # optuna 5 reads the constraints a trial sets; optuna 4 asks constraints_func for them
    extra = {} if _has_set_constraint() else {"constraints_func": _constraints}
    sampler = optuna.samplers.NSGAIISampler(population_size=spec.population,
                                            seed=trial_seed(seed, k), **extra)
    # NSGA-II hands the children's strategy the parents in elite order when it has just
    # selected them (the first trial of a generation) and in trial order when it reads them
    # from the study's cache (every later one): a trial redone after a kill would read the
    # cache and breed other children. In trial order always, the designs do not depend on
    # which trial selected the parents.
    inner = sampler._child_generation_strategy

    def children(study, search_space, parents):
        return inner(study, search_space, sorted(parents, key=lambda t: t.number))

    sampler._child_generation_strategy = children
    return sampler


def _distributions(spec: DesignSpec) -> dict[str, Any]:
    from optuna.distributions import FloatDistribution

    return {v.name: FloatDistribution(v.lo, v.hi, log=v.log) for v in spec.variables}


def open_study(spec: DesignSpec, seed: int, out: Path, resume: bool):
    """Create the study under ``out`` or, with ``resume``, load it and check it is the same
    search (gravity, variables and bounds, objectives, runs, seed)."""
    import optuna
    from optuna.trial import TrialState

    journal = out / JOURNAL
    identity = json.dumps({**spec.identity(), "seed": seed}, sort_keys=True)
    if journal.exists() and not resume:
        raise ConfigError(f"--out {str(out)!r} holds a search already ({JOURNAL}): pass --resume"
                          " to continue it, or choose another folder")
    storage = _storage(out)
    directions = [OBJECTIVES[o][0] for o in spec.objectives]
    if resume and journal.exists():
        try:
            study = optuna.load_study(study_name=STUDY, storage=storage)
        except KeyError:
            raise ConfigError(f"--out {str(out)!r}: {JOURNAL} holds no bimodal design study")\
                from None
        if study.user_attrs.get(_IDENTITY) != identity:
            raise ConfigError(f"--resume: the search in {str(out)!r} was started with another"
                              " target, design file, objectives or seed; give the same ones"
                              " (or another --out)")
        # a trial a kill left running is redone under the same k
        for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,
                                                          TrialState.WAITING)):
            storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        return study
    study = optuna.create_study(study_name=STUDY, storage=storage, directions=directions)
    study.set_user_attr(_IDENTITY, identity)
    return study


def _row(trial) -> dict[str, Any]:
    a = trial.user_attrs
    # the design's index among the completed trials, not optuna's trial number: a trial a
    # kill interrupted takes a number and is redone under the next one
    return {"design": a["index"], **trial.params, **dict(zip(a["objectives"], trial.values,
                                                              strict=True)),
            **dict(zip(a.get("constraint_names", CONSTRAINTS), a["constraints"], strict=True)),
            "feasible": all(c <= 0 for c in a["constraints"]), **a.get("details", {})}


def completed_rows(study) -> list[dict[str, Any]]:
    from optuna.trial import TrialState

    return [_row(t) for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]


class _StopFlag:
    """Ctrl-C sets the flag; while a design is being evaluated (its simulations, which can
    take minutes) it also interrupts the evaluation at once: the trial is then marked failed
    and is asked again under the same k on --resume, as after a kill (issue 22, class 2:
    stop within a second). Outside an evaluation (recording a trial, writing the outputs)
    the loop stops after that step; a second Ctrl-C interrupts at once."""

    def __init__(self) -> None:
        self.set = False
        self.evaluating = False
        self._old: Any = None

    def _handler(self, signum, frame) -> None:
        first, self.set = not self.set, True
        if not first or self.evaluating:
            raise KeyboardInterrupt

    def __enter__(self) -> _StopFlag:
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)


@dataclass(frozen=True)
class DesignTask:
    """One design for a worker (picklable): its k, the search and the variables' values."""

    flat: int
    spec: DesignSpec
    params: dict[str, float]


def evaluate_task(task: DesignTask) -> dict[str, Any]:
    """A worker's evaluation of one design, as a JSON-ready record (``flat`` = k)."""
    ev = evaluate(task.spec, task.params)
    return {"flat": task.flat, "values": ev.values, "constraints": ev.constraints,
            "details": ev.details}


def _tell(study, spec: DesignSpec, seed: int, trial, k: int, values: dict[str, float],
          constraints: dict[str, float], details: dict[str, Any]) -> None:
    study.sampler = _sampler(spec, seed, k)   # the trial's own, as one at a time
    cons = [constraints[c] for c in spec.constraints]
    trial.set_user_attr("index", k)
    trial.set_user_attr("objectives", list(spec.objectives))
    trial.set_user_attr("constraints", cons)
    if spec.constraints != CONSTRAINTS:   # absent otherwise: older journals read the same
        trial.set_user_attr("constraint_names", list(spec.constraints))
    if _has_set_constraint():
        for name, value in zip(spec.constraints, cons, strict=True):
            trial.set_constraint(name, value)
    trial.set_user_attr("details", {a: b for a, b in details.items() if a != "wall_time"})
    trial.set_user_attr("wall_time", details.get("wall_time", math.nan))
    study.tell(trial, [values[o] for o in spec.objectives])


def run_search(spec: DesignSpec, *, budget: int, seed: int, out: Path, resume: bool = False,
               progress: bool = True, on_trial=None, executor: Any = "serial",
               max_workers: int | None = None, scheduler: str | None = None) -> SearchState:
    """Run trials until ``budget`` trials are complete (or Ctrl-C); ``on_trial(rows)`` after
    each trial (the outputs are rewritten there, so a kill loses at most the running trial).
    ``executor``: ``serial`` (one trial at a time, in this process), ``process`` or ``dask``
    (a generation at a time on the sweep executors), or an Executor / Dask client."""
    from optuna.trial import TrialState
    from tqdm.auto import tqdm

    study = open_study(spec, seed, out, resume)
    dists = _distributions(spec)
    done = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    new = 0
    bar = tqdm(total=budget, initial=min(done, budget), disable=not progress, unit="design",
               desc="design", dynamic_ncols=True)
    if not (executor == "serial" and scheduler is None):
        try:
            with _WaitInterrupt() as stop:
                done, new, interrupted = _run_generations(
                    study, spec, dists, seed, done, budget, bar, on_trial, executor,
                    max_workers, scheduler, stop)
        finally:
            bar.close()
        return SearchState(completed_rows(study), interrupted, new, wall_times(study))
    try:
        with _StopFlag() as stop:
            while done < budget and not stop.set:
                study.sampler = _sampler(spec, seed, done)
                trial = study.ask(dists)
                params = {v.name: trial.params[v.name] for v in spec.variables}
                stop.evaluating = True
                try:
                    ev = evaluate(spec, params)
                except KeyboardInterrupt:
                    stop.evaluating = False
                    if not stop.set:   # not ours (SIGTERM through the CLI's handler): as a kill
                        raise
                    study.tell(trial, state=TrialState.FAIL)   # redone under the same k
                    break
                stop.evaluating = False
                _tell(study, spec, seed, trial, done, ev.values, ev.constraints, ev.details)
                done += 1
                new += 1
                bar.update(1)
                bar.set_postfix_str("feasible" if ev.feasible else "infeasible")
                if on_trial is not None:
                    on_trial(completed_rows(study), study)
            interrupted = stop.set and done < budget
    finally:
        bar.close()
    return SearchState(completed_rows(study), interrupted, new, wall_times(study))


class _WaitInterrupt(_StopFlag):
    """Ctrl-C interrupts the wait for a generation at once (KeyboardInterrupt while
    ``waiting``) and is only noted while trials are asked or told, which then stop cleanly."""

    waiting = False

    def _handler(self, signum, frame) -> None:
        first, self.set = not self.set, True
        if not first or self.waiting:   # a second one interrupts wherever it lands
            raise KeyboardInterrupt


def _run_generations(study, spec: DesignSpec, dists, seed: int, done: int, budget: int, bar,
                     on_trial, executor: Any, max_workers: int | None,
                     scheduler: str | None, stop: _WaitInterrupt) -> tuple[int, int, bool]:
    """The parallel path of :func:`run_search`: (completed, new, interrupted)."""
    from optuna.trial import TrialState

    from bimodal.sweep.executors import iter_records

    new = 0
    while done < budget and not stop.set:
        # up to the end of the current generation: its parents are all complete
        n = min(spec.population - done % spec.population, budget - done)
        trials = []
        for i in range(n):
            study.sampler = _sampler(spec, seed, done + i)
            trials.append(study.ask(dists))
        tasks = [DesignTask(done + i, spec, {v.name: t.params[v.name] for v in spec.variables})
                 for i, t in enumerate(trials)]
        got: dict[int, dict[str, Any]] = {}
        gen = iter_records(tasks, executor, max_workers=max_workers, scheduler=scheduler,
                           fn=evaluate_task)
        try:
            with contextlib.closing(gen):
                stop.waiting = True
                for rec in gen:
                    got[rec["flat"]] = rec
                    bar.update(1)
                    if stop.set:
                        break
                stop.waiting = False
        except KeyboardInterrupt:
            stop.set = True
        finally:
            stop.waiting = False
        interrupted = stop.set
        # told in order; after the first gap nothing is told (redone on resume under its k)
        for i, trial in enumerate(trials):
            rec = got.get(done)
            if rec is None:
                for t in trials[i:]:
                    study.tell(t, state=TrialState.FAIL)
                interrupted = True
                break
            _tell(study, spec, seed, trial, done, rec["values"], rec["constraints"],
                  rec["details"])
            done += 1
            new += 1
            if on_trial is not None:
                on_trial(completed_rows(study), study)
        if interrupted:
            return done, new, done < budget
    return done, new, stop.set and done < budget


def wall_times(study) -> list[tuple[int, float]]:
    from optuna.trial import TrialState

    return [(t.user_attrs["index"], float(t.user_attrs.get("wall_time", math.nan)))
            for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
