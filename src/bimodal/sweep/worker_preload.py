"""What the process pool's fork server loads before it forks any worker: the model and
the compiled core, loaded from numba's cache by one short run (:func:`.executors.warm_up`).

Each worker is forked from the fork server, so it inherits the loaded kernels instead of
loading them again (about half a CPU second a worker, issue 21); the fork server lives as
long as the process that started it, so every pool of a ``bimodal reproduce`` forks from
the same loaded server. Imported anywhere else, this module does nothing.
"""

from __future__ import annotations

from bimodal.util.lifeline import in_forkserver

if in_forkserver():
    from .executors import warm_up

    warm_up()
