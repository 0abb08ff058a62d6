"""One function per simulated figure of the paper. Each runs its simulations, saves a PNG
and an SVG in the paper's layout and units, and returns its claims.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bimodal.analysis.claims import Claim, check, r_squared
from bimodal.analysis.metrics import analyse
from bimodal.model.params import Config, hopping_preset, vibration_preset
from bimodal.simulation.engine import simulate
from bimodal.views.plotting import plot_motor_frequency, pyplot

GRAVITIES = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)
FORCES = (0.092, 0.164, 0.219)
TORQUES = (0.0526, 0.0789, 0.105, 0.132)


@dataclass
class Context:
    """Where a reproduction writes and how thorough it is."""

    out: Path
    quick: bool = False
    executor: str = "process"
    progress: bool = False
    phases: int = 8
    """Initial eccentric phases per claim: every claim is checked on ensemble means."""
    figures: list[tuple[str, str, Path]] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    ensembles: list[tuple[float | None, object, dict[str, object]]] = field(default_factory=list)
    """Ensembles run so far: (duration, dataset, cell config TOML -> index), for reuse."""
    config_file: Path | None = None
    """A TOML applied over every preset the figures use (``bimodal reproduce --config``)."""
    overrides: tuple[str, ...] = ()
    """``section.key=value`` applied after it (``--set``)."""

    def _over(self, cfg: Config) -> Config:
        from bimodal.model.config_io import apply_overrides, load_config

        if self.config_file is not None:
            cfg = load_config(self.config_file, cfg)
        return apply_overrides(cfg, list(self.overrides))

    def vibration(self, F_Md: float = 0.219) -> Config:
        """The vibration preset (Sec. 3) at ``F_Md``, with the user's config over it."""
        return self._over(vibration_preset(F_Md))

    def hopping(self, T_Md: float = 0.132) -> Config:
        """The hopping preset (Sec. 4, 5) at ``T_Md``, with the user's config over it."""
        return self._over(hopping_preset(T_Md))

    @property
    def vib_duration(self) -> float:
        # ramp 1.73 s + settle 2 s + steady window: 20 s full, 12 s quick
        return 12.0 if self.quick else 20.0

    def save(self, fig, name: str, title: str, conditions: str) -> None:
        from bimodal.util.outputs import save_figure

        png = self.out / f"{name}.png"
        save_figure(fig, png, dpi=120)
        save_figure(fig, self.out / f"{name}.svg")
        pyplot().close(fig)
        self.figures.append((title, conditions, png))


def _vib(ctx: Context, F: float, g: float, duration: float) -> Config:
    return ctx.vibration(F).replace(**{"environment.gravity": g, "sim.duration": duration})


def _ensemble(ctx: Context, base: Config, grid: dict, duration: float | None = None):
    """A sweep of ``grid`` with ``ctx.phases`` initial phases per cell (member dimension).

    A one-cell grid whose cell an earlier ensemble of this reproduction already ran (the
    same configuration, duration and phases: Fig. 9's and Fig. 10's cells are Fig. 8's) is
    that ensemble's cell, not a second run of the same members."""
    import itertools

    from bimodal.model.config_io import to_toml
    from bimodal.sweep import sweep
    from bimodal.sweep.grid import Grid, apply_assignments

    g = Grid.from_mapping(grid)
    if g.n_cells == 1:
        key = to_toml(apply_assignments(base, g.assignments((0,) * len(g.axes))))
        for dur, ds, index in ctx.ensembles:
            if dur == duration and key in index:
                cell = ds.isel(index[key])
                return cell.expand_dims({a.name: list(a.values) for a in g.axes})
    ds = sweep(base, grid, executor=ctx.executor, phases=ctx.phases, duration=duration,
               progress=False)
    index = {}
    for idx in itertools.product(*(range(a.size) for a in g.axes)):
        cfg = apply_assignments(base, g.assignments(idx))
        index[to_toml(cfg)] = {a.name: i for a, i in zip(g.axes, idx, strict=True)}
    ctx.ensembles.append((duration, ds, index))
    return ds


def _pm(da, scale: float = 1.0, fmt: str = ".2f") -> str:
    """'mean +- sd' of a DataArray over its members."""
    m = float(da.mean("member", skipna=True)) * scale
    sd = float(da.std("member", ddof=1, skipna=True)) * scale if da.sizes["member"] > 1 else 0.0
    return f"{m:{fmt}} +- {sd:{fmt}}"


