"""CLI commands for the experimental side: testbed, compare, track, identify.

Registered on :data:`bimodal.cli.app.app` once, by ``cli/__init__.py``. Bad
input exits with status 2 and a one-line message naming the problem and the file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from bimodal.errors import BimodalError
from bimodal.lab.identify import STRIKE_LEVER_ARM
from bimodal.model.params import ConfigError

from .app import _clean, app, config_from_options, fail, fail_error

identify_app = typer.Typer(add_completion=False, no_args_is_help=True,
                           help="Identify model parameters from measurements.")
app.add_typer(identify_app, name="identify", rich_help_panel="The lab")

ColumnOpt = Annotated[list[str] | None, typer.Option(
    "--column", help="variable=CSV column, for columns named differently (repeatable)")]
UnitOpt = Annotated[list[str] | None, typer.Option(
    "--unit", help="variable=unit: s|ms|us, m|cm|mm|um, rad|deg (repeatable)")]


def _pairs(items: list[str] | None, what: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise ConfigError(f"{what} {item!r} must look like name=value")
        out[key.strip()] = value.strip()
    return out


def _config(preset: str | None, config: Path | None, sets: list[str] | None,
            gravity: str | None):
    return config_from_options(preset, config, sets, gravity=gravity)


# --- testbed ------------------------------------------------------------------------------

@app.command(rich_help_panel="The lab")
def testbed(
    gravity: Annotated[str | None, typer.Option(
        help="target planar gravity in G, or a body: ryugu, itokawa, "
            "bennu, 67p")] = None,
    angle: Annotated[float | None, typer.Option(
        help="plate inclination in deg (gives the gravity)")] = None,
    tolerance: Annotated[float, typer.Option(
        help="relative gravity tolerance (Sec. 2.2.3: 0.05)")] = 0.05,
    gravity_x: Annotated[float | None, typer.Option(
        "--gravity-x", help="residual X gravity in G for the cross slope (default: the rig's"
                            " 1e-5 G, or 1 % of the target if smaller)")] = None,
    plate: Annotated[float, typer.Option(help="plate length in m for the edge rises")] = 1.0,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Plate inclination for a planar microgravity (g = G sin(angle)) and back."""
    from bimodal.lab import testbed as tb

    try:
        if gravity is None and angle is None:
            rows = tb.body_table()
            if as_json:
                typer.echo(json.dumps({n: {"gravity": g, "angle_deg": math.degrees(a)}
                                       for n, g, a in rows}))
                return
            typer.echo("body        gravity (G)   inclination (deg)")
            for n, g, a in rows:
                typer.echo(f"{n:<10}  {g:.4g}     {tb.sig4(math.degrees(a))}")
            typer.echo("(give --gravity G or a body name, or --angle DEG)")
            return
        if angle is not None:
            if not (math.isfinite(angle) and 0.0 <= angle <= 90.0):
                raise ConfigError(f"--angle = {angle:g} deg is out of range: must be between"
                                  " 0 and 90 deg")
            g_angle = tb.gravity_for_inclination(math.radians(angle))
        target = gravity if gravity is not None else g_angle
        s = tb.plate_setting(target, tolerance, gravity_x, plate)
    except BimodalError as exc:
        fail_error(exc)
    inside = None
    if angle is not None and gravity is not None:
        inside = s.angle_lo <= math.radians(angle) <= s.angle_hi
    if as_json:
        payload = {"gravity": s.gravity, "angle_deg": math.degrees(s.angle),
                   "angle_lo_deg": math.degrees(s.angle_lo),
                   "angle_hi_deg": math.degrees(s.angle_hi), "tolerance": s.tolerance,
                   "gravity_x": s.gravity_x, "angle_x_deg": math.degrees(s.angle_x),
                   "rise_m": s.rise, "rise_x_m": s.rise_x}
        if angle is not None:
            payload["given_angle_deg"] = angle
            payload["given_angle_gravity"] = g_angle
            payload["within_tolerance"] = inside
        typer.echo(json.dumps(_clean(payload)))
        return
    if angle is not None:
        typer.echo(f"angle {tb.sig4(angle)} deg gives g = {g_angle:.4g} G"
                   f" = {g_angle * 9.80665:.4g} m/s^2")
        if inside is not None:
            err = g_angle / s.gravity - 1.0 if s.gravity > 0 else math.inf
            verdict = "within" if inside else "OUTSIDE"
            typer.echo(f"that is {err:+.2%} of the target: {verdict} +-{tolerance:.0%}")
    for line in tb.describe(s):
        typer.echo(line)


