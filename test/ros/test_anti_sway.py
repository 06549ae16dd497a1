"""Tests of the anti-sway slew controller: its parts, the node in lockstep, and the 90 degree slew in gusts."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from crane_wind_sim.bag.shipped import CRANE_GUSTS_BAG
from crane_wind_sim.control import InputShaper, swing_frequency, zvd_impulses
from crane_wind_sim.core import InputError, ParameterError
from crane_wind_sim.resources import share_path
from crane_wind_sim.ros.anti_sway import (
    PAPER_GYRATION_SQ,
    PAPER_HOOK_TO_COM,
    AntiSwayNode,
    ControllerParams,
    ShapedCommand,
    SlewController,
    operator_command,
    tangential_offset,
)
from crane_wind_sim.ros.cycle_publisher import command_schedule, slew_move
from crane_wind_sim.stamps import NS_PER_S as S
from crane_wind_sim.testing import CraneSim, joint_command

CONTROLLER = [sys.executable, '-m', 'crane_wind_sim.ros.anti_sway']
OBSERVED_S = 15.0
"""How long the residual swing is watched once the slew has stopped, s."""


def test_shaped_command_is_the_input_shaper_when_not_retuned() -> None:
    """ShapedCommand gives control.InputShaper's output on the same command stream."""
    rng = np.random.default_rng(5)
    impulses = zvd_impulses(1.7)
    ours, reference = ShapedCommand(impulses), InputShaper(impulses)
    for k in range(400):
        u = float(rng.choice([0.0, 0.2, -0.1]))
        assert ours.update(k * 0.05, u) == pytest.approx(reference.update(k * 0.05, u), abs=1e-15)


def test_a_retune_to_a_longer_period_keeps_the_past_commands() -> None:
    """A steady command stays steady through a re-tune to a lower frequency (a longer rope)."""
    shaper = ShapedCommand(zvd_impulses(2.0))
    for k in range(100):
        shaper.update(k * 0.05, 0.2)
    shaper.retune(zvd_impulses(0.5))  # a period of 12.6 s, longer than the 5 s of commands so far
    assert shaper.duration == pytest.approx(2 * math.pi / 0.5)
    assert shaper.update(16.0, 0.2) == pytest.approx(0.2)  # needs the command at 16 - 12.6 = 3.4 s


def test_the_controller_retunes_when_the_rope_length_moves() -> None:
    """Tuned to the rope's swing frequency; re-tuned past retune_tolerance, not within it."""
    c = SlewController(ControllerParams())
    assert c.tune(3.0)
    assert c.omega == pytest.approx(swing_frequency(3.0, PAPER_HOOK_TO_COM, PAPER_GYRATION_SQ))
    assert not c.tune(3.03)
    assert c.tune(3.5)
    assert c.retunes == 1
    assert c.shaper is not None
    assert c.shaper.duration == pytest.approx(2 * math.pi / c.omega)


def test_feedback_adds_the_high_passed_tangential_swing() -> None:
    """With swing_gain, a tangential offset adds gain * offset / R; a steady one fades."""
    c = SlewController(ControllerParams(shaper='none', swing_gain=2.0, swing_highpass_s=1.0))
    c.tune(3.0)
    assert c.command(0, 0.0, (0.0, 8.0)) == 0.0
    assert c.command(50_000_000, 0.0, (0.4, 8.0)) == pytest.approx(2.0 * 0.4 * 0.95 / 8.0)
    late = [c.command(50_000_000 * k, 0.0, (0.4, 8.0)) for k in range(2, 400)]
    assert abs(late[-1]) < 1e-6


def test_geometry_and_operator_commands() -> None:
    """Tangential is the tip's direction of travel; bad operator commands are refused with a reason."""
    offset, radius = tangential_offset((-0.3, 8.0, 1.0), (0.0, 8.0, 5.0))
    assert (offset, radius) == (pytest.approx(0.3), pytest.approx(8.0))
    ok = operator_command(joint_command({'slew': 0.2, 'winch': 0.1}), 7)
    assert ok.slew == 0.2 and ok.others[0][0] == 'winch' and ok.received_ns == 7
    with pytest.raises(InputError, match='shapes slew velocities only'):
        operator_command(joint_command(position={'slew': 1.0}), 0)
    with pytest.raises(InputError, match='expected distinct joints'):
        operator_command(joint_command({'boom': 0.1}), 0)
    with pytest.raises(ParameterError, match="shaper must be one of zvd, zv, none, got 'zvdd'"):
        ControllerParams(shaper='zvdd').checked()


