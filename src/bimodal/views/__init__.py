"""Figures and animations of runs and maps (matplotlib, loaded lazily).

Layer 4: imports the model and the analysis; takes results and maps as data (their types
only for type checking), so result objects can offer ``.plot()`` and ``.animate()`` (the
python-control pattern). Never selects a matplotlib backend: the CLI does.
"""
