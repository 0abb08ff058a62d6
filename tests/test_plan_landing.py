"""The landing controller (planning/landing.py): the rotor as a reaction wheel in flight."""

import math
from dataclasses import replace

import numpy as np
import pytest

from bimodal import hopping_preset
from bimodal.core.layout import Q_W
from bimodal.planning.landing import (
    FLIP_ANGLE,
    LandingControl,
    angular_momentum_G,
    controlled_hop,
    flight_command,
    rate_per_rotor_speed,
    rotor_speed_for_rate,
    time_to_touchdown,
    wrap,
)
from bimodal.planning.surrogate import planning_config, tipped_over
from bimodal.simulation.simulator import MotorCommand, Simulator


def _floating(**kw):
    """The hopping preset's robot floating free: no gravity, 0.5 m above the ground."""
    return planning_config(hopping_preset()).replace(**{"environment.gravity": 0.0,
                                                        "sim.drop_height": 0.5, **kw})


def _spun_up(cfg, omega=157.0, T=0.132):
    sim = Simulator(cfg)
    st = sim.reset()
    assert (st.rod_contact == 0).all() and (st.corner_contact == 0).all()
    st = sim.step(0.5, MotorCommand(omega_Md=omega, T_Md=T))
    return sim, st


def test_braking_in_flight_hands_the_rotor_momentum_to_the_body_to_round_off():
    # with the eccentric weight's offset s = m_e r_e negligible (1e-15 kg m) the body's
    # equation in flight is I theta'' = -J_M omega_M': braking the rotor from omega_M to
    # rest changes the body's rate by exactly J_M omega_M / I
    cfg = _floating(**{"motor.m_e": 1e-12})
    sim, st = _spun_up(cfg)
    w0, wm0 = st.velocity[2], st.omega_M
    assert wm0 == pytest.approx(157.0)
    st = sim.step(0.5, MotorCommand(brake=True, T_Md=0.132))
    assert st.omega_M == 0.0
    dw = st.velocity[2] - w0
    k = rate_per_rotor_speed(cfg)
    assert k == pytest.approx(-cfg.motor.J_M / cfg.body.I, rel=1e-9)
    assert dw == pytest.approx(k * (st.omega_M - wm0), rel=1e-12)
    assert dw == pytest.approx(cfg.motor.J_M * wm0 / cfg.body.I, rel=1e-12)


def test_the_angular_momentum_about_the_true_com_is_kept_in_flight():
    # the preset's eccentric weight: L_G (Eq. L of the module) is what stays, within the
    # integrator's error (2.5e-4 of the rotor's momentum measured); the body's rate change
    # is then the rotor's times -(J_M + s v.u - s^2/M) / (I + 2 s v.u - s^2/M) at the
    # weight's final angle, not its mean over a turn (1.3 % apart here)
    cfg = _floating()
    sim, st = _spun_up(cfg)
    L0, wm0 = angular_momentum_G(cfg, st), st.omega_M
    assert abs(L0) < 1e-3 * cfg.motor.J_M * wm0     # spun up from rest: L_G stays 0
    st = sim.step(0.5, MotorCommand(brake=True, T_Md=0.132))
    L1 = angular_momentum_G(cfg, st)
    assert abs(L1 - L0) < 1e-3 * cfg.motor.J_M * wm0
    assert rate_per_rotor_speed(cfg) == pytest.approx(-0.01630, abs=1e-5)


def test_rotor_speed_for_rate_inverts_the_momentum():
    cfg = _floating()
    k = rate_per_rotor_speed(cfg)
    L_G = 0.028
    for rate in (-0.5, 0.0, 0.7):
        wm = rotor_speed_for_rate(cfg, L_G, rate)
        # the rate at that speed, L_G fixed (mean over a turn of the weight)
        assert rotor_speed_for_rate(cfg, L_G, rate + 0.1) - wm == pytest.approx(0.1 / k)
    assert rotor_speed_for_rate(cfg, L_G, 0.0) == pytest.approx(L_G / cfg.motor.J_M, rel=1e-3)