def test_the_node_shapes_the_slew_and_passes_the_rest(crane_sim_factory) -> None:
    """In lockstep: the slew step comes out as ZVD's staircase; the winch passes; a longer rope re-tunes."""
    sim: CraneSim = crane_sim_factory(steps_per_call=5)
    node = AntiSwayNode(context=sim.context)
    sim.add_node(node)
    answers = sim.sync_with('joint_commands')
    sim.wait_for_controllers()
    omega = swing_frequency(3.0, PAPER_HOOK_TO_COM, PAPER_GYRATION_SQ)
    half = math.pi / omega
    for _ in range(int(2.5 * half / 0.05)):
        sim.command({'slew': 0.2}, topic='operator/joint_commands')
        sim.step()
    slew = {round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 2): m.velocity[0] for m in answers.messages}
    # The operator's step from the first answer (t = 0.05 s) on, sampled at 20 Hz: 1/4, 3/4, 1.
    assert slew[0.05] == pytest.approx(0.05)
    second = round(0.05 + math.ceil(half / 0.05) * 0.05, 2)
    assert slew[round(second - 0.05, 2)] == pytest.approx(0.05)
    assert slew[second] == pytest.approx(0.15)
    assert max(slew.values()) == pytest.approx(0.2)
    assert node.controller.retunes == 0
    for _ in range(40):  # 2 s of paying out at 0.15 m/s: the rope gets 10 % longer
        sim.command({'slew': 0.2, 'winch': 0.15}, topic='operator/joint_commands')
        sim.step()
    last = answers.latest
    assert list(last.name) == ['slew', 'winch']
    assert list(last.velocity) == [pytest.approx(0.2), 0.15]
    assert np.isnan(last.position).all()
    assert node.controller.retunes >= 3


def _residual_swing(sim: CraneSim, *, shaper: str) -> tuple[float, float]:
    """Slew 90 deg through the controller under the shipped gusts; return (residual swing m, stop s).

    Closes the simulator and the controller: the next run shares the test's domain.
    """
    sim.feed_bag(share_path('bags', CRANE_GUSTS_BAG), start_s=510.0, duration_s=40.0)
    move = slew_move(math.pi / 2, 0.2, start=1.0)
    sim.feed(command_schedule([move], topic='operator/joint_commands'))
    sim.launch([*CONTROLLER, '--ros-args', '-p', f'shaper:={shaper}'], name=f'anti_sway_{shaper}')
    sim.sync_with('joint_commands')
    sim.wait_for_controllers()
    stopped = sim.run_until(lambda: sim.time > move.end and sim.joints()['slew'][1] == 0.0, max_s=30.0)
    sim.run_for(OBSERVED_S)
    _, offsets = sim.swing_history(since_ns=round(stopped * S))
    assert sim.joints()['slew'][0] == pytest.approx(math.pi, abs=0.02)
    sim.close()
    return float(np.max(np.hypot(*(offsets - offsets.mean(axis=0)).T))), stopped


@pytest.mark.slow
def test_anti_sway_leaves_a_fifth_of_the_swing_of_a_90_degree_slew_in_gusts(crane_sim_factory) -> None:
    """Over DDS, in lockstep: the controller's residual swing is at most 20 % of the unshaped one.

    Both runs: the paper's crane in-process, the controller a process (shaper none: the operator's
    slew passes unchanged), a 90 degree slew at 0.2 rad/s under the crane-scale gusts of the shipped
    anemometer bag (to 18 m/s). The residual swing is the largest horizontal distance of the load's
    centre of mass from its mean offset from the boom tip, over 15 s from the moment the slew stops.
    """
    plain, plain_stop = _residual_swing(crane_sim_factory(steps_per_call=5), shaper='none')
    shaped, shaped_stop = _residual_swing(crane_sim_factory(steps_per_call=5), shaper='zvd')
    print(f'residual swing: unshaped {plain:.4f} m (stopped at {plain_stop:.2f} s), ZVD {shaped:.4f} m '
          f'(stopped at {shaped_stop:.2f} s), ratio {shaped / plain:.3f}')
    assert plain > 0.5
    assert shaped <= 0.2 * plain
    assert shaped_stop > plain_stop  # ZVD ends a move one swing period later


def test_bad_parameters_exit_2_on_one_line() -> None:
    """A bad shaper or a parameter of the wrong type ends the executable with exit 2."""
    bad = subprocess.run([*CONTROLLER, '--ros-args', '-p', 'shaper:=zvdd'], capture_output=True, text=True,
                         timeout=60, check=False)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1] == "anti_sway: error: shaper must be one of zvd, zv, none, got 'zvdd'"
    wrong = subprocess.run([*CONTROLLER, '--ros-args', '-p', 'swing_gain:=1'], capture_output=True, text=True,
                           timeout=60, check=False)
    assert wrong.returncode == 2, wrong.stderr
