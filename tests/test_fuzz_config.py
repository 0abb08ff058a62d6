"""Property-based fuzz of the configuration schema, through the API and through the CLI.

Any value of any field, and pairs of coupled fields near their edges, either run (a tiny
simulation and its metrics) or are refused with the package's error (exit status 2 on the
CLI; a diverged run is a SimulationError, status 1): never an "internal error", a raw
exception, a traceback or a hang (each example has a generous alarm). A fixed, seeded
corpus goes through the CLI's ``main()`` and counts the catch-all's "internal error"
uses: zero. The options of every command (but those whose valid values start minutes of
work: plan, design, reproduce, identify geometry and fit) take odd values the same way.
Bounded examples here; ``-m slow`` runs many more.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import random
import signal
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import inprocess
from bimodal.errors import BimodalError
from bimodal.model.params import Config, config_keys, hopping_preset, vibration_preset

KEYS = config_keys()
PRESETS = {"vibration": vibration_preset, "hopping": hopping_preset}
COUPLED = [("ground.mu_ed", "ground.mu_es"), ("elastic.mu_d", "elastic.mu_s"),
           ("command.t_brake", "command.t_start"), ("sim.duration", "sim.dt"),
           ("sim.duration", "sim.output_dt"), ("body.com_x", "body.width"),
           ("body.com_y", "body.height"), ("motor.axis_x", "body.width"),
           ("motor.axis_y", "body.height"), ("motor.axis_x", "motor.r_e"),
           ("elastic.roots", "body.width"), ("elastic.roots", "body.height"),
           ("elastic.h0", "elastic.phi0"), ("elastic.h0", "body.M"),
           ("environment.gravity", "environment.gravity_x"), ("body.M", "body.I"),
           ("elastic.k1", "elastic.k2"), ("terrain.x_min", "terrain.x_max"),
           ("command.F_Md", "command.force_via"), ("command.omega_Md", "sim.dt"),
           ("terrain.kind", "terrain.rms"), ("terrain.kind", "terrain.slope_deg")]
SMALL = 0.02
"""Simulated time of a fuzz run (s): 200 steps at the default sim.dt."""
MAX_STEPS = 60_000
"""A fuzzed sim.* value that needs more steps than this is validated and packed, not run."""
ALARM = 60
"""Seconds after which an example counts as a hang (generous: a loaded machine)."""


def _meta(key: str) -> dict:
    section, _, name = key.partition(".")
    if key == "command.F_Md":
        return {"kind": "float", "lo": 0.0, "hi": 1e3}
    sub = getattr(Config(), section)
    return dict(next(f for f in dataclasses.fields(sub) if f.name == name).metadata)


def edges(key: str) -> list:
    """Values at and just beyond a field's edges, its keywords and choices."""
    m = _meta(key)
    out: list = []
    for b in (m.get("lo"), m.get("hi")):
        if b is not None and math.isfinite(b):
            out += [b, math.nextafter(b, math.inf), math.nextafter(b, -math.inf),
                    b * (1 + 1e-9) + 1e-300, b * 10, b / 10]
    lo, hi = m.get("lo", -1e3), m.get("hi", 1e3)
    if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi):
        out.append(0.5 * (lo + hi))
    out += list(m.get("choices", ())) + ([m["keyword"]] if "keyword" in m else [])
    if key == "elastic.roots":
        out += [[[0.07, -0.075]], [[0.075, -0.075], [-0.075, -0.075]], [[0.2, -0.075]],
                [[0.0, 0.0]] * 16, [[0.0, 0.0]] * 17, [[1e-300, -0.075]]]
    return out


ODD = [0, -1, 1, 1e-300, -1e-300, 1e300, math.nan, math.inf, -math.inf, 10**400, True,
       "", "nan", "none", "auto", "ryugu", "x" * 300, [], [1.0], {"a": 1}, None, 0.5, 2.0]


def value_strategy(key: str) -> st.SearchStrategy:
    return st.one_of(st.sampled_from(edges(key) or [0.0]), st.sampled_from(ODD),
                     st.floats(allow_nan=True, allow_infinity=True),
                     st.floats(min_value=-10.0, max_value=10.0),
                     st.integers(min_value=-(10**20), max_value=10**20),
                     st.text(max_size=6))


class Hang(BaseException):
    """An example that did not answer within ALARM seconds. A BaseException, so neither the
    package's handlers nor the CLI's catch-all (which catches Exception) can swallow it."""


