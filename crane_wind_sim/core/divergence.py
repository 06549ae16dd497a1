"""The divergence guard: a state the parameters cannot produce is numerical blow-up, not physics.

After every tick the simulation checks that the load's state is finite and that its kinetic
energy (translation and rotation) stays below a bound derived from the parameters alone:

    G   = g + a_wind + a_tip
    L   = chi_max + |h_B|                (elastic rope: times 1 + 2 m G / EA, its largest stretch)
    v_b = SPEED_MARGIN * 2 sqrt(G L) + v_winch + v_tip
    E_b = 1/2 m v_b^2

2 sqrt(G L) is the speed of a pendulum of length L falling from straight above its pivot in a
uniform field G: the fastest a load on a rope can swing. G is gravity plus the largest
acceleration the wind can give the load (the drag of the strongest wind the inputs accept, on
the sum of the box's face areas, raised by the power-law profile to the top of the crane's reach)
plus the largest boom-tip acceleration the joint limits allow; L is the longest rope with the
hook offset. SPEED_MARGIN leaves room for what the pendulum bound leaves out (energy passed into
the box's rotation, gusts and the crane pumping the swing); v_winch and v_tip are the largest
hoisting and tip speeds. No run within the parameters comes near E_b: slewing and hoisting
under the 150 m/s absurd-wind limit itself, the paper's crane reaches 0.2 % of it and the wind
tunnel's box 3.5 % (test_divergence.py). A blow-up of the integrator passes it within a tick or
two of leaving the physically possible, long before its numbers overflow. The guard catches
blow-ups, not inaccuracy: a wrong trajectory that stays within E_b goes through.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DivergenceError
from .params import SimParams

SPEED_MARGIN = 2.0
"""Factor on the pendulum's largest speed before a state is taken to have diverged."""


def _tip_bounds(params: SimParams) -> tuple[float, float]:
    """Return bounds on the boom tip's speed (m/s) and acceleration (m/s^2) from the joint limits.

    Each term of crane.boom_tip's exact derivatives taken at its largest, horizontal and
    vertical parts added.
    """
    crane = params.crane
    slew, tele, luff, _ = crane.limits
    l_max = max(abs(tele.min), abs(tele.max))
    rho = crane.pivot_radius + l_max
    va, aa = slew.max_velocity, slew.max_acceleration
    vl, al = tele.max_velocity, tele.max_acceleration
    vb, ab = luff.max_velocity, luff.max_acceleration
    drho = vl + l_max * vb
    ddrho = al + 2.0 * vl * vb + l_max * vb * vb + l_max * ab
    speed = drho + rho * va + vl + l_max * vb
    acc = ddrho + 2.0 * drho * va + rho * va * va + rho * aa + ddrho
    return speed, acc


def kinetic_energy_bound(params: SimParams, *, max_wind: float, min_tip_height: float) -> float:
    """Return the kinetic energy the load cannot reach within these parameters, J (see the module doc).

    Args:
        params: The parameters.
        max_wind: The strongest wind the inputs accept, m/s.
        min_tip_height: The lowest height a boom-tip anemometer is taken to be at, m.

    Returns:
        E_b, J (inf if the parameters bound nothing, e.g. an unbounded joint speed).
    """
    load, aero, crane = params.load, params.aero, params.crane
    a, b, c = load.size
    tele, winch = crane.limits[1], crane.limits[3]
    hook = math.sqrt(sum(h * h for h in load.hook_offset or ()))
    length = winch.max + hook
    wind = max_wind
    if aero.profile == 'power_law':
        top = crane.pivot_height + max(abs(tele.min), abs(tele.max)) + length
        low = min_tip_height if aero.anemometer_mount == 'boom_tip' else aero.anemometer_height
        wind *= max(1.0, top / low) ** aero.profile_exponent
    area = a * b + b * c + a * c
    a_wind = 0.5 * aero.air_density * load.drag_coefficient * area * wind * wind / load.mass
    tip_speed, tip_acc = _tip_bounds(params)
    field = params.gravity + a_wind + tip_acc
    if params.rope.model == 'elastic':
        length *= 1.0 + 2.0 * load.mass * field / params.rope.stiffness
    speed = SPEED_MARGIN * 2.0 * math.sqrt(field * length) + winch.max_velocity + tip_speed
    bound = 0.5 * load.mass * speed * speed
    return bound if math.isfinite(bound) else math.inf


def kinetic_energy(y: np.ndarray, mass: float, inertia: tuple[float, float, float]) -> float:
    """Return the load's kinetic energy at state y (see load.py's layout), J."""
    v = y.tolist()
    jx, jy, jz = inertia
    return 0.5 * (
        mass * (v[3] * v[3] + v[4] * v[4] + v[5] * v[5])
        + jx * v[10] * v[10] + jy * v[11] * v[11] + jz * v[12] * v[12]
    )


def check_state(y: np.ndarray, mass: float, inertia: tuple[float, float, float], bound: float, time_s: float) -> None:
    """Refuse the state at the end of a tick if it is not finite or its kinetic energy passes the bound.

    Args:
        y: The state (13).
        mass: Load mass, kg.
        inertia: Principal moments, kg m^2.
        bound: kinetic_energy_bound() of the parameters, J.
        time_s: Sim time the state is at, s.

    Raises:
        DivergenceError: Naming the cause, the time and the figures.
    """
    if not np.all(np.isfinite(y)):
        msg = f'non-finite state at t = {time_s:.9g} s'
        raise DivergenceError(msg)
    energy = kinetic_energy(y, mass, inertia)
    if energy > bound:
        v = y.tolist()
        speed = math.sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5])
        spin = math.sqrt(v[10] * v[10] + v[11] * v[11] + v[12] * v[12])
        msg = (
            f'energy blow-up at t = {time_s:.9g} s: kinetic energy {energy:.3g} J above the bound '
            f'{bound:.3g} J of the parameters (load speed {speed:.3g} m/s, spin {spin:.3g} rad/s)'
        )
        raise DivergenceError(msg)
