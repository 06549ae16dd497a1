"""The joystick map (control/joy.py): axes to joint velocities while the dead-man button is held."""

from __future__ import annotations

import math

import pytest

from crane_wind_sim import config
from crane_wind_sim.control.joy import JoyMap, Joystick
from crane_wind_sim.core import InputError

PAD = {**config.defaults(), 'joy.enable_button': 4, 'joy.deadzone': 0.05, 'joy.slew.axis': 0,
       'joy.slew.scale': 0.3, 'joy.winch.axis': 3, 'joy.winch.scale': -0.3}
HELD = [0, 0, 0, 0, 1]


def test_held_axes_command_their_joints_and_letting_go_stops_them_once() -> None:
    """Axis x scale while held (0 in the dead zone); 0 once on release, then nothing."""
    stick = Joystick(JoyMap.from_values(PAD))
    assert stick.commands([0.5, 0.0, 0.0, -1.0], HELD) == [('slew', 0.15), ('winch', 0.3)]
    assert stick.commands([0.04, 0.0, 0.0, 0.0], HELD) == [('slew', 0.0), ('winch', 0.0)]
    assert stick.commands([0.5, 0.0, 0.0, -1.0], [0, 0, 0, 0, 0]) == [('slew', 0.0), ('winch', 0.0)]
    assert stick.commands([0.5, 0.0, 0.0, -1.0], [0, 0, 0, 0, 0]) == []


def test_without_a_dead_man_the_axes_always_act() -> None:
    """enable_button -1: every message commands."""
    stick = Joystick(JoyMap.from_values({**PAD, 'joy.enable_button': -1}))
    assert stick.commands([1.0, 0.0, 0.0, 0.0], []) == [('slew', 0.3), ('winch', -0.0)]


def test_the_default_map_moves_nothing() -> None:
    """No axis is mapped unless the parameters say so."""
    stick = Joystick(JoyMap.from_values(config.defaults()))
    assert not stick.map.mapped
    assert stick.commands([1.0] * 8, [1] * 12) == []


@pytest.mark.parametrize(('axes', 'buttons', 'match'), [
    ([0.5], HELD, 'joy has 1 axes but joy.winch.axis is 3'),
    ([0.5, 0.0, 0.0, 0.0], [1], 'joy has 1 buttons but joy.enable_button is 4'),
    ([math.nan, 0.0, 0.0, 0.0], HELD, r'joy axis 0 \(slew\) is nan'),
])
def test_a_message_that_lacks_a_mapped_part_names_the_parameter(axes, buttons, match: str) -> None:
    """Too few axes or buttons for the map, or a NaN axis: refused, naming what was wrong."""
    with pytest.raises(InputError, match=match):
        Joystick(JoyMap.from_values(PAD)).commands(axes, buttons)