@contextlib.contextmanager
def alarm(seconds: int = ALARM):
    def hang(signum, frame):
        raise Hang(f"hang: no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _runnable(cfg: Config) -> bool:
    return cfg.sim.duration / cfg.sim.dt <= MAX_STEPS


def api_case(preset: str, changes: dict) -> str:
    """Apply ``changes`` to a short run of ``preset`` and run it: 'refused', 'ran',
    'diverged' or 'packed'; anything but the package's errors propagates (a failure)."""
    from bimodal.simulation.engine import initial_state, pack, simulate
    from bimodal.simulation.resources import check_run_memory

    base = PRESETS[preset]().replace(**{"sim.duration": SMALL})
    with alarm(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            cfg = base.replace(**changes)
            check_run_memory(cfg)
            inp = pack(cfg)
            initial_state(cfg, inp)
            if not _runnable(cfg):
                return "packed"
            result = simulate(cfg)
            result.metrics()
            # a run that "ran" is a run: finite states, time increasing from 0
            t = result.data["time"].values
            assert t.size >= 2 and t[0] == 0.0 and (t[1:] > t[:-1]).all(), changes
            for name in ("x", "y", "theta"):
                assert np.isfinite(result.data[name].values).all(), (changes, name)
        except BimodalError as exc:
            msg = str(exc)
            assert msg and "\n" not in msg, msg
            return "diverged" if exc.exit_code == 1 else "refused"
    return "ran"


def cli_text(value) -> str:
    """A value as someone would type it after --set KEY= (TOML, or plain text)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return str(value).replace("'", '"')
    return str(value)


def run_main(args: list[str]) -> tuple[int, str, str]:
    """The console script's ``main()`` in-process (tests/inprocess.py, which also puts back
    the stop-signal handlers), under the hang alarm: (status, stdout, stderr)."""
    with alarm():
        return inprocess.run_main(args)


def cli_args(preset: str, sets: list[tuple[str, object]]) -> list[str]:
    args = ["simulate", "--preset", preset, "--json"]
    keys = [k for k, _ in sets]
    if "sim.duration" not in keys:
        args += ["--duration", str(SMALL)]
    for k, v in sets:
        args += ["--set", f"{k}={cli_text(v)}"]
    return args


def outcome(args: list[str]) -> tuple[str, str]:
    """Run a CLI case: ('ran' | 'refused' | 'failed' | 'internal' | 'bad', detail). 'internal'
    is the catch-all's "internal error"; 'bad' any other breach (a traceback, a multi-line
    or missing error, anything but the JSON on stdout, a status other than 0, 1, 2)."""
    import json

    code, out, err = run_main(args)
    if "internal error" in err:
        return "internal", err
    if "Traceback" in err or "Traceback" in out:
        return "bad", err
    if code == 0:
        try:
            json.loads(out)                              # stdout: the JSON alone
        except ValueError:
            return "bad", f"stdout is not one JSON object: {out[:300]!r}"
        return "ran", ""
    if code == 2 and err.startswith("Usage:") and "Invalid value for '--" in err:
        return "refused", ""                             # click's own parse error of an option
    lines = [x for x in err.splitlines() if x.startswith("error:")]
    if not lines or out != "" or code not in (1, 2):    # nothing else on stdout
        return "bad", f"status {code}, stdout {out[:200]!r}, stderr {err[:300]!r}"
    return ("refused" if code == 2 else "failed"), ""


def check_cli(args: list[str]) -> str:
    """Run a CLI case; assert the outcome is allowed; return 'ran', 'refused' or 'failed'."""
    kind, detail = outcome(args)
    assert kind not in ("internal", "bad"), (args, detail)
    return kind


def _too_long(sets) -> bool:
    """A fuzzed sim.* pair whose run would be long: the API test covers it (packed only)."""
    try:
        cfg = vibration_preset().replace(**{"sim.duration": SMALL, **dict(sets)})
    except BimodalError:
        return False
    return not _runnable(cfg)


FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=2000, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(preset=st.sampled_from(sorted(PRESETS)), data=st.data())
def test_any_value_of_any_field_runs_or_is_refused(preset, data):
    key = data.draw(st.sampled_from(KEYS))
    api_case(preset, {key: data.draw(value_strategy(key))})


@FUZZ
@given(preset=st.sampled_from(sorted(PRESETS)), pair=st.sampled_from(COUPLED), data=st.data())
def test_coupled_pairs_run_or_are_refused(preset, pair, data):
    a, b = pair
    va = data.draw(st.one_of(st.sampled_from(edges(a) or [0.0]), value_strategy(a)))
    vb = data.draw(st.one_of(st.sampled_from(edges(b) or [0.0]), value_strategy(b)))
    api_case(preset, {a: va, b: vb})


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(preset=st.sampled_from(sorted(PRESETS)), data=st.data())
def test_cli_set_of_any_field_runs_or_exits_2(preset, data):
    key = data.draw(st.sampled_from(KEYS))
    sets = [(key, data.draw(value_strategy(key)))]
    if not _too_long(sets):
        check_cli(cli_args(preset, sets))


def corpus(n: int, seed: int = 0) -> list[list[str]]:
    """A fixed corpus of CLI cases (seeded): one field or a coupled pair at an edge or odd."""
    rng = random.Random(seed)
    cases = []
    while len(cases) < n:
        preset = rng.choice(sorted(PRESETS))
        keys = list(rng.choice(COUPLED)) if rng.random() < 0.4 else [rng.choice(KEYS)]
        sets = [(k, rng.choice(edges(k) + ODD if rng.random() < 0.5 else edges(k) or ODD))
                for k in keys]
        if not _too_long(sets):
            cases.append(cli_args(preset, sets))
    return cases


SHORT_VALUES = {
    "--duration": [0, -1, 1e-300, "nan", "inf", "-inf", "1e400", 0.005, 0.02, "x", ""],
    "--dt": [0, -1, 1e-300, 1e-7, 1e-5, 1e-2, 0.011, 1.0, "nan", "inf", "x", ""],
    "--force": [0, -1, 1e-300, 0.219, 14.31, 1e3, 1e308, "1e400", "nan", "inf", "x"],
    "--torque": [0, -1, 1e-300, 0.002, 0.132, 100, 101, "nan", "inf", "x"],
    "--gravity": [0, -1, 1e-300, 1.25e-3, 1e-7, 10, 11, "ryugu", "moon", "nan", "inf", ""],
    "--motor": ["ideal", "pid", "PID", "", "none", "x"],
    "--preset": ["vibration", "hopping", "", "Vibration", "none", "x"],
    "--phases": [-1, 0, 1, 2, 10**12, "x", "1.5"],
}
"""Edge and odd values of ``simulate``'s short options (the options people type most)."""


