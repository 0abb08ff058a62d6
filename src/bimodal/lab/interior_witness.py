"""An exact verdict on ``map_interior_agreement`` from a few cells of the full map: a witness.

The claim (:func:`bimodal.analysis.map_claims.interior_agreement`) holds when every cell of
the 21 x 21 map whose neighbours inside the grid (4, or 3 and 2 on its edges and corners)
share its majority mode has at least 3 of 4 of its phases on that mode. So one *witness*, a
cell with all its in-grid neighbours on its mode and an agreement below the threshold,
makes the claim fail; checking it needs that cell and its neighbours only (5 cells x 8
phases), not the 441 cells of the map.

:func:`search` looks for one: it takes cells in a priority order (``targets``: those that
failed on other candidates first), runs each, and when one's agreement is low runs its
neighbours one by one until one has another mode (not interior) or all share it (a witness).
After every newly run cell each cell whose in-grid neighbours are all known is tested, as
:func:`~bimodal.analysis.map_claims.interior` would (string equality of the majority modes,
ties already broken by :func:`~bimodal.sweep.reduce_members`). With no witness among the
targets it runs the remaining cells in batches (``batches``) and, with every cell known and
still no witness, measures the claim by :func:`~bimodal.analysis.map_claims.interior_agreement`
itself on the completed map.

:func:`cell_runner` runs cells as the full-map mode of ``identify geometry`` runs its map
(:func:`bimodal.lab.geometry_claims.map_runs` on a part of the same grid: same configs,
phases and packed inputs, each run bit for bit the full map's) and reads each cell's mode and
agreement as the claim reads them.

>>> modes = [["a", "a", "b"], ["a", "a", "b"]]
>>> agree = [[0.5, 0.5, 1.0], [1.0, 1.0, 1.0]]
>>> r = search((2, 3), [(0, 1), (0, 0)], table_runner(modes, agree))
>>> r.witness, r.verdict, r.order  # (0, 1) is next to the "b" at (0, 2): not interior
((0, 0), 'fail', [(0, 1), (1, 1), (0, 0), (0, 2), (1, 0)])
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from bimodal.analysis.map_claims import AGREEMENT

Cell = tuple[int, int]
"""(force index, torque index) of the map, both axes increasing."""

Runner = Callable[[list[Cell]], dict[Cell, tuple[str, float]]]
"""Runs cells and returns each one's (majority mode, agreement)."""


def neighbours(cell: Cell, shape: tuple[int, int]) -> list[Cell]:
    """The 4-neighbours of ``cell`` inside a grid of ``shape`` (fewer on its edges).

    >>> neighbours((0, 0), (3, 3))
    [(1, 0), (0, 1)]
    """
    i, j = cell
    return [(a, b) for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
            if 0 <= a < shape[0] and 0 <= b < shape[1]]


@dataclass
class Result:
    """What :func:`search` found.

    ``verdict`` is ``"fail"`` with a ``witness`` (exact: the claim's value, the least
    agreement of an interior cell, is at most the witness's), else the claim measured on
    the completed map (``"pass"`` or ``"fail"``, ``value`` and ``text`` from
    :func:`~bimodal.analysis.map_claims.interior_agreement`).
    """

    verdict: str
    witness: Cell | None
    known: dict[Cell, tuple[str, float]]
    order: list[Cell] = field(default_factory=list)
    value: float | None = None
    text: str = ""

    def neighbour_modes(self, shape: tuple[int, int]) -> list[str]:
        """The witness's neighbours' modes (empty without a witness)."""
        if self.witness is None:
            return []
        return [self.known[n][0] for n in neighbours(self.witness, shape)]


def is_witness(cell: Cell, known: dict[Cell, tuple[str, float]], shape: tuple[int, int],
               threshold: float = AGREEMENT) -> bool:
    """Whether ``cell`` and all its in-grid neighbours are known, the neighbours share its
    mode and its agreement is below ``threshold``."""
    if cell not in known or not known[cell][1] < threshold:
        return False
    around = neighbours(cell, shape)
    return all(n in known and known[n][0] == known[cell][0] for n in around)