def test_flight_command_turns_the_body_toward_upright_and_is_deterministic():
    cfg = _floating()
    _sim, st = _spun_up(cfg)        # rotor at 157 rad/s, body turning clockwise at 2.6 rad/s
    ctl = LandingControl()
    L_G = angular_momentum_G(cfg, st)
    a = flight_command(cfg, st, ctl, 157.0, 0.132, 0.09)
    b = flight_command(cfg, st, ctl, 157.0, 0.132, 0.09)
    assert a == b
    # no gravity: no touch-down, the slowest time constant tau_max. Spun up from rest,
    # L_G = 0: the body turned clockwise (theta < 0) and can turn only clockwise (omega_M
    # >= 0), so upright is approached the other way round, e = wrap(theta) + 2 pi
    assert math.isinf(time_to_touchdown(cfg, st, 0.09))
    assert -2.0 < st.theta < -FLIP_ANGLE and abs(L_G) < 1e-4
    want = rotor_speed_for_rate(cfg, L_G, -(wrap(st.theta) + 2 * math.pi) / ctl.tau_max)
    assert want > 157.0 and a.omega_Md == 157.0 and a.T_Md == 0.132
    # with half the rotor's momentum kept (L_G = J_M 157 rad/s / 2) both ways are open
    # (rates -1.3 to +1.3 rad/s): the nearest upright
    st_b = replace(st, q=_with(st.q, Q_W, -0.5 * cfg.motor.J_M * 157.0 / cfg.body.I))
    L_b = angular_momentum_G(cfg, st_b)
    c = flight_command(cfg, st_b, ctl, 157.0, 0.132, 0.09)
    want = rotor_speed_for_rate(cfg, L_b, -wrap(st.theta) / ctl.tau_max)
    assert 0.0 < want < 157.0 and c.omega_Md == pytest.approx(want)


def _with(q, i, v):
    q = np.array(q)
    q[i] = v
    q.flags.writeable = False
    return q


def _controlled_float(cfg, seconds):
    sim, st = _spun_up(cfg)
    ctl = LandingControl()
    thetas = []
    for _ in range(round(seconds / ctl.period)):
        st = sim.step(ctl.period, flight_command(cfg, st, ctl, 157.0, 0.132, 0.09))
        thetas.append(st.theta)
    return st, np.array(thetas)


def test_the_controller_brings_a_spinning_floating_body_upright_and_holds_it():
    cfg = _floating()
    st, th = _controlled_float(cfg, 12.0)
    assert abs(wrap(st.theta)) < 0.02
    assert abs(st.velocity[2]) < 0.02
    # the rotor holds the momentum: at rest relative to nothing, the body's L_G is 0
    assert st.omega_M == pytest.approx(0.0, abs=2.0)
    _st2, th2 = _controlled_float(cfg, 12.0)
    assert np.array_equal(th, th2)


@pytest.mark.slow
def test_a_hop_that_tips_lands_upright_with_the_controller():
    # the hopping preset's hop (14.31 N, 132 mN m) on flat ground from phase 0: the
    # planner's hop segment ends tipped (measured theta = 16.78 rad, -2.07 rad modulo a
    # turn: on its back), the controlled hop upright, and twice the same bit for bit
    from bimodal.planning.executor import _segment
    from bimodal.planning.terrain_plan import full_ramp

    cfg = planning_config(hopping_preset()).replace(**{"motor.theta_M0": 0.0})
    tb = full_ramp(cfg, 14.31, 0.132)
    sim = Simulator(cfg)
    sim.reset()
    _segment(sim, 14.31, 0.132, tb, 3.0)
    assert tipped_over(sim.state.theta)
    finals = []
    for _ in range(2):
        sim = Simulator(cfg)
        sim.reset()
        rec = controlled_hop(sim, 14.31, 0.132, tb, 3.0)
        assert rec.lifted and rec.flights >= 1
        assert abs(wrap(rec.theta_touchdown)) < 0.05
        assert not tipped_over(sim.state.theta)
        assert sim.state.omega_M == 0.0
        finals.append(sim.state.q.copy())
    assert np.array_equal(finals[0], finals[1])