def _mode_text(modes) -> str:
    """Mode fractions of a member array of mode names, most frequent first."""
    names, counts = np.unique(np.asarray(modes).astype(str), return_counts=True)
    order = np.argsort(-counts, kind="stable")
    return ", ".join(f"{names[i]} {counts[i] / counts.sum():.0%}" for i in order)


def fig8(ctx: Context) -> None:
    """Fig. 8 (and Fig. 3's three forces): steady velocity against gravity, ensemble means."""
    plt = pyplot()
    ds = _ensemble(ctx, ctx.vibration(), {"force": list(FORCES), "gravity": list(GRAVITIES)},
                   duration=ctx.vib_duration)
    vel = ds["velocity_x"]
    mean = vel.mean("member", skipna=True)
    sd = vel.std("member", ddof=1, skipna=True)
    v = {F: [float(mean.sel(force=F, gravity=g)) for g in GRAVITIES] for F in FORCES}
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    for F in FORCES:
        ax.errorbar(np.array(GRAVITIES) * 1e3, np.array(v[F]) * 1e3,
                    yerr=sd.sel(force=F).values * 1e3, fmt="o-", capsize=3,
                    lw=2.2 if F == 0.219 else 1.0, label=f"F_Md = {F} N")
    ax.set_xlabel("gravity (x 1e-3 G)")
    ax.set_ylabel("velocity in X (mm/s)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    ctx.save(fig, "fig08_velocity_vs_gravity",
             "Fig. 8 / Fig. 3: vibration-propulsion velocity against gravity",
             "omega_Md = 4 pi rad/s, T_Md = 0.002 N m, F_Md set through m_e; steady window"
             f" after the ramp and 2 s of settling; mean and sd over {ctx.phases} initial"
             " eccentric phases.")
    v219 = v[0.219]

    def listed(F):
        return ", ".join(f"{float(mean.sel(force=F, gravity=g)) * 1e3:.2f}"
                         f" +- {float(sd.sel(force=F, gravity=g)) * 1e3:.2f}"
                         for g in GRAVITIES) + " mm/s"

    ctx.claims.append(check("velocity_positive", min(v219) * 1e3, listed(0.219)))
    for F in FORCES:
        rise = max(b - a for a, b in itertools.pairwise(v[F])) * 1e3
        ctx.claims.append(check(f"decreasing_in_g_{F}", rise,
                                ("decreasing: " if rise < 0 else "not monotonic: ") + listed(F)))
    r2 = r_squared(GRAVITIES, v219)
    ctx.claims.append(check("linear_in_g", r2, f"R^2 = {r2:.3f} (of the means)"))
    at1 = [v[F][1] for F in FORCES]
    step = min(b - a for a, b in itertools.pairwise(at1)) * 1e3
    ctx.claims.append(check("increasing_in_force", step,
                            ", ".join(f"{float(mean.sel(force=F, gravity=1e-3)) * 1e3:.2f}"
                                      f" +- {float(sd.sel(force=F, gravity=1e-3)) * 1e3:.2f}"
                                      for F in FORCES) + " mm/s"))


def _steady_slice(r, length: float = 5.0):
    w = analyse(r).window
    t = r.time
    m = (t >= w.start) & (t <= w.start + length)
    return m, t[m] - w.start


