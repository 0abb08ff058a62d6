"""The course on rough ground (issue 24): a step composed with rough ground as a profile.

benchmarks/plan_course.py --rough-rms R writes, per trip seed, the rough ground of that
terrain seed with the step added (model/terrain.rough_with_step) as a ``profile`` CSV;
the table it prints is in docs/planning.md ("The course on rough ground"). Here: the
composed ground is the rough ground plus the step (its height at the step, its texture
away from it), the planner's analysis finds the step on it, and the script refuses bad
values of its options in one line.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.model.params import Terrain
from bimodal.model.terrain import heights, rough_with_step, write_profile_csv
from bimodal.planning import terrain_plan as tp

ROOT = Path(__file__).resolve().parents[1]
H, X, RMS = 0.01, 0.3, 0.001


def _profile(tmp_path, seed, H=H):
    t = Terrain(kind="rough", rms=RMS, correlation_length=0.01, seed=seed)
    x, y = rough_with_step(t, H, X)
    f = write_profile_csv(tmp_path / f"ground-{seed}-{H:g}.csv", x, y)
    return t, hopping_preset().replace(**{"terrain.kind": "profile", "terrain.file": str(f)})


def test_the_composed_profile_is_the_rough_ground_plus_the_step(tmp_path):
    t, cfg = _profile(tmp_path, 3)
    xs = np.linspace(t.x_min + 0.01, t.x_max - 0.01, 4001)
    xs = np.sort(np.concatenate([xs, X + np.linspace(-1e-3, 1e-3, 41)]))
    rough = heights(t, xs)
    h = heights(cfg.terrain, xs)
    step = heights(Terrain(kind="step", step_height=H, step_x=X), xs)
    # the profile the core evaluates is the rough ground's cubic plus the step kind's
    # (the same knots across the face: the cubic of a sum is the sum of the cubics)
    assert np.max(np.abs(h - rough - step)) < 2e-7
    # the step: H higher 1 mm past the face than 1 mm before it, up to the texture's change
    before, after = heights(cfg.terrain, np.array([X - 1e-3, X + 1e-3]))
    r0, r1 = heights(t, np.array([X - 1e-3, X + 1e-3]))
    assert after - before == pytest.approx(H + (r1 - r0), abs=2e-7)
    # the texture away from the step: the rough ground's RMS (1 mm over its whole extent)
    away = np.abs(xs - X) > 0.05
    texture = h - H * (xs > X)
    assert np.sqrt(np.mean(texture[away] ** 2)) == pytest.approx(RMS, rel=0.1)
    assert np.std(np.diff(texture[away])) > 0   # not flat


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_the_planner_finds_the_step_on_rough_ground(tmp_path, seed):
    # seeds 0 and 3 put the face on a texture slope 31-56 mm early and seed 2 added a
    # spurious 0.7 mm "obstacle" before the face search covered the window ahead
    _, cfg = _profile(tmp_path, seed)
    x0 = tp.start_x(cfg)
    (x, rise), = tp.obstacles_ahead(cfg, x0, x0 + 0.9 + 0.075)
    assert x == pytest.approx(X, abs=1.5e-3)
    assert rise == pytest.approx(H, abs=1.5e-3)
    # and on the same rough ground without the step there is nothing to hop
    _, flat = _profile(tmp_path, seed, H=0.0)
    assert tp.obstacles_ahead(flat, x0, x0 + 0.975) == []


def test_the_probe_height_rounds_a_measured_rise_up():
    assert tp.probe_height(0.01) == 0.01 and tp.probe_height(0.03) == 0.03
    assert tp.probe_height(0.00932) == pytest.approx(0.01)
    assert tp.probe_height(0.01064) == pytest.approx(0.011)
    assert tp.probe_height(-0.0042) == pytest.approx(-0.005)


@pytest.mark.parametrize("kwargs, match", [
    ({"t": Terrain(kind="flat")}, "terrain.kind"),
    ({"step_height": float("nan")}, "step_height"),
    ({"step_x": 5.0}, "step_x"),
    ({"step_width": 0.0}, "step_width"),
])
def test_bad_composition_is_one_line(kwargs, match):
    args = {"t": Terrain(kind="rough"), "step_height": H, "step_x": X, "step_width": 1e-3,
            **kwargs}
    with pytest.raises(ConfigError, match=match) as e:
        rough_with_step(args.pop("t"), **args)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("args, match", [
    (["--rough-rms", "-0.001"], "--rough-rms = -0.001 is out of range"),
    (["--rough-rms", "nan"], "--rough-rms = nan is out of range"),
    (["--rough-rms", "0.05"], "--rough-rms = 0.05 is out of range"),
    (["--rough-rms", "x"], "--rough-rms: invalid float value"),
    (["--rough-rms", "0.001", "--rough-correlation-length", "0"],
     "--rough-correlation-length = 0.0 is out of range"),
    (["--rough-correlation-length", "0.01"], "needs --rough-rms > 0"),
    (["--hop-landing", "body"], "--hop-landing: invalid choice: 'body'"),
    (["--first-seed", "-1"], "--first-seed = -1 is out of range: must be >= 0"),
])
def test_plan_course_refuses_bad_options_in_one_line(args, match):
    p = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "plan_course.py"), *args],
                       capture_output=True, text=True, timeout=120,
                       env={"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"})
    assert p.returncode != 0 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], p.stderr