def short_cases(n: int, seed: int = 0) -> list[list[str]]:
    """A seeded corpus of ``simulate`` short-option cases: one to three options at once."""
    rng = random.Random(seed)
    cases = []
    while len(cases) < n:
        opts = rng.sample(sorted(SHORT_VALUES), rng.randint(1, 3))
        args = ["simulate", "--json"]
        chosen = {o: rng.choice(SHORT_VALUES[o]) for o in opts}
        if "--duration" not in chosen:
            chosen["--duration"] = SMALL
        dur, dt = chosen["--duration"], chosen.get("--dt", 1e-4)
        if (isinstance(dur, float) and isinstance(dt, float) and dt > 0
                and dur / dt > MAX_STEPS):
            continue                                     # valid but long: not a fuzz case
        for o, v in chosen.items():
            args += [o, str(v)]
        cases.append(args)
    return cases


# --- the options of every command --------------------------------------------------------
OPTION_VALUES = ["0", "-1", "1", "2", "1e-300", "1e300", "1e400", "nan", "inf", "-inf", "", " ",
                 "x", "x" * 300, "1000000000000", "-0", "1,2", "1,2,3,4", "a=b", "{d}/nodir/x",
                 "/dev/zero", ".", "{d}", "ryugu", "none", "auto", "[1]", "{}", "0:1:0",
                 "force=1", "serial", "dask", "tcp://127.0.0.1:1"]
"""Odd values typed after any option or as any argument: numbers at and beyond every range,
text, paths that do not exist or are not files, and words other options take."""

SLOW_COMMANDS = ("plan", "design", "reproduce", "identify geometry", "identify fit")
"""Commands whose valid values start minutes of work (a planning map, a search, the paper's
figures): their bad input is tested in their own files (test_plan, test_design, ...)."""
NOT_FUZZED = {"serve"}
"""Parameters that make a valid command wait by design: ``view --serve`` serves until
Ctrl-C (tests/test_view_serve.py tests it)."""


def _commands() -> dict:
    import typer.main

    import bimodal.cli  # noqa: F401  (registers the commands)
    from bimodal.cli.app import app

    out: dict = {}

    def walk(c, pre):
        subs = getattr(c, "commands", None)
        if subs:
            for n, sub in subs.items():
                walk(sub, [*pre, n])
        else:
            out[" ".join(pre)] = c

    walk(typer.main.get_command(app), [])
    return out