def fig9(ctx: Context) -> None:
    """Fig. 9: the front rod while crawling at 1.25e-3 G."""
    plt = pyplot()
    ens = _ensemble(ctx, ctx.vibration(0.219), {"gravity": [1.25e-3]},
                    duration=ctx.vib_duration).isel(gravity=0)
    r = simulate(_vib(ctx, 0.219, 1.25e-3, ctx.vib_duration).replace(**{"motor.theta_M0": 0.0}))
    m, t = _steady_slice(r)
    d = r.data.isel(rod=0)
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    # the root moves with the body (tens of mm in X, a few mm in Y) and the tip by far less
    # in Y: each gets its own axis, so neither flattens the other
    for a, name, label in ((axes[0], "x", "X position"), (axes[1], "y", "Y position")):
        tip, root = d[f"tip_{name}"].values[m], d[f"root_{name}"].values[m]
        if name == "x":
            tip, root = tip - tip[0], root - root[0]
        a.plot(t, tip * 1e3, color="tab:blue", label="tip")
        a.set_ylabel(f"tip {label} (mm)", color="tab:blue")
        a2 = a.twinx()
        a2.plot(t, root * 1e3, color="tab:orange", label="root")
        a2.set_ylabel(f"root {label} (mm)", color="tab:orange")
        lines = a.get_lines() + a2.get_lines()
        # above the axes, not on the traces (they fill the plot)
        a.legend(lines, [x.get_label() for x in lines], fontsize=8, loc="lower left",
                 bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False, borderaxespad=0.1)
    axes[2].plot(t, np.degrees(d["dphi1"].values[m]), label="joint 1, phi0 - phi1")
    axes[2].plot(t, np.degrees(d["dphi2"].values[m]), label="joint 2, phi2")
    axes[2].set_ylabel("deformation angle (deg)")
    axes[2].set_xlabel("time from the start of the steady state (s)")
    axes[2].legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2,
                   frameon=False, borderaxespad=0.1)
    for a in axes:
        a.grid(alpha=0.3)
    fig.tight_layout()
    mode = analyse(r).mode
    ctx.save(fig, "fig09_front_rod_crawling", "Fig. 9: front elastic body while crawling",
             "g = 1.25e-3 G, F_Md = 0.219 N, T_Md = 0.002 N m; 5 s of steady state of the"
             f" member from initial phase 0, which is {mode}"
             + ("" if mode == "crawling" else " (the paper's robot crawls here; ours does not)")
             + f" (the claims use all {ctx.phases} phases).")
    from bimodal.sweep import decode

    cf = ens["contact_fraction"].min("rod")
    ctx.claims.append(check("crawling_contact", float(cf.mean("member")),
                            f"contact {_pm(cf, fmt='.3f')}; {_mode_text(decode(ens['mode']))}"))
    ss = ens["stick_slip_hz"].isel(rod=0)
    ctx.claims.append(check("stick_slip_hz", float(ss.mean("member")), f"{_pm(ss)} Hz"))