def _rough(seed=0, rms=0.002):
    return planning_config(hopping_preset().replace(**{
        "terrain.kind": "rough", "terrain.rms": rms, "terrain.correlation_length": 0.01,
        "terrain.seed": seed}))


def test_the_landing_controls_parameters_are_checked_in_one_line():
    from bimodal.model.params import ConfigError

    for kw, field in (({"ground_window": -0.1}, "ground_window"),
                      ({"ground_window": math.nan}, "ground_window"),
                      ({"respin": "no"}, "respin"), ({"aim_landing": 1}, "aim_landing"),
                      ({"ground_T": 0.0}, "ground_T")):
        with pytest.raises(ConfigError, match=f"LandingControl.{field} = "):
            LandingControl(**kw)


def test_the_ground_line_over_the_body_is_smoother_than_the_tangent_on_rough_ground():
    # 2 mm RMS, 10 mm correlation length: the tangent's angle varies by tenths of a radian
    # along the ground, the line over the body's width by hundredths; on flat ground and
    # with no window both are the tangent of landing._ground
    from bimodal.model.terrain import heights
    from bimodal.planning.landing import _ground, _ground_line

    cfg = _rough()
    xs = np.linspace(0.0, 1.0, 101)
    tangent = np.array([_ground(cfg, x)[1] for x in xs])
    line = np.array([_ground_line(cfg, x, 0.15)[1] for x in xs])
    assert tangent.std() > 0.1 and line.std() < 0.03
    assert [_ground_line(cfg, x, 0.0) for x in xs[:5]] == [_ground(cfg, x) for x in xs[:5]]
    u = np.linspace(0.5 - 0.075, 0.5 + 0.075, 21)
    slope, h0 = np.polyfit(u - 0.5, heights(cfg.terrain, u), 1)
    assert _ground_line(cfg, 0.5, 0.15) == pytest.approx((h0, math.atan(slope)), abs=1e-12)
    flat = planning_config(hopping_preset())
    assert _ground_line(flat, 0.3, 0.15) == (0.0, 0.0)


def test_on_rough_ground_the_body_width_line_lands_upright_where_the_tangent_tips():
    # measured (benchmarks/landing_brake.py, 2 mm RMS seed 0, phase 0, 10 N / 132 mN m):
    # aimed at the tangent the hop tips over (theta +1.97) and draws 36 J, the rotor
    # chasing the bumps passing under the CoM; aimed at the line over 0.15 m it ends
    # upright with 6 J
    from bimodal.planning.stall import full_ramp_time

    cfg = _rough().replace(**{"motor.theta_M0": 0.0})
    tb = full_ramp_time(cfg, 10.0, 0.132)
    out = {}
    for w in (0.0, 0.15):
        sim = Simulator(cfg)
        sim.reset()
        controlled_hop(sim, 10.0, 0.132, tb, 3.0, LandingControl(ground_window=w))
        e = sim.result()["energy_drawn"].values
        out[w] = (tipped_over(sim.state.theta), float(e[-1] - e[0]))
    assert out[0.0][0] and not out[0.15][0]
    assert out[0.15][1] < 0.5 * out[0.0][1]


def test_without_respin_a_bounce_never_speeds_the_rotor_up():
    # 2 mm RMS seed 0, phase 0, 10 N / 132 mN m: with respin (the default) the bounces'
    # commands speed the rotor up again (by up to 5 rad/s between commands); without it
    # every command after the first touch-down is below the one before
    from bimodal.planning.stall import full_ramp_time

    cfg = _rough().replace(**{"motor.theta_M0": 0.0})
    tb = full_ramp_time(cfg, 10.0, 0.132)
    steps = {}
    for respin in (True, False):
        sim = Simulator(cfg)
        sim.reset()
        rec = controlled_hop(sim, 10.0, 0.132, tb, 3.0,
                             LandingControl(respin=respin, ground_window=0.15))
        assert rec.lifted and rec.flights > 1 and rec.t_stopped > rec.t_touchdown
        after = [w for t, w in rec.commands if t > rec.t_touchdown]
        assert len(after) > 5
        steps[respin] = float(np.diff(after).max())
    assert steps[True] > 1.0 and steps[False] < 0.0