def search(shape: tuple[int, int], targets: Sequence[Cell], run: Runner,
           threshold: float = AGREEMENT,
           batches: Callable[[list[Cell]], Iterable[list[Cell]]] | None = None,
           force: Sequence[float] | None = None, torque: Sequence[float] | None = None
           ) -> Result:
    """Look for a witness (module docstring); ``targets`` first, then the other cells in
    ``batches`` (default: one batch per torque, highest first), then the claim itself on the
    completed map (``force``, ``torque``: its axes, default the indices)."""
    from bimodal.analysis import map_claims as mc
    from bimodal.analysis.paper import CLAIMS

    known: dict[Cell, tuple[str, float]] = {}
    order: list[Cell] = []

    def learn(cells: list[Cell]) -> Cell | None:
        new = [c for c in dict.fromkeys(cells) if c not in known]
        if not new:
            return None
        got = run(new)
        for c in new:
            known[c] = got[c]
            order.append(c)
        for c in new:   # only a new cell or one next to it can have become a witness
            for x in (c, *neighbours(c, shape)):
                if is_witness(x, known, shape, threshold):
                    return x
        return None

    def done(w: Cell) -> Result:
        return Result("fail", w, known, order, known[w][1])

    for c in targets:
        if (w := learn([c])) is not None:
            return done(w)
        if not known[c][1] < threshold:
            continue
        for n in neighbours(c, shape):
            if (w := learn([n])) is not None:
                return done(w)
            if known[n][0] != known[c][0]:
                break
    rest = [(i, j) for i in range(shape[0]) for j in range(shape[1]) if (i, j) not in known]
    for batch in (batches or by_torque)(rest):
        if (w := learn(batch)) is not None:
            return done(w)
    names = [[known[(i, j)][0] for j in range(shape[1])] for i in range(shape[0])]
    agree = [[known[(i, j)][1] for j in range(shape[1])] for i in range(shape[0])]
    m = mc.interior_agreement(mc.mode_map(
        names, force=list(force) if force is not None else list(range(shape[0])),
        torque=list(torque) if torque is not None else list(range(shape[1])),
        probability=agree), threshold)
    verdict = "pass" if CLAIMS["map_interior_agreement"].holds(m.value) else "fail"
    return Result(verdict, None, known, order, m.value, m.text)


def by_torque(cells: list[Cell]) -> list[list[Cell]]:
    """The cells in one batch per torque index, highest torque first (short motor ramps
    first; a batch's forces share their ramp)."""
    rows: dict[int, list[Cell]] = {}
    for c in cells:
        rows.setdefault(c[1], []).append(c)
    return [sorted(rows[j]) for j in sorted(rows, reverse=True)]


def table_runner(modes: Sequence[Sequence[str]], agree: Sequence[Sequence[float]]) -> Runner:
    """A runner that reads cells off given arrays (for tests and examples)."""
    def run(cells: list[Cell]) -> dict[Cell, tuple[str, float]]:
        return {(i, j): (str(modes[i][j]), float(agree[i][j])) for i, j in cells}
    return run


def full_axes() -> tuple[list[float], list[float]]:
    """F_Md (N) and T_Md (N m) of the full map (:data:`~.geometry_claims.FULL_GRID`)."""
    from bimodal.lab.geometry_claims import FULL_GRID
    from bimodal.sweep import Grid

    g = Grid.from_mapping({"force": FULL_GRID[0], "torque": FULL_GRID[1]})
    f, t = g.axes
    return [float(v) for v in f.values], [float(v) for v in t.values]


@dataclass
class CellRunner:
    """Runs cells of the full map (:func:`cell_runner`); counts runs, keeps their data if
    asked (``keep``: the unreduced runs of each call, for a comparison with a full map)."""

    hop_base: Any
    phases: int
    force: list[float]
    torque: list[float]
    keep: bool = False
    runs: int = 0
    kept: list[Any] = field(default_factory=list)

    def __call__(self, cells: list[Cell]) -> dict[Cell, tuple[str, float]]:
        from bimodal.analysis.map_claims import _grid
        from bimodal.lab.geometry_claims import map_runs
        from bimodal.sweep import reduce_members

        out: dict[Cell, tuple[str, float]] = {}
        for row in by_torque(cells):
            j = row[0][1]
            forces = [self.force[i] for i, _ in row]
            ds = map_runs(self.hop_base, {"force": forces, "torque": [self.torque[j]]},
                          self.phases)
            self.runs += len(row) * self.phases
            if self.keep:
                self.kept.append(ds)
            fvals, _t, modes, agree, *_ = _grid(reduce_members(ds))
            at = {float(v): k for k, v in enumerate(fvals)}
            for i, _ in row:
                k = at[self.force[i]]
                out[(i, j)] = (str(modes[k, 0]), float(agree[k, 0]))
        return out


def cell_runner(hop_base: Any, phases: int = 8, keep: bool = False) -> CellRunner:
    """A runner of the full map's cells for a candidate's hopping config (``hop_base``, its
    geometry applied) at ``phases`` phases."""
    force, torque = full_axes()
    return CellRunner(hop_base, phases, force, torque, keep)