def fig10(ctx: Context) -> None:
    """Fig. 10: tip height while micro-hopping at 7.5e-4 G."""
    plt = pyplot()
    ens = _ensemble(ctx, ctx.vibration(0.219), {"gravity": [7.5e-4]},
                    duration=ctx.vib_duration).isel(gravity=0)
    r = simulate(_vib(ctx, 0.219, 7.5e-4, ctx.vib_duration).replace(**{"motor.theta_M0": 0.0}))
    m, t = _steady_slice(r)
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for i, name in ((0, "front"), (1, "rear")):
        ax.plot(t, r.data["tip_y"].values[m, i] * 1e3, lw=1.0, label=f"{name} tip")
    ax.axhspan(1.0, 3.0, color="0.85", alpha=0.5, zorder=0,
               label="Sec. 3.3: max. height about 2 mm (check: 1-3 mm)")
    ax.axhline(2.0, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time from the start of the steady state (s)")
    ax.set_ylabel("tip Y position (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    ctx.save(fig, "fig10_tip_height_microhop", "Fig. 10: tip height while micro-hopping",
             "g = 7.5e-4 G, F_Md = 0.219 N, T_Md = 0.002 N m; 5 s of steady state of the"
             f" member from initial phase 0 (the claims use all {ctx.phases} phases).")
    from bimodal.sweep import decode

    modes = decode(ens["mode"]).values.astype(str)
    ctx.claims.append(check("micro_hopping", float(np.mean(modes == "micro-hopping")),
                            _mode_text(modes)))
    h = ens["max_tip_height"]
    ctx.claims.append(check("micro_hop_height", float(h.mean("member")) * 1e3,
                            f"{_pm(h, 1e3)} mm"))


def _worst(key: str, values: list[float]) -> float:
    """The value farthest outside (or nearest the edge of) the claim's band: all must hold."""
    from bimodal.analysis.paper import CLAIMS

    c = CLAIMS[key]
    vals = [v if v is not None else math.nan for v in values]
    if not vals or any(math.isnan(v) for v in vals):
        return math.nan
    mid = 0.5 * (c.lo + c.hi)
    return max(vals, key=lambda v: abs(v - mid))


def _hop_run(ctx: Context, T: float, model: str = "ideal", duration: float = 1.5):
    cfg = ctx.hopping(T).replace(**{"sim.duration": duration, "motor.model": model})
    return simulate(cfg)


def fig11(ctx: Context) -> None:
    """Fig. 11: motor frequency for the four reaction torques, hop marked."""
    runs = [_hop_run(ctx, T, "pid") for T in TORQUES]
    fig = plot_motor_frequency(runs, [f"T_Md = {T} N m" for T in TORQUES], t_max=1.2)
    ax = fig.axes[0]
    ax.axhline(25.0, color="k", ls="--", lw=0.8, label="Sec. 4.2.1: target 25 Hz")
    ax.legend(fontsize=8)
    ctx.save(fig, "fig11_motor_frequency_torques", "Fig. 11: motor frequency against time",
             "PID speed control at 100 Hz tracking the ideal ramp to 25 Hz; g = 1.25e-3 G,"
             " F_Md = 14.31 N; dots mark lift-off.")


def fig12(ctx: Context) -> None:
    """Fig. 12-like snapshot sequence of one rotational hop (T_Md = 0.132 N m)."""
    from bimodal.views.animation import FrameRenderer

    plt = pyplot()
    r = _hop_run(ctx, 0.132, duration=1.2)
    frames = FrameRenderer(r, 320, 320, inset_zoom=0.0)
    times = (0.0, 0.15, 0.25, 0.272, 0.35, 0.5, 0.7, 1.0)
    fig, axes = plt.subplots(2, 4, figsize=(10, 5.8))
    tc = analyse(r).hop
    tc = tc["contact_time"] if tc else math.nan
    for a, tt in zip(axes.ravel(), times, strict=True):
        k = int(np.clip(np.searchsorted(r.time, tt), 0, len(r.time) - 1))
        a.imshow(frames.draw(k, float(r.time[k])))  # each frame has its scale bar
        a.set_axis_off()
        if abs(tt - 0.272) < 1e-9:
            a.set_title(f"first edge contact {tc:.3f} s (Sec. 4.2.2: 0.28 s)", fontsize=8)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from bimodal.views.animation import CORNER_HIT, SLIP, STICK, TRACE, WEIGHT

    def rgb(c):
        return tuple(v / 255 for v in c)

    handles = [Line2D([], [], marker="o", ls="", color=rgb(STICK), label="tip sticks"),
               Line2D([], [], marker="o", ls="", color=rgb(SLIP), label="tip slips"),
               Line2D([], [], marker="o", ls="", color=rgb(CORNER_HIT),
                      label="corner on the ground (edge contact)"),
               Line2D([], [], color=rgb(TRACE), label="CoM trace"),
               Patch(color=rgb(WEIGHT), label="eccentric weight")]
    fig.legend(handles=handles, loc="lower center", ncols=5, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    ctx.save(fig, "fig12_hop_snapshots", "Fig. 12: snapshots of one rotational hop",
             "g = 1.25e-3 G, T_Md = 0.132 N m, F_Md = 14.31 N; the camera follows the CoM.")


def fig15(ctx: Context) -> None:
    """Fig. 15: hop velocity and hop angle against the reaction torque."""
    plt = pyplot()
    ens = _ensemble(ctx, ctx.hopping(), {"torque": list(TORQUES)}, duration=1.5)

    def stat(name):
        da = ens[name]
        return (da.mean("member", skipna=True).values, da.std("member", ddof=1,
                                                              skipna=True).values)

    v, v_sd = stat("hop_velocity")
    a, a_sd = stat("hop_angle_deg")
    ca, ca_sd = stat("hop_contact_angle_deg")
    tcs, tcs_sd = stat("hop_contact_time")
    hopped = np.isfinite(ens["hop_angle_deg"].values).sum(axis=-1)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    axes[0].errorbar(TORQUES, v, yerr=v_sd, fmt="o-", capsize=3)
    axes[0].set_xlabel("reaction torque T_Md (N m)")
    axes[0].set_ylabel("hop velocity (m/s)")
    axes[1].errorbar(TORQUES, a, yerr=a_sd, fmt="o-", capsize=3, label="simulation")
    axes[1].axhspan(77.3 * (1 - 0.031), 77.3 * (1 + 0.031), color="0.85", zorder=0,
                    label="Sec. 4.2.2, 4.4: 77.3 deg +- 3.1%")
    axes[1].axhline(77.3, color="k", ls="--", lw=0.8)
    axes[1].set_xlabel("reaction torque T_Md (N m)")
    axes[1].set_ylabel("hop angle (deg)")
    axes[1].set_ylim(0, 90)
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save(fig, "fig15_hop_velocity_angle", "Fig. 15: hop velocity and hop angle",
             "g = 1.25e-3 G, F_Md = 14.31 N, ideal motor profile; hop velocity is the mean"
             " CoM velocity over one motor period after lift-off; mean and sd over"
             f" {ctx.phases} initial eccentric phases.")
    r2 = r_squared(TORQUES, v)
    note = "" if (hopped == ens.sizes["member"]).all() else (
        " (hopped: " + ", ".join(str(int(n)) for n in hopped) + f" of {ens.sizes['member']})")
    ctx.claims.append(check("hop_velocity_linear", r2, f"R^2 = {r2:.4f} (of the means)"
                            + note))
    ctx.claims.append(check("hop_angle", _worst("hop_angle", list(a)), ", ".join(
        f"{x:.1f} +- {s:.1f}" for x, s in zip(a, a_sd, strict=True)) + " deg"))
    ctx.claims.append(check("contact_angle", _worst("contact_angle", list(ca)), ", ".join(
        f"{x:.1f} +- {s:.1f}" for x, s in zip(ca, ca_sd, strict=True)) + " deg"))
    ctx.claims.append(check("contact_time", float(tcs[-1]),
                            f"{tcs[-1]:.3f} +- {tcs_sd[-1]:.3f} s"))


SEC51 = ((0.37, 0.00158), (1.47, 0.00316), (3.30, 0.00632), (5.86, 0.0126), (9.16, 0.0253))


def fig16(ctx: Context) -> None:
    """Fig. 16: motor frequency for the inertial-force conditions of Sec. 5.1."""
    runs, labels = [], []
    for F, T in SEC51:
        cfg = ctx.hopping(T).with_force(F)
        cfg = cfg.replace(**{"sim.duration": min(cfg.ramp_time + 1.0, 8.0), "motor.model": "pid"})
        runs.append(simulate(cfg))
        labels.append(f"F_Md = {F} N, T_Md = {T * 1e3:.2f} mN m")
    fig = plot_motor_frequency(runs, labels, mark_hop=False)
    ax = fig.axes[0]
    for r in runs:
        ax.plot([r.time[-1]], [r["omega_M"].values[-1] / (2 * math.pi)], "|", color="k", ms=10)
    ax.set_title("each run ends 1 s after its ramp (J_M omega_Md / T_Md), at most 8 s:\nthe"
                 " ramps differ, so the curves end at different times (|)", fontsize=8)
    fig.tight_layout()  # again: the two-line title came after the first layout (was clipped)
    ctx.save(fig, "fig16_motor_frequency_forces", "Fig. 16: motor frequency for the Sec. 5.1"
             " conditions", "r_e = 1 mm, F_Md set through omega_Md; PID control; g = 1.25e-3 G."
             " Each run lasts its ramp time J_M omega_Md / T_Md plus 1 s (at most 8 s), so the"
             " curves end at different times.")


MAP_GRID = {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}
"""The Fig. 17(b) map of Sec. 5.2 (N, N m)."""
QUICK_MAP_GRID = {"force": "0:10:2",
                  "torque": "0,0.0015,0.003,0.0045,0.006,0.012,0.018,0.024,0.03"}
"""The map of ``--quick``."""


def experiment_phases(ctx: Context) -> int:
    """Initial phases of the Fig. 17(a) grid: those of the map, half of them in quick."""
    return max(1, ctx.phases // 2) if ctx.quick else ctx.phases


def fig17(ctx: Context) -> None:
    """Fig. 17(b): the mode and velocity map over F_Md and T_Md; Fig. 17(a): the experiment's
    25 conditions simulated, beside it."""
    from bimodal.sweep import majority_view, save_map, sweep
    from bimodal.views.plotting_map import plot_map

    grid = QUICK_MAP_GRID if ctx.quick else MAP_GRID
    ds = sweep(ctx.hopping(), grid, executor=ctx.executor, progress=ctx.progress,
               phases=ctx.phases)
    save_map(ds, ctx.out / "fig17_map.nc")
    view = majority_view(ds)
    fig = plot_map(view)
    ax = fig.axes[0]
    ax.axhline(5.0, color="magenta", ls="--", lw=1.2)  # the map's T_Md axis is in mN m
    # inside the axes: a label outside them makes the layout push the colour bar away
    ax.text(0.99, 5.0, "Sec. 5.3.2: vibration propulsion below 5 mN m",
            transform=ax.get_yaxis_transform(), color="magenta", fontsize=7, va="bottom",
            ha="right", bbox={"facecolor": "white", "alpha": 0.7, "pad": 1, "lw": 0})
    ctx.save(fig, "fig17b_mode_velocity_map", "Fig. 17(b): locomotion mode and velocity map",
             f"g = 1.25e-3 G; grid {grid['force']} N x {grid['torque']} N m; markers: the"
             f" majority mode over {ctx.phases} initial eccentric phases, colour: the mean"
             " velocity; heavy line: vibration-propulsion region (majority).")
    prob = view.assign(mode_probability=ds["mode_probability"])
    fig = plot_map(prob, var="mode_probability")
    ctx.save(fig, "fig17c_majority_probability", "Fig. 17(b), ensemble: how sure each cell is",
             f"The fraction of the {ctx.phases} initial phases that end in the majority mode"
             " (markers) of each cell; 1 means every phase agrees.")
    _region_claims(ctx, ds, view)
    fig17a(ctx, view)


def fig17a(ctx: Context, full=None) -> None:
    """Fig. 17(a): the experiment's 5 x 5 conditions (Sec. 5.1) simulated, beside the full
    map ``full`` (a majority view; drawn without it if None), with the paper's stated modes
    marked, and the experiment's claims (Sec. 5.3.1)."""
    from bimodal.analysis.map_claims import EXPERIMENT_FORCES, EXPERIMENT_TORQUES
    from bimodal.sweep import majority_view, save_map, sweep

    n = experiment_phases(ctx)
    ds = sweep(ctx.hopping(), {"force": list(EXPERIMENT_FORCES),
                                  "torque": list(EXPERIMENT_TORQUES)},
               executor=ctx.executor, progress=ctx.progress, phases=n)
    save_map(ds, ctx.out / "fig17a_grid.nc")
    fig = plot_experiment_grid(majority_view(ds), full)
    ctx.save(fig, "fig17a_experiment_grid", "Fig. 17(a) from simulation: the experiment's 25"
             " conditions", f"g = 1.25e-3 G; F_Md {', '.join(map(str, EXPERIMENT_FORCES))} N x"
             f" T_Md {', '.join(f'{t * 1e3:g}' for t in EXPERIMENT_TORQUES)} mN m (Sec. 5.1);"
             f" markers: the majority mode over {n} initial eccentric phases, number: the"
             " fraction of the phases in it, colour: the mean velocity, heavy line: the"
             " vibration region. Magenta letters: the modes the paper states for the"
             " experiment (Sec. 5.3.1: C crawling at the smallest force, M micro-hopping"
             " under F_Md = 5.86 and 9.16 N, V vibration propulsion, sub-mode not stated;"
             " all at T_Md <= 5 mN m, the dashed line)."
             + (" Right: the full map, the 25 conditions as magenta crosses."
                if full is not None else ""))
    _experiment_claims(ctx, ds)


PAPER_MARKS = {0.37: "C", 1.47: "V", 3.30: "V", 5.86: "M", 9.16: "M"}
"""The modes the paper states at the experiment's forces for T_Md <= 5 mN m (Sec. 5.3.1,
5.3.2): C crawling (the smallest force: "the crawling motion was shifted to the
micro-hopping motion while increasing the centrifugal force"), M micro-hopping ("under
F_Md = 5.86, 9.16 N"), V vibration propulsion of a sub-mode the text does not name."""


def plot_experiment_grid(grid, full=None):
    """The 5 x 5 grid as evenly spaced cells (the conditions double in T_Md), beside the full
    map on the same colour scale; both majority views."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from bimodal.model.vocabulary import VIBRATION_MODES, decode
    from bimodal.views.plotting_map import (
        MODE_MARKERS,
        _draw_map,
        _marker_style,
        _norm_and_cmap,
        _outline,
    )

    g = grid.transpose("torque", "force", ...)
    force, torque = g["force"].values, g["torque"].values
    vel = g["velocity"].values * 1e3
    values = vel if full is None else np.concatenate([vel.ravel(),
                                                      full["velocity"].values.ravel() * 1e3])
    norm, cmap_name = _norm_and_cmap(values)
    cmap = matplotlib.colormaps[cmap_name].with_extremes(bad="0.75")
    fig = Figure(figsize=(12.0 if full is not None else 6.4, 5.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 2 if full is not None else 1, 1)
    xe, ye = np.arange(len(force) + 1) - 0.5, np.arange(len(torque) + 1) - 0.5
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(vel), norm=norm, cmap=cmap)
    modes = decode(g["mode"]).values.astype(str)
    _outline(ax, xe, ye, np.isin(modes, VIBRATION_MODES))
    X, Y = np.meshgrid(np.arange(len(force)), np.arange(len(torque)))
    for name, mk in MODE_MARKERS.items():
        sel = modes == name
        if sel.any():
            ax.scatter(X[sel], Y[sel], marker=mk, s=90, linewidths=0.8, label=name,
                       **_marker_style(mk))
    if "mode_probability" in g:
        for (j, i), p in np.ndenumerate(g["mode_probability"].values):
            ax.text(i + 0.3, j - 0.3, f"{p:.2f}", fontsize=6, ha="center", va="center")
    for i, F in enumerate(force):
        for j, T in enumerate(torque):
            if T <= 0.005 and round(float(F), 2) in PAPER_MARKS:
                ax.text(i - 0.3, j + 0.28, PAPER_MARKS[round(float(F), 2)], color="magenta",
                        fontsize=9, fontweight="bold", ha="center", va="center")
    ax.axhline(int((torque <= 0.005).sum()) - 0.5, color="magenta", ls="--", lw=1.0)
    ax.set_xticks(range(len(force)), [f"{F:g}" for F in force])
    ax.set_yticks(range(len(torque)), [f"{T * 1e3:g}" for T in torque])
    ax.set_xlabel("F_Md (N)")
    ax.set_ylabel("T_Md (mN m)")
    ax.set_title("Fig. 17(a) conditions, simulated", fontsize="medium")
    axes = [ax]
    if full is not None:
        ax2 = fig.add_subplot(1, 2, 2)
        cells = full.sizes["force"] * full.sizes["torque"]
        msize = float(np.clip(4000.0 / cells, 6.0, 60.0))
        mesh = _draw_map(ax2, full, full, "velocity", "force", "torque", norm, cmap, 1e3,
                         msize)
        F2, T2 = np.meshgrid(force, torque * 1e3)
        ax2.scatter(F2.ravel(), T2.ravel(), marker="+", s=40, color="magenta", linewidths=1.2)
        ax2.axhline(5.0, color="magenta", ls="--", lw=1.0)
        ax2.set_title("Fig. 17(b): the full map", fontsize="medium")
        axes.append(ax2)
    fig.colorbar(mesh, ax=axes, label="velocity along X (mm/s)", shrink=0.9)
    seen = {}
    for a in axes:
        for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    seen["vibration propulsion (outlined)"] = Line2D([], [], color="k", linewidth=2.5)
    seen["paper (Sec. 5.3.1): C crawling, M micro-hopping, V vibration"] = Line2D(
        [], [], color="magenta", marker="$C$", ls="")
    seen["T_Md = 5 mN m"] = Line2D([], [], color="magenta", ls="--")
    fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center",
               ncols=min(len(seen), 4), fontsize="small", frameon=False)
    fig.suptitle("g = 1.25e-3 G")
    return fig


def _region_claims(ctx: Context, ds, view) -> None:
    """Sec. 5.3.2 on the map: vibration below 5 mN m, the velocities, the clear boundary and
    hopping above vibration (:mod:`bimodal.analysis.map_claims`)."""
    from bimodal.analysis import map_claims as mc

    for key, m in mc.measure_map(ds, view).items():
        ctx.claims.append(check(key, m.value, m.text))


def _experiment_claims(ctx: Context, ds) -> None:
    """Sec. 5.3.1 on the simulated 25 conditions (:mod:`bimodal.analysis.map_claims`)."""
    from bimodal.analysis import map_claims as mc

    for key, m in mc.measure_experiment(ds).items():
        ctx.claims.append(check(key, m.value, m.text))


def eq25(ctx: Context) -> None:
    """Eq. 25: d_y from the restitution coefficient."""
    d = ctx.hopping().d_y
    ctx.claims.append(check("damping_eq25", d, f"{d:.1f} N s/m"))


STEPS = {"fig8": fig8, "fig9": fig9, "fig10": fig10, "fig11": fig11, "fig12": fig12,
         "fig15": fig15, "fig16": fig16, "fig17": fig17, "eq25": eq25}
