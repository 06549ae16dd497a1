"""An operator's joystick: sensor_msgs/Joy axes to joint velocities, held by a dead-man button.

The map is the node's parameters, as teleop_twist_joy's are (a parameter file is YAML:
msg_config/joy.yaml is one for a common gamepad):

    joy.enable_button      the dead-man button's index (-1: none, the axes always act)
    joy.deadzone           |axis| under this counts as 0
    joy.<joint>.axis       the axis that moves the joint (-1: none)
    joy.<joint>.scale      its velocity at full deflection (rad/s or m/s; negative reverses it)

While the button is held, each mapped joint is commanded axis x scale (0 inside the dead zone).
When it is let go, the mapped joints are commanded 0 once, and the joystick commands nothing more
until it is held again (so that other command sources are not overridden by an idle joystick).
A joystick that falls silent while held stops the joints by the node's dead-man
(commands.timeout). No ROS here: the node hands the message's axes and buttons over.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..core import JOINT_NAMES
from ..errors import InputError


@dataclass(frozen=True)
class JoyMap:
    """Which axis moves which joint, how fast, and the dead-man button."""

    axes: tuple[int, ...]
    """Per joint (JOINT_NAMES order) its axis index, -1 for none."""
    scales: tuple[float, ...]
    enable_button: int
    deadzone: float

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> JoyMap:
        """Return the map of flat parameter values."""
        return cls(tuple(int(values[f'joy.{n}.axis']) for n in JOINT_NAMES),
                   tuple(float(values[f'joy.{n}.scale']) for n in JOINT_NAMES),
                   int(values['joy.enable_button']), float(values['joy.deadzone']))

    @property
    def mapped(self) -> bool:
        """Tell whether any joint has an axis."""
        return any(a >= 0 for a in self.axes)


@dataclass
class Joystick:
    """The map and whether the dead-man was held at the last message."""

    map: JoyMap
    enabled: bool = False

    def commands(self, axes: Sequence[float], buttons: Sequence[int]) -> list[tuple[str, float]]:
        """Return the velocity commands of a Joy message's axes and buttons: (joint, velocity).

        Raises:
            InputError: The message lacks a mapped axis or the button (naming the parameter), or
                an axis is not finite.
        """
        m = self.map
        for name, axis in zip(JOINT_NAMES, m.axes):
            if axis >= len(axes):
                text = f'joy has {len(axes)} axes but joy.{name}.axis is {axis}'
                raise InputError(text)
        if m.enable_button >= len(buttons):
            text = f'joy has {len(buttons)} buttons but joy.enable_button is {m.enable_button}'
            raise InputError(text)
        held = m.enable_button < 0 or bool(buttons[m.enable_button])
        if not held:
            was, self.enabled = self.enabled, False
            return [(n, 0.0) for n, a in zip(JOINT_NAMES, m.axes) if a >= 0] if was else []
        self.enabled = True
        out = []
        for name, axis, scale in zip(JOINT_NAMES, m.axes, m.scales):
            if axis < 0:
                continue
            value = float(axes[axis])
            if not math.isfinite(value):
                text = f'joy axis {axis} ({name}) is {value!r}'
                raise InputError(text)
            out.append((name, 0.0 if abs(value) < m.deadzone else value * scale))
        return out
