"""One function per simulated figure of the paper. Each runs its simulations, saves a PNG
and an SVG in the paper's layout and units, and returns its claims.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import analyse
from ..params import Config, hopping_preset, vibration_preset
from ..plotting import plot_motor_frequency, pyplot
from ..simulation import simulate
from .claims import Claim, between, r_squared, within

GRAVITIES = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)
FORCES = (0.092, 0.164, 0.219)
TORQUES = (0.0526, 0.0789, 0.105, 0.132)


@dataclass
class Context:
    """Where a reproduction writes and how thorough it is."""

    out: Path
    quick: bool = False
    executor: str = "process"
    figures: list[tuple[str, str, Path]] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)

    @property
    def vib_duration(self) -> float:
        # ramp 1.73 s + settle 2 s + steady window: 20 s full, 12 s quick
        return 12.0 if self.quick else 20.0

    def save(self, fig, name: str, title: str, conditions: str) -> None:
        from ..outputs import save_figure

        png = self.out / f"{name}.png"
        save_figure(fig, png, dpi=120)
        save_figure(fig, self.out / f"{name}.svg")
        pyplot().close(fig)
        self.figures.append((title, conditions, png))


def _vib(F: float, g: float, duration: float) -> Config:
    return vibration_preset(F).replace(**{"environment.gravity": g, "sim.duration": duration})


def fig8(ctx: Context) -> None:
    """Fig. 8 (and Fig. 3's three forces): steady velocity against gravity."""
    plt = pyplot()
    v = {F: [analyse(simulate(_vib(F, g, ctx.vib_duration))).velocity_x for g in GRAVITIES]
         for F in FORCES}
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    for F in FORCES:
        ax.plot(np.array(GRAVITIES) * 1e3, np.array(v[F]) * 1e3, "o-",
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
             " after the ramp and 2 s of settling.")
    v219 = v[0.219]
    ctx.claims.append(Claim("Fig. 8", "velocity > 0 at every g (F_Md = 0.219 N)", "> 0",
                            ", ".join(f"{x * 1e3:.2f}" for x in v219) + " mm/s", "-",
                            min(v219) > 0))
    for F in FORCES:
        dec = all(b < a for a, b in itertools.pairwise(v[F]))
        ctx.claims.append(Claim("Fig. 3, 8" if F == 0.219 else "Fig. 3",
                                f"velocity decreases as gravity increases (F_Md = {F} N)",
                                "decreasing", "decreasing" if dec else "not monotonic: "
                                + ", ".join(f"{x * 1e3:.2f}" for x in v[F]) + " mm/s",
                                "strictly", dec))
    r2 = r_squared(GRAVITIES, v219)
    ctx.claims.append(Claim("Fig. 3, 8", "velocity is linear in gravity", "linear",
                            f"R^2 = {r2:.3f}", "R^2 >= 0.9", r2 >= 0.9))
    at1 = [v[F][1] for F in FORCES]
    inc = all(b > a for a, b in itertools.pairwise(at1))
    ctx.claims.append(Claim("Fig. 3", "larger F_Md gives larger velocity (1e-3 G)",
                            "increasing", ", ".join(f"{x * 1e3:.2f}" for x in at1) + " mm/s",
                            "strictly", inc))


def _steady_slice(r, length: float = 5.0):
    w = analyse(r).window
    t = r.time
    m = (t >= w.start) & (t <= w.start + length)
    return m, t[m] - w.start


def fig9(ctx: Context) -> None:
    """Fig. 9: the front rod while crawling at 1.25e-3 G."""
    plt = pyplot()
    r = simulate(_vib(0.219, 1.25e-3, ctx.vib_duration))
    met = analyse(r)
    m, t = _steady_slice(r)
    d = r.data.isel(rod=0)
    fig, axes = plt.subplots(3, 1, figsize=(6.4, 7.0), sharex=True)
    axes[0].plot(t, (d["tip_x"].values[m] - d["tip_x"].values[m][0]) * 1e3, label="tip")
    axes[0].plot(t, (d["root_x"].values[m] - d["root_x"].values[m][0]) * 1e3, label="root")
    axes[0].set_ylabel("X position (mm)")
    axes[1].plot(t, d["tip_y"].values[m] * 1e3, label="tip")
    axes[1].plot(t, d["root_y"].values[m] * 1e3, label="root")
    axes[1].set_ylabel("Y position (mm)")
    axes[2].plot(t, np.degrees(d["dphi1"].values[m]), label="joint 1, phi0 - phi1")
    axes[2].plot(t, np.degrees(d["dphi2"].values[m]), label="joint 2, phi2")
    axes[2].set_ylabel("deformation angle (deg)")
    axes[2].set_xlabel("time from the start of the steady state (s)")
    for a in axes:
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    ctx.save(fig, "fig09_front_rod_crawling", "Fig. 9: front elastic body while crawling",
             "g = 1.25e-3 G, F_Md = 0.219 N, T_Md = 0.002 N m; 5 s of steady state.")
    cf = min(met.contact_fraction)
    ctx.claims.append(Claim("Sec. 3.3, Fig. 9", "crawling at 1.25e-3 G: tips keep contact",
                            "crawling", f"{met.mode}, contact {cf:.3f}", "contact >= 0.99",
                            cf >= 0.99))
    ss = met.stick_slip_hz[0]
    ctx.claims.append(Claim("Fig. 4, 9", "front rod sticks and slips with the 2 Hz motor",
                            "2 Hz", f"{ss:.2f} Hz", "1.5-2.5 Hz", between(ss, 1.5, 2.5)))


def fig10(ctx: Context) -> None:
    """Fig. 10: tip height while micro-hopping at 7.5e-4 G."""
    plt = pyplot()
    r = simulate(_vib(0.219, 7.5e-4, ctx.vib_duration))
    met = analyse(r)
    m, t = _steady_slice(r)
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for i, name in ((0, "front"), (1, "rear")):
        ax.plot(t, r.data["tip_y"].values[m, i] * 1e3, lw=1.0, label=f"{name} tip")
    ax.set_xlabel("time from the start of the steady state (s)")
    ax.set_ylabel("tip Y position (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    ctx.save(fig, "fig10_tip_height_microhop", "Fig. 10: tip height while micro-hopping",
             "g = 7.5e-4 G, F_Md = 0.219 N, T_Md = 0.002 N m; 5 s of steady state.")
    h = met.max_tip_height
    ctx.claims.append(Claim("Sec. 3.3, Fig. 10", "micro-hopping at 7.5e-4 G", "micro-hopping",
                            met.mode, "-", met.mode == "micro-hopping"))
    ctx.claims.append(Claim("Sec. 3.3, Fig. 10", "maximum micro-hop height", "about 2 mm",
                            f"{h * 1e3:.2f} mm", "1-3 mm", between(h, 1e-3, 3e-3)))


def _hop_run(T: float, model: str = "ideal", duration: float = 1.5):
    cfg = hopping_preset(T).replace(**{"sim.duration": duration, "motor.model": model})
    return simulate(cfg)


def fig11(ctx: Context) -> None:
    """Fig. 11: motor frequency for the four reaction torques, hop marked."""
    runs = [_hop_run(T, "pid") for T in TORQUES]
    fig = plot_motor_frequency(runs, [f"T_Md = {T} N m" for T in TORQUES], t_max=1.2)
    ctx.save(fig, "fig11_motor_frequency_torques", "Fig. 11: motor frequency against time",
             "PID speed control at 100 Hz tracking the ideal ramp to 25 Hz; g = 1.25e-3 G,"
             " F_Md = 14.31 N; dots mark lift-off.")


def fig12(ctx: Context) -> None:
    """Fig. 12-like snapshot sequence of one rotational hop (T_Md = 0.132 N m)."""
    from ..animation import FrameRenderer

    plt = pyplot()
    r = _hop_run(0.132, duration=1.2)
    frames = FrameRenderer(r, 320, 320, inset_zoom=0.0)
    times = (0.0, 0.15, 0.25, 0.272, 0.35, 0.5, 0.7, 1.0)
    fig, axes = plt.subplots(2, 4, figsize=(10, 5.4))
    for a, tt in zip(axes.ravel(), times, strict=True):
        k = int(np.clip(np.searchsorted(r.time, tt), 0, len(r.time) - 1))
        a.imshow(frames.draw(k, float(r.time[k])))
        a.set_axis_off()
    fig.tight_layout()
    ctx.save(fig, "fig12_hop_snapshots", "Fig. 12: snapshots of one rotational hop",
             "g = 1.25e-3 G, T_Md = 0.132 N m, F_Md = 14.31 N; the camera follows the CoM.")


def fig15(ctx: Context) -> None:
    """Fig. 15: hop velocity and hop angle against the reaction torque."""
    plt = pyplot()
    hops = [analyse(_hop_run(T)).hop for T in TORQUES]
    v = [h["velocity"] if h else math.nan for h in hops]
    a = [h["angle_deg"] if h else math.nan for h in hops]
    ca = [h["contact_angle_deg"] if h else math.nan for h in hops]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    axes[0].plot(TORQUES, v, "o-")
    axes[0].set_xlabel("reaction torque T_Md (N m)")
    axes[0].set_ylabel("hop velocity (m/s)")
    axes[1].plot(TORQUES, a, "o-", label="simulation")
    axes[1].axhline(77.3, color="k", ls="--", lw=0.8, label="paper (experiment) 77.3 deg")
    axes[1].set_xlabel("reaction torque T_Md (N m)")
    axes[1].set_ylabel("hop angle (deg)")
    axes[1].set_ylim(0, 90)
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    ctx.save(fig, "fig15_hop_velocity_angle", "Fig. 15: hop velocity and hop angle",
             "g = 1.25e-3 G, F_Md = 14.31 N, ideal motor profile; hop velocity is the mean"
             " CoM velocity over one motor period after lift-off.")
    r2 = r_squared(TORQUES, v)
    ctx.claims.append(Claim("Fig. 13, 15", "hop velocity linear in reaction torque", "linear",
                            f"R^2 = {r2:.4f}", "R^2 >= 0.98", r2 >= 0.98))
    ok = all(within(x, 77.3, 0.031) for x in a)
    ctx.claims.append(Claim("Sec. 4.2.2, 4.4", "hop angle about constant at 77.3 deg",
                            "77.3 deg", ", ".join(f"{x:.1f}" for x in a) + " deg", "+-3.1%", ok))
    ok = all(between(x, 53.0, 58.0) for x in ca)
    ctx.claims.append(Claim("Sec. 4.2.2", "contact angle at collision", "55-56 deg",
                            ", ".join(f"{x:.1f}" for x in ca) + " deg", "53-58 deg", ok))
    tc = hops[-1]["contact_time"] if hops[-1] else math.nan
    ctx.claims.append(Claim("Sec. 4.2.2, Fig. 12", "first edge contact (T_Md = 0.132 N m)",
                            "0.28 s", f"{tc:.3f} s", "+-0.02 s", between(tc, 0.26, 0.30)))


SEC51 = ((0.37, 0.00158), (1.47, 0.00316), (3.30, 0.00632), (5.86, 0.0126), (9.16, 0.0253))


def fig16(ctx: Context) -> None:
    """Fig. 16: motor frequency for the inertial-force conditions of Sec. 5.1."""
    runs, labels = [], []
    for F, T in SEC51:
        cfg = hopping_preset(T).with_force(F)
        cfg = cfg.replace(**{"sim.duration": min(cfg.ramp_time + 1.0, 8.0), "motor.model": "pid"})
        runs.append(simulate(cfg))
        labels.append(f"F_Md = {F} N, T_Md = {T * 1e3:.2f} mN m")
    fig = plot_motor_frequency(runs, labels, mark_hop=False)
    ctx.save(fig, "fig16_motor_frequency_forces", "Fig. 16: motor frequency for the Sec. 5.1"
             " conditions", "r_e = 1 mm, F_Md set through omega_Md; PID control; g = 1.25e-3 G.")


def fig17(ctx: Context) -> None:
    """Fig. 17(b): the mode and velocity map over F_Md and T_Md."""
    from ..plotting_map import plot_map
    from ..sweep import save_map, sweep

    if ctx.quick:
        grid = {"force": "0:10:2", "torque": "0,0.0015,0.003,0.0045,0.006,0.012,0.018,0.024,0.03"}
    else:
        grid = {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}
    ds = sweep(hopping_preset(), grid, executor=ctx.executor, progress=False)
    save_map(ds, ctx.out / "fig17_map.nc")
    fig = plot_map(ds)
    ctx.save(fig, "fig17b_mode_velocity_map", "Fig. 17(b): locomotion mode and velocity map",
             f"g = 1.25e-3 G; grid {grid['force']} N x {grid['torque']} N m; heavy line:"
             " vibration-propulsion region.")
    _map_claims(ctx, ds)


def _map_claims(ctx: Context, ds) -> None:
    from ..sweep import VIBRATION_MODES, decode

    mode = decode(ds["mode"])
    torque = ds["torque"].values if "torque" in ds.coords else ds["command.T_Md"].values
    tdim = "torque" if "torque" in ds.dims else "command.T_Md"
    fdim = "force" if "force" in ds.dims else "command.F_Md"
    force = ds[fdim].values
    # F_Md = 0 (no motor force) cannot propel at all: the claim is about F_Md > 0
    low = mode.sel({tdim: torque[torque <= 0.005 + 1e-12], fdim: force[force > 0]})
    vib = np.isin(low.values.astype(str), list(VIBRATION_MODES))
    ctx.claims.append(Claim("Sec. 5.3.2", "vibration propulsion at every F_Md > 0 for"
                            " T_Md <= 5 mN m",
                            "all cells", f"{vib.sum()} of {vib.size} cells", "all",
                            bool(vib.all())))
    row = ds.sel({tdim: 0.0015}, method="nearest")
    f = row[fdim].values
    vel = row["velocity_x"].values
    row_vp = np.isin(mode.sel({tdim: 0.0015}, method="nearest").values.astype(str),
                     list(VIBRATION_MODES))
    ok = np.isfinite(vel) & (f > 0) & row_vp
    r2 = r_squared(f[ok], vel[ok])
    ctx.claims.append(Claim("Sec. 5.3.2", "vibration velocity proportional to F_Md"
                            " (vibration cells of the T_Md = 1.5 mN m row)", "proportional",
                            f"R^2 = {r2:.3f} over {int(ok.sum())} cells", "R^2 >= 0.95",
                            bool(r2 >= 0.95)))
    v = ds["velocity"].values
    names = mode.values.astype(str)
    rh = v[(names == "rotational-hopping") & np.isfinite(v)]
    vp = v[np.isin(names, list(VIBRATION_MODES)) & np.isfinite(v)]
    if rh.size > 1 and vp.size > 1:
        cv_rh = float(np.std(rh) / abs(np.mean(rh)))
        cv_vp = float(np.std(vp) / abs(np.mean(vp)))
        ctx.claims.append(Claim("Sec. 5.3.2", "rotational-hopping velocity varies little"
                                " (relative spread below the vibration modes')", "small",
                                f"CV {cv_rh:.2f} (hopping) vs {cv_vp:.2f} (vibration)",
                                "CV_hop < CV_vib", cv_rh < cv_vp))


def eq25(ctx: Context) -> None:
    """Eq. 25: d_y from the restitution coefficient."""
    d = Config().d_y
    ctx.claims.append(Claim("Eq. 25", "normal damping from R_ey = 0.296", "150.2 N s/m",
                            f"{d:.1f} N s/m", "+-0.05", within(d, 150.2, 0.05 / 150.2)))


STEPS = {"fig8": fig8, "fig9": fig9, "fig10": fig10, "fig11": fig11, "fig12": fig12,
         "fig15": fig15, "fig16": fig16, "fig17": fig17, "eq25": eq25}