@pytest.fixture(autouse=True)
def _in_a_temporary_folder(tmp_path, monkeypatch):
    # a fuzzed positional argument ("x", "1e400") is a relative path: keep it out of the tree
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict[str, str]:
    """Small valid inputs (a run, a map, the example data) the commands' base cases read."""
    from bimodal.simulation import simulate

    d = tmp_path_factory.mktemp("fuzz-in")
    simulate(vibration_preset().replace(**{"sim.duration": 0.05})).save(d / "run.nc")
    code, _, err = run_main(["example-data", str(d / "ex")])
    assert code == 0, err
    code, _, err = run_main(["sweep", "--grid", "force=0.2,0.3", "--duration", "0.02",
                             "--executor", "serial", "--no-progress", "--out", str(d / "map.nc")])
    assert code == 0, err
    return {"run": str(d / "run.nc"), "map": str(d / "map.nc"), "ex": str(d / "ex")}


def base_args(command: str, inp: dict[str, str], d: str) -> list[str]:
    """A cheap, valid invocation of ``command`` (a fuzzed option is added or replaced)."""
    ex = inp["ex"]
    return {
        "simulate": ["simulate", "--duration", str(SMALL), "--json"],
        "animate": ["animate", inp["run"], "--out", f"{d}/a.gif"],
        "sweep": ["sweep", "--grid", "force=1", "--duration", str(SMALL), "--executor", "serial",
                  "--no-progress", "--out", f"{d}/m.nc"],
        "view": ["view", inp["run"], "--out", f"{d}/v.html"],
        "example-data": ["example-data", f"{d}/ex"],
        "testbed": ["testbed", "--gravity", "1e-3"],
        "compare": ["compare", f"{ex}/mocap_run.csv", "--config", f"{ex}/mocap_run.toml",
                    "--duration", "0.1"],
        "track": ["track", f"{ex}/tip_video.mp4", "--roi", "60,60,20,20", "--out", f"{d}/t.csv",
                  "--no-progress"],
        "plot map": ["plot", "map", inp["map"], "--out", f"{d}/m.png"],
        "plot run": ["plot", "run", inp["run"], "--out", f"{d}/p.png"],
        "identify damping": ["identify", "damping", "--restitution", "0.3"],
        "identify restitution": ["identify", "restitution", f"{ex}/drop.csv", "--contact-height",
                                 "0"],
        "identify friction": ["identify", "friction", "--slide", f"{ex}/mocap_run.csv",
                              "--angle", "10"],
        "config show": ["config", "show"],
        "config docs": ["config", "docs"],
    }[command]


def option_case(command: str, param, value: str, inp: dict[str, str], d: str) -> list[str]:
    """``command``'s base case with ``param`` (an option or an argument) set to ``value``."""
    args = base_args(command, inp, d)
    value = value.replace("{d}", d)
    words = command.split()
    if param.param_type_name == "argument":
        # the first positional after the command words
        if len(args) > len(words) and not args[len(words)].startswith("--"):
            args[len(words)] = value
        else:
            args.insert(len(words), value)
        return args
    opt = param.opts[0]
    if getattr(param, "is_flag", False):
        return [a for a in args if a != opt] + [opt]
    if opt in args and not param.multiple:
        args[args.index(opt) + 1] = value
        return args
    return [*args, opt, value]


def option_cases(n: int, seed: int = 0) -> list[list[str]]:
    """A seeded corpus: one option (or argument) of one cheap command at an odd value."""
    rng = random.Random(seed)
    cmds = {k: c for k, c in _commands().items() if k not in SLOW_COMMANDS}
    cases = []
    while len(cases) < n:
        name = rng.choice(sorted(cmds))
        params = [p for p in cmds[name].params if p.name not in ("help", *NOT_FUZZED)]
        if not params:
            continue
        cases.append((name, rng.choice(params).name, rng.choice(OPTION_VALUES)))
    return cases


def _option_argv(case, inp, d) -> list[str]:
    name, pname, value = case
    param = next(p for p in _commands()[name].params if p.name == pname)
    return option_case(name, param, value, inp, d)


def check_option_outcome(args: list[str]) -> str:
    """Like :func:`outcome` for any command: anything on stdout is allowed when it ran."""
    code, out, err = run_main(args)
    assert "internal error" not in err, (args, err)
    assert "Traceback" not in err and "Traceback" not in out, (args, err)
    if code == 0:
        return "ran"
    if code == 2 and err.startswith("Usage:"):
        return "refused"                             # click's own parse error
    lines = [x for x in err.splitlines() if x.startswith("error:")]
    assert lines and code in (1, 2), (args, code, err[-500:])
    assert len(lines) == 1, (args, err[-500:])
    return "refused" if code == 2 else "failed"