# --- compare ------------------------------------------------------------------------------

@app.command(rich_help_panel="The lab")
def compare(
    measured: Annotated[Path, typer.Argument(metavar="MEASURED",
        help="motion-capture CSV: time, x, y, theta [, theta_M, tip_x_I, "
            "tip_y_I]")],
    config: Annotated[Path | None, typer.Option(
        help="TOML config of the run (over the preset)")] = None,
    preset: Annotated[str | None, typer.Option(help="vibration or hopping")] = "vibration",
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="override, section.key=value (repeatable)")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G or a body name")] = None,
    column: ColumnOpt = None,
    unit: UnitOpt = None,
    duration: Annotated[float | None, typer.Option(
        help="simulated time in s (default: the recording's end)")] = None,
    out: Annotated[Path | None, typer.Option(
        help="figure file overlaying both (.png, .pdf, .svg)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Simulate the measured run and print simulated and measured metrics side by side."""
    from bimodal.analysis.metrics import analyse as analyse_measurement
    from bimodal.errors import MeasurementError
    from bimodal.lab.mocap import load_mocap, observe_as
    from bimodal.simulation.resources import check_run_memory
    from bimodal.util.outputs import FIGURE_SUFFIXES, OutputError, check_output

    try:
        if out is not None:
            check_output(out, "--out", FIGURE_SUFFIXES)
        cfg = _config(preset, config, set_, gravity)
        meas = load_mocap(measured, cfg, _pairs(column, "--column"), _pairs(unit, "--unit"))
        end = duration if duration is not None else float(meas.time[-1])
        cfg = cfg.replace(**{"sim.duration": end})
        check_run_memory(cfg)
    except BimodalError as exc:
        fail_error(exc)
    from bimodal.simulation.engine import SimulationDiverged, SimulationInterrupted, simulate

    try:
        sim = simulate(cfg, interruptible=True)  # Ctrl-C stops it at once
    except SimulationDiverged as exc:
        fail(str(exc), code=1)
    except SimulationInterrupted as exc:
        fail(f"{exc}; nothing compared", code=130)
    own = analyse_measurement(sim)
    try:
        # like for like: the simulation observed as the recording observed the robot
        ms = analyse_measurement(observe_as(sim, meas))
    except MeasurementError as exc:
        fail(str(exc))
    mm = analyse_measurement(meas)
    if out is not None:
        from bimodal.views.plotting import plot_comparison

        try:
            plot_comparison(sim, meas, out)
        except OutputError as exc:
            fail(str(exc), code=1)
        except ValueError as exc:
            fail(f"--out {str(out)!r}: {exc}")
    if as_json:
        typer.echo(json.dumps(_clean({"simulated": ms.to_dict(), "measured": mm.to_dict(),
                                      "simulation_exact": own.to_dict()}), default=str))
        return
    rows = compare_rows(ms, mm)
    w = max(len(r[0]) for r in rows)
    ws = max(len(r[1]) for r in [*rows, ("", "simulated", "")])
    typer.echo(f"{'':<{w}}  {'simulated':<{ws}}  measured")
    for name, a, b in rows:
        typer.echo(f"{name:<{w}}  {a:<{ws}}  {b}")
    typer.echo("(simulated: the run sampled at the recording's times and read the same way:"
               " tip contact from height and speed)")
    typer.echo(f"simulation's own states: mode {own.mode}, stick-slip "
               + ", ".join(f"{f:.3g}" for f in own.stick_slip_hz) + " Hz, contact "
               + ", ".join(f"{c:.3f}" for c in own.contact_fraction))
    if math.isfinite(mm.velocity_x) and mm.velocity_x != 0:
        typer.echo(f"velocity error  {(ms.velocity_x / mm.velocity_x - 1):+.1%} (simulated vs"
                   " measured)")
    if meas.data.attrs.get("message"):
        typer.echo(f"note: {meas.data.attrs['message']}")
    if out is not None:
        typer.echo(f"saved {out}")


# --- track --------------------------------------------------------------------------------

@app.command(rich_help_panel="The lab")
def track(
    video: Annotated[Path, typer.Argument(metavar="VIDEO", help="video file (.mp4, ...)")],
    roi: Annotated[str, typer.Option(help="box around the tip in the first frame: x,y,w,h in px")],
    out: Annotated[Path, typer.Option(help="CSV of frame, time, px, py [, tip_x_I, tip_y_I in m]")],
    scale: Annotated[float | None, typer.Option(help="metres per pixel")] = None,
    origin: Annotated[str | None, typer.Option(
        help="pixel of the world origin PX,PY (default bottom-left)")] = None,
    fps: Annotated[float | None, typer.Option(help="frame rate (default: from the video)")] = None,
    rod: Annotated[int, typer.Option(help="rod index for the tip_x_I, tip_y_I columns")] = 0,
    keep_lost: Annotated[bool, typer.Option(
        "--keep-lost", help="record lost frames as empty and go on")] = False,
    progress: Annotated[bool, typer.Option(help="progress bar on stderr")] = True,
    quiet: Annotated[bool, typer.Option(hidden=True, help="the old name of --no-progress")] = False,
) -> None:
    """Follow a rod tip through a video with OpenCV's KCF tracker."""
    from bimodal.lab.mocap import MAX_ROD_INDEX
    from bimodal.lab.tracking import TrackingError, TrackLost, parse_origin, parse_roi, track_video
    from bimodal.util.outputs import OutputError, check_output

    try:
        try:
            check_output(out, "--out", (".csv",))
        except ConfigError as exc:
            raise TrackingError(str(exc)) from None
        if not 0 <= rod <= MAX_ROD_INDEX:
            raise TrackingError(f"--rod = {rod} is out of range: must be between 0 and"
                                f" {MAX_ROD_INDEX}")
        box = parse_roi(roi)
        org = parse_origin(origin) if origin is not None else None
        tr = track_video(video, box, scale=scale, origin=org, fps=fps,
                         on_lost="nan" if keep_lost else "raise", progress=progress and not quiet)
    except TrackLost as exc:
        if not len(exc.track.frame):
            fail(f"{exc}; no frame was tracked, nothing saved", code=1)
        try:
            exc.track.save(out, rod)
        except OutputError as err:
            fail(f"{exc}; and the tracked frames could not be saved: {err}", code=1)
        fail(f"{exc}; saved the tracked frames to {out}", code=1)
    except TrackingError as exc:
        fail(str(exc))
    try:
        tr.save(out, rod)
    except OutputError as exc:
        fail(str(exc), code=1)
    typer.echo(f"tracked {len(tr.frame)} frames at {tr.fps:g} fps; saved {out}")
    if tr.lost_frames:
        typer.echo(f"lost {len(tr.lost_frames)} frame(s), left empty: first at frame"
                   f" {tr.lost_frames[0]}")
    if scale is None:
        typer.echo("no --scale: positions are in pixels only")


# --- identify -----------------------------------------------------------------------------

@identify_app.callback()
def _identify() -> None:
    """Identify model parameters from measurements."""


@identify_app.command()
def damping(
    restitution: Annotated[float, typer.Option(help="measured coefficient of restitution R_ey")],
    mass: Annotated[float, typer.Option(help="robot mass M in kg")] = 4.32,
    stiffness: Annotated[float, typer.Option(help="normal ground stiffness k_y in N/m")] = 1e4,
    inertia: Annotated[float, typer.Option(help="moment of inertia I in kg m^2")] = 0.0154,
    lever_arm: Annotated[float, typer.Option(
        help="horizontal CoM-to-corner distance in m of the impact to match"
             " (default: the hopping strike; 0 for a level drop on its corners)")] = STRIKE_LEVER_ARM,
    contacts: Annotated[int, typer.Option(help="corners that hit at once in the measurement")] = 1,
) -> None:
    """Normal ground damping d_y from a restitution coefficient (Eq. 25)."""
    from bimodal.lab.identify import (
        contact_restitution,
        damping_for_contact_restitution,
        effective_normal_mass,
    )
    from bimodal.lab.identify import damping_from_restitution as eq25

    try:
        d = eq25(restitution, mass, stiffness)
        if contacts < 1:
            raise ConfigError(f"contacts = {contacts} must be >= 1")
        if not 0.0 <= lever_arm <= 1.0:
            raise ConfigError(f"lever_arm = {lever_arm!r} is out of range: must be >= 0 and <= 1"
                              " (m)")
        m_eff = effective_normal_mass(mass, inertia, lever_arm)
        r_model = contact_restitution(m_eff, stiffness, d, contacts)
        d_exact = (damping_for_contact_restitution(restitution, m_eff, stiffness, contacts)
                   if restitution < 1 else 0.0)
    except BimodalError as exc:
        fail_error(exc)
    typer.echo(f"d_y = {d:.4g} N s/m   (Eq. 25, R_ey = {restitution:g}, M = {mass:g} kg,"
               f" k_y = {stiffness:g} N/m)")
    typer.echo(f"note: the corner's effective normal mass is {m_eff:.3g} kg (lever arm"
               f" {lever_arm * 1e3:.3g} mm); the contact law lets go at zero force, so with this"
               f" d_y it rebounds with R = {r_model:.3g}; d_y = {d_exact:.4g} N s/m gives"
               f" R = {restitution:g} on {contacts} corner(s) of that mass")


@identify_app.command("restitution")
def restitution_cmd(
    measured: Annotated[Path, typer.Argument(metavar="MEASURED",
        help="CSV of time and height of a free fall and bounce")],
    contact_height: Annotated[float, typer.Option(
        help="height in m at which the body touches (0 for its lowest "
            "point)")] = 0.0,
    fit_above: Annotated[float, typer.Option(
        help="fit only samples this far (m) above the contact height")] = 0.0,
    column: ColumnOpt = None,
    unit: UnitOpt = None,
    mass: Annotated[float | None, typer.Option(
        help="with --stiffness: also print d_y by Eq. 25")] = None,
    stiffness: Annotated[float | None, typer.Option(
        help="normal ground stiffness k_y in N/m")] = None,
) -> None:
    """Restitution coefficient from a measured bounce (parabolas fitted to the flight arcs).

    The CSV needs columns time and y (the height); rename with --column y=Z.
    """
    from bimodal.lab.identify import IdentificationError, restitution_from_bounce
    from bimodal.lab.tables import read_table

    try:
        d = read_table(measured, ("time", "y"), _pairs(column, "--column"),
                       _pairs(unit, "--unit"))
        b = restitution_from_bounce(d["time"], d["y"], contact_height, fit_above=fit_above)
    except IdentificationError as exc:
        fail(f"{measured}: {exc}")
    except BimodalError as exc:
        fail_error(exc)
    typer.echo(f"R = {b.restitution:.4g}   (first impact, {b.speeds_in[0] * 1e3:.4g} mm/s in,"
               f" {b.speeds_out[0] * 1e3:.4g} mm/s out)")
    for i, (t, r) in enumerate(zip(b.impact_times, b.restitutions, strict=True)):
        typer.echo(f"impact {i + 1}: t = {t:.4g} s, R = {r:.4g}")
    typer.echo("arc gravity " + ", ".join(f"{g:.4g}" for g in b.gravity) + " m/s^2")
    if mass is not None and stiffness is not None:
        from bimodal.lab.identify import damping_from_restitution as eq25

        typer.echo(f"d_y = {eq25(b.restitution, mass, stiffness):.4g} N s/m (Eq. 25)")


@identify_app.command()
def friction(
    onset: Annotated[Path | None, typer.Option(
        help="CSV of angle and x, in order of increasing inclination: "
            "static friction")] = None,
    slide: Annotated[Path | None, typer.Option(
        help="CSV of time and x (downhill +) of a slide: kinetic friction")] = None,
    angle: Annotated[float, typer.Option(help="inclination of the slide in deg")] = 0.0,
    gravity: Annotated[str, typer.Option(
        help="gravity of the slide in G, or a body name")] = "1.25e-3",
    threshold: Annotated[float, typer.Option(
        help="displacement in m that counts as sliding")] = 1e-4,
    skip: Annotated[float, typer.Option(help="time in s left out at the start of the slide")] = 0.0,
    column: ColumnOpt = None,
    unit: UnitOpt = None,
) -> None:
    """Friction coefficients by the slip-slope method.

    Angles in the CSV are in deg unless --unit angle=rad.
    """
    from bimodal.lab.identify import IdentificationError, kinetic_friction, static_friction
    from bimodal.lab.tables import read_table

    if onset is None and slide is None:
        fail("give --onset FILE (static friction) and/or --slide FILE (kinetic friction)")
    cols = _pairs(column, "--column") if column else {}
    try:
        units = {"angle": "deg", **_pairs(unit, "--unit")}
        if onset is not None:
            d = read_table(onset, ("angle", "x"), cols, {k: v for k, v in units.items()
                                                       if k in ("angle", "x")},
                           increasing="angle")
            try:
                s = static_friction(d["angle"], d["x"], threshold)
            except IdentificationError as exc:
                fail(f"{onset}: {exc}")
            lo_deg = math.degrees(math.atan(s.mu_lo))
            typer.echo(f"mu_s = {s.mu:.4g}   (sliding starts between {lo_deg:.4g} and"
                       f" {math.degrees(s.onset_angle):.4g} deg: {s.mu_lo:.4g} to"
                       f" {s.mu_hi:.4g})")
        if slide is not None:
            d = read_table(slide, ("time", "x"), cols, {k: v for k, v in units.items()
                                                      if k in ("time", "x")})
            try:
                k = kinetic_friction(d["time"], d["x"], math.radians(angle), gravity, skip=skip)
            except IdentificationError as exc:
                fail(f"{slide}: {exc}")
            typer.echo(f"mu_k = {k.mu:.4g}   (a = {k.acceleration:.4g} m/s^2 over"
                       f" {k.start:.4g}-{k.end:.4g} s at {angle:g} deg, rms {k.rms:.2g} m)")
    except BimodalError as exc:
        fail_error(exc)


@identify_app.command()
def fit(
    key: Annotated[str, typer.Option(help="parameter to fit, section.key (e.g. ground.d_x)")],
    lo: Annotated[float, typer.Option(help="lower bound of the parameter")],
    hi: Annotated[float, typer.Option(help="upper bound of the parameter")],
    metric: Annotated[str, typer.Option(
        help="velocity_x, max_tip_height, hop.velocity, hop.angle_deg, "
            "peak_speed, rise, distance, ...")] = "velocity_x",
    target: Annotated[float | None, typer.Option(help="measured metric value (SI)")] = None,
    measured: Annotated[Path | None, typer.Option(
        help="motion-capture CSV to take the metric from")] = None,
    preset: Annotated[str | None, typer.Option(help="vibration or hopping")] = "vibration",
    config: Annotated[Path | None, typer.Option(help="TOML config (over the preset)")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="override, section.key=value (repeatable)")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G or a body name")] = None,
    scan: Annotated[int, typer.Option(help="values of the coarse scan before refining")] = 9,
    column: ColumnOpt = None,
    unit: UnitOpt = None,
) -> None:
    """Fit one model parameter so that a simulated metric matches a measured one."""
    from bimodal.lab.identify import fit_parameter, metric_value
    from bimodal.lab.mocap import load_mocap
    from bimodal.simulation.engine import SimulationDiverged

    if (target is None) == (measured is None):
        fail("give exactly one of --target VALUE and --measured FILE")
    try:
        cfg = _config(preset, config, set_, gravity)
        if measured is not None:
            meas = load_mocap(measured, cfg, _pairs(column, "--column"), _pairs(unit, "--unit"))
            target = metric_value(meas, metric)
        r = fit_parameter(cfg, key, target, metric, (lo, hi), scan_points=scan)
    except BimodalError as exc:
        fail_error(exc)
    except SimulationDiverged as exc:
        fail(str(exc), code=1)
    typer.echo(f"{key} = {r.value:.5g}   (bounds {lo:g} to {hi:g}, {r.evaluations} runs)")
    typer.echo(f"{metric}: simulated {r.simulated:.6g}, measured {r.target:.6g},"
               f" residual {r.residual:.3g}")
    typer.echo(f"sensitivity d {metric} / d {key} = {r.sensitivity:.4g}")
    if min(r.value - lo, hi - r.value) <= 1e-3 * (hi - lo):
        typer.echo("the fit is at a bound: widen --lo/--hi if the parameter may lie beyond")
    if r.sensitivity != 0 and math.isfinite(r.sensitivity):
        typer.echo(f"(a change of the metric by its residual moves {key} by"
                   f" {abs(r.residual / r.sensitivity):.3g})")
    else:
        typer.echo(f"the metric does not depend on {key} here: it cannot be identified from it")



# identify geometry: the command lives in cli/geometry.py (its options), the logic in
# identify_geometry.py
from .geometry import geometry_cmd  # noqa: E402

identify_app.command("geometry")(geometry_cmd)


def compare_rows(simulated: Any, measured: Any) -> list[tuple[str, str, str]]:
    """(quantity, simulated, measured) text rows for printing metrics side by side."""

    def mm(v: float) -> str:
        return "n/a" if not math.isfinite(v) else f"{v * 1e3:.4g}"

    def lst(vals: list[float], fmt: str) -> str:
        return ", ".join("n/a" if not math.isfinite(v) else format(v, fmt) for v in vals)

    rows = [("mode", simulated.mode, measured.mode),
            ("velocity_x (mm/s)", mm(simulated.velocity_x), mm(measured.velocity_x)),
            ("max tip height (mm)", mm(simulated.max_tip_height), mm(measured.max_tip_height)),
            ("contact fraction", lst(simulated.contact_fraction, ".3f"),
             lst(measured.contact_fraction, ".3f")),
            ("stick-slip (Hz)", lst(simulated.stick_slip_hz, ".3g"),
             lst(measured.stick_slip_hz, ".3g")),
            ("window (s)", f"{simulated.window.start:.3g}-{simulated.window.end:.3g}",
             f"{measured.window.start:.3g}-{measured.window.end:.3g}")]
    for key in sorted(set(simulated.hop or {}) | set(measured.hop or {})):
        a = (simulated.hop or {}).get(key)
        b = (measured.hop or {}).get(key)
        rows.append((f"hop {key}", "n/a" if not isinstance(a, int | float) else f"{a:.4g}",
                     "n/a" if not isinstance(b, int | float) else f"{b:.4g}"))
    return rows
