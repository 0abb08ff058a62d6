"""Startup hook: register bimodal's Gymnasium environments when Gymnasium is imported.

Installed beside ``bimodal`` with ``bimodal_gymnasium.pth``, which site.py runs at every
interpreter start. It costs one entry in ``sys.meta_path`` and imports nothing until
``gymnasium`` itself is imported; then, once Gymnasium's own module has run, it calls the
``bimodal`` entry point of the ``gymnasium.envs`` group (what Gymnasium 0.26-0.29 did
for every plugin and Gymnasium 1.x no longer does). A failure warns and never breaks
the import of Gymnasium. Stdlib only, outside the ``bimodal`` package on purpose:
importing that package at every start would cost tens of milliseconds.
"""

import sys

GROUP, NAME = "gymnasium.envs", "bimodal"


def _register() -> None:
    try:
        from importlib.metadata import entry_points

        for ep in entry_points(group=GROUP, name=NAME):
            ep.load()()
    except Exception as exc:
        import warnings

        warnings.warn(f"bimodal: its Gymnasium environments are not registered ({exc!r});"
                      " import bimodal.envs to register them", stacklevel=2)


class _AfterGymnasium:
    """A meta-path finder that only watches for ``gymnasium`` and then leaves."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        try:
            sys.meta_path.remove(self)
        except ValueError:
            return None
        from importlib.util import find_spec

        spec = find_spec(name)  # the ordinary finders
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        run = loader.exec_module

        def exec_module(module):
            run(module)
            _register()

        loader.exec_module = exec_module
        return spec


if "gymnasium" in sys.modules:  # imported before site ran (unusual): register now
    _register()
elif not any(isinstance(f, _AfterGymnasium) for f in sys.meta_path):
    sys.meta_path.insert(0, _AfterGymnasium())