@settings(max_examples=15, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_any_option_of_any_command_runs_or_exits_2(inputs, tmp_path, data):
    cmds = {k: c for k, c in _commands().items() if k not in SLOW_COMMANDS}
    name = data.draw(st.sampled_from(sorted(cmds)))
    params = [p for p in cmds[name].params if p.name not in ("help", *NOT_FUZZED)]
    if not params:
        return
    param = data.draw(st.sampled_from(params))
    value = data.draw(st.sampled_from(OPTION_VALUES))
    import tempfile

    d = tempfile.mkdtemp(dir=tmp_path)             # a fresh folder for each example
    with contextlib.chdir(d):  # a value such as "." names the current folder: not the checkout
        check_option_outcome(option_case(name, param, value, inputs, d))


def _count(cases: list[list[str]]) -> tuple[dict[str, int], list]:
    """Outcomes of ``cases`` and the breaches (the catch-all's uses among them)."""
    seen = {"ran": 0, "refused": 0, "failed": 0, "internal": 0, "bad": 0}
    breaches = []
    for args in cases:
        kind, detail = outcome(args)
        seen[kind] += 1
        if kind in ("internal", "bad"):
            breaches.append((args, detail))
    return seen, breaches


def _count_options(cases, inputs, tmp_path) -> tuple[dict[str, int], list]:
    seen = {"ran": 0, "refused": 0, "failed": 0, "internal": 0, "bad": 0}
    breaches = []
    for k, case in enumerate(cases):
        d = tmp_path / f"c{k}"
        d.mkdir()
        args = _option_argv(case, inputs, str(d))
        with contextlib.chdir(d):  # a value such as "." names the current folder
            code, out, err = run_main(args)
        lines = [x for x in err.splitlines() if x.startswith("error:")]
        if "internal error" in err:
            kind = "internal"
        elif ("Traceback" in err or "Traceback" in out or code not in (0, 1, 2)
              or (code != 0 and not err.startswith("Usage:") and len(lines) != 1)):
            kind = "bad"
        else:
            kind = "ran" if code == 0 else "refused" if code == 2 else "failed"
        seen[kind] += 1
        if kind in ("internal", "bad"):
            breaches.append((args, err[-300:]))
    return seen, breaches


def test_the_catch_all_is_never_used_on_the_corpus(inputs, tmp_path):
    cases = corpus(30) + short_cases(20)
    seen, breaches = _count(cases)
    opts, more = _count_options(option_cases(12), inputs, tmp_path)
    assert seen["internal"] == 0 and opts["internal"] == 0, breaches + more
    assert breaches == [] and more == [], breaches + more
    assert sum(seen.values()) == len(cases) and sum(opts.values()) == 12
    assert seen["ran"] > 0 and seen["refused"] > 0           # the corpus reaches both
    assert opts["ran"] > 0 and opts["refused"] > 0


@pytest.mark.slow
@SLOW
@given(preset=st.sampled_from(sorted(PRESETS)), data=st.data())
def test_slow_any_field_many(preset, data):
    key = data.draw(st.sampled_from(KEYS))
    api_case(preset, {key: data.draw(value_strategy(key))})


@pytest.mark.slow
@SLOW
@given(preset=st.sampled_from(sorted(PRESETS)), pair=st.sampled_from(COUPLED), data=st.data())
def test_slow_coupled_pairs_many(preset, pair, data):
    a, b = pair
    api_case(preset, {a: data.draw(value_strategy(a)), b: data.draw(value_strategy(b))})


@pytest.mark.slow
def test_slow_catch_all_on_a_large_corpus(inputs, tmp_path):
    cases = corpus(1000, seed=1) + short_cases(300, seed=1)
    seen, breaches = _count(cases)
    opts, more = _count_options(option_cases(600, seed=1), inputs, tmp_path)
    print(f"catch-all corpus: {len(cases)} --set/short-option cases {seen}; {600} option"
          f" cases {opts}")
    assert seen["internal"] == 0 and opts["internal"] == 0, breaches + more
    assert breaches == [] and more == [], breaches + more
    assert sum(seen.values()) == len(cases)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_slow_any_option_many(inputs, tmp_path, data):
    test_any_option_of_any_command_runs_or_exits_2.hypothesis.inner_test(inputs, tmp_path, data)


@pytest.mark.parametrize("changes", [
    {"command.F_Md": 10**400},                                   # OverflowError in isfinite
    {"command.F_Md": 5e-324, "command.force_via": "omega_Md"},   # a period of 1e160 s
])
def test_what_the_slow_fuzz_found_runs_or_is_refused(changes):
    # found by the -m slow run (rel4): an internal OverflowError, a ZeroDivisionError in the
    # steady-state blocks
    for preset in PRESETS:
        assert api_case(preset, changes) in ("ran", "refused", "diverged")
