"""An exact verdict on ``map_hopping_above_vibration`` from some columns of the full map.

The claim (:func:`bimodal.analysis.map_claims.hopping_above_vibration`, band: 1) holds when
at every force F_Md > 0 of the map both the hopping and the vibration region have cells and
every hopping cell's torque exceeds every vibration cell's. Each force is tested on its own
column of cells alone, so one column that fails the test (a *witness*) makes the claim fail;
it needs that column's 21 cells, not the map's 441.

:func:`search` runs the columns F_Md > 0 one at a time in a given order (lowest force first
by default: where the hopping region is missing on the candidates run so far) and tests
each by ``hopping_above_vibration`` itself on a map of that column alone; the first column
that fails ends the search. With every column passing, the claim is measured by the same
function on the map of all columns F_Md > 0 (the F_Md = 0 column does not enter it).

>>> modes = [["micro-hopping", "rotational-hopping"], ["micro-hopping", "tilted"]]
>>> r = search((2, 2), table_runner(modes, [[1.0, 1.0], [1.0, 1.0]]), force=[1.0, 2.0],
...            torque=[0.003, 0.02])
>>> r.verdict, r.witness, r.text
('fail', 1, '0 of 1 forces; 2 N: no hopping cell')
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from bimodal.lab.interior_witness import Cell, Runner, table_runner

__all__ = ["Result", "search", "table_runner"]


@dataclass
class Result:
    """What :func:`search` found: ``verdict`` ``"fail"`` with the ``witness`` column (its
    force index) and the claim's text on it, or the claim on all columns F_Md > 0
    (``value``, ``text``)."""

    verdict: str
    witness: int | None
    known: dict[Cell, tuple[str, float]]
    value: float
    text: str
    columns: list[int] = field(default_factory=list)


def _column_claim(names: list[list[str]], force: Sequence[float], torque: Sequence[float]):
    from bimodal.analysis import map_claims as mc

    return mc.hopping_above_vibration(mc.mode_map(names, force=list(force),
                                                  torque=list(torque)))


def search(shape: tuple[int, int], run: Runner, force: Sequence[float],
           torque: Sequence[float], columns: Sequence[int] | None = None,
           alone: int | None = None) -> Result:
    """Look for a failing column (module docstring); ``columns``: the force indices in the
    order to try (default: increasing force), the forces F_Md <= 0 left out. After ``alone``
    columns run one by one without a witness (default: all), the rest of the columns
    F_Md > 0 are run at once, a torque row at a time (the forces of a row share their motor
    ramp), and then tested in the same order."""
    from bimodal.analysis.paper import CLAIMS
    from bimodal.lab.interior_witness import by_torque

    known: dict[Cell, tuple[str, float]] = {}
    order = [i for i in (columns if columns is not None else range(shape[0]))
             if force[i] > 0]
    rest = [i for i in range(shape[0]) if force[i] > 0 and i not in order]
    tried = []
    for k, i in enumerate([*dict.fromkeys(order), *rest]):
        if alone is not None and k == alone:
            left = [(a, j) for a in range(shape[0]) if force[a] > 0
                    for j in range(shape[1]) if (a, j) not in known]
            for row in by_torque(left):
                known.update(run(row))
        todo = [(i, j) for j in range(shape[1]) if (i, j) not in known]
        if todo:
            known.update(run(todo))
        tried.append(i)
        m = _column_claim([[known[(i, j)][0] for j in range(shape[1])]], [force[i]], torque)
        if not CLAIMS["map_hopping_above_vibration"].holds(m.value):
            return Result("fail", i, known, m.value, m.text, tried)
    cols = [i for i in range(shape[0]) if force[i] > 0]
    if not cols:   # as the claim says of such a map, without a map of no column
        return Result("fail", None, known, float("nan"), "no force F_Md > 0", tried)
    m = _column_claim([[known[(i, j)][0] for j in range(shape[1])] for i in cols],
                      [force[i] for i in cols], torque)
    verdict = "pass" if CLAIMS["map_hopping_above_vibration"].holds(m.value) else "fail"
    return Result(verdict, None, known, m.value, m.text, tried)
