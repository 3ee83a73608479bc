"""The six-stage control law in time: commands, kinematics and energy agree with the plan."""

import itertools

import numpy as np
import pytest

from uav_energy.model.hover import hover_rotor_speed_rad_s
from uav_energy.model.motion import plan_leg
from uav_energy.model.motor import coefficients, steady_power_w
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.model.trajectory import LegTimeline
from uav_energy.paper.experiment import PAPER_EXPERIMENT

AF = PHANTOM2_E300.airframe
C = coefficients(PHANTOM2_E300.motor)
FE = np.array(PAPER_EXPERIMENT.external_force_n)
V_H = float(hover_rotor_speed_rad_s(AF, FE))


@pytest.fixture(scope="module")
def timeline():
    plan = plan_leg(AF, C, PAPER_EXPERIMENT.initial_m, PAPER_EXPERIMENT.destination_m, FE)
    return LegTimeline(plan, V_H)


def test_integrating_the_commanded_rotor_power_gives_e_trav(timeline):
    edges = timeline.switch_times
    energy = 0.0
    for a, b in itertools.pairwise(edges):
        cmd = np.array(timeline.rotor_command(0.5 * (a + b)))
        energy += (b - a) * float(np.sum(steady_power_w(C, cmd)))
    assert energy == pytest.approx(float(timeline.plan.travel_energy_j), rel=1e-12)


def test_attitude_intervals_follow_eqs_sub1_to_sub4(timeline):
    v = timeline.v
    h = v / np.sqrt(2)
    st = timeline.switch_times
    expected = [(h, 0, h, v), (h, v, h, 0), (0, h, v, h), (v, h, 0, h)]
    for first in (0, 5, 10):
        for k in range(4):
            t = 0.5 * (st[first + k] + st[first + k + 1])
            np.testing.assert_allclose(timeline.rotor_command(t), expected[k], rtol=1e-15)
    for j in (4, 9):
        np.testing.assert_allclose(timeline.rotor_command(0.5 * (st[j] + st[j + 1])), [v] * 4)
    np.testing.assert_allclose(timeline.rotor_command(st[-1] + 1.0), [V_H] * 4)


def test_position_reaches_the_destination_continuously(timeline):
    ts = np.linspace(0, timeline.duration_s, 4001)
    pos = np.array([timeline.state(t).position_m for t in ts])
    np.testing.assert_allclose(pos[0], PAPER_EXPERIMENT.initial_m, atol=1e-12)
    np.testing.assert_allclose(pos[-1], PAPER_EXPERIMENT.destination_m, atol=1e-9)
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert steps.max() < 25.0 * (ts[1] - ts[0]) * 1.01  # never faster than the peak speed


def test_attitude_arrives_at_the_planned_attitudes(timeline):
    st = timeline.switch_times
    p = timeline.plan
    for t, att in [(st[4], p.accelerating), (st[9], p.braking), (st[14], p.hover_end)]:
        s = timeline.state(t - 1e-12)
        assert s.pitch_rad == pytest.approx(float(att.pitch_rad), abs=1e-6)
        assert s.roll_rad == pytest.approx(float(att.roll_rad), abs=1e-6)


def test_speed_peaks_between_stages_2_and_4(timeline):
    st = timeline.switch_times
    v2 = np.linalg.norm(timeline.state(st[5]).velocity_m_s)
    v4 = np.linalg.norm(timeline.state(st[9] + 1e-12).velocity_m_s)
    assert v2 == pytest.approx(float(timeline.plan.peak_speed_m_s), rel=1e-9)
    assert v4 == pytest.approx(v2, rel=1e-9)
