"""Proportional 3-way spool valve: port area (paper eqs. (21)-(23)) and spool dynamics.

One valve per chamber (docs/model.md#modelling-choices). Spool position x_s > 0 uncovers the
supply -> chamber metering edge, x_s < 0 the chamber -> exhaust edge; the land half-width
p_w >= R_h gives an overlap dead band |x_s| <= p_w - R_h.
"""

from __future__ import annotations

import math

from ..jit import njit


@njit
def port_area(xs: float, r_h: float, p_w: float, n_ports: float) -> float:
    """Uncovered area [m^2] of ``n_ports`` circular ports of radius r_h [m] at opening xs [m].

    Only the edge that |xs| uncovers: the circle segment beyond a chord at distance
    e = p_w - |xs| from the port centre, A = R^2 acos(e/R) - e sqrt(R^2 - e^2)
    (equal to the paper's arctan form); 0 inside the overlap, n pi R^2 when fully open.
    """
    e = p_w - abs(xs)
    if e >= r_h:
        return 0.0
    if e <= -r_h:
        return n_ports * math.pi * r_h * r_h
    return n_ports * (r_h * r_h * math.acos(e / r_h) - e * math.sqrt(r_h * r_h - e * e))


@njit
def spool_acceleration(
    xs: float, vs: float, current_a: float, m_s: float, c_s: float, k_s: float, k_sol: float, x_off: float
) -> float:
    """x_s'' [m/s^2] from M_s x_s'' + c_s x_s' + 2 k_s (x_s - x_off) = K_sol i_c.

    x_off [m]: the springs' equilibrium at zero current (a zero-current spool offset; 0 = centred).
    """
    return (k_sol * current_a - c_s * vs - 2.0 * k_s * (xs - x_off)) / m_s
