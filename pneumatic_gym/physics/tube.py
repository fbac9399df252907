"""A tube that holds air: a transmission line between valve and chamber (``tube_model = 1``).

The paper's pipe (:mod:`physics.pipe`) delays and attenuates the valve flow but stores no air.
This alternative is the lossless acoustic line with its friction lumped at its two ends
(the transmission-line element of Krus et al. 1990, as in the Hopsan simulator). Along the
line the pressure p and the mass flow m (positive towards the chamber) travel as two waves,
with Z = c / A [Pa s/kg] the line's characteristic impedance and tau = L_t / c its transit time:

    W+ = p + Z m   leaves the valve end and arrives at the chamber end tau later,
    W- = p - Z m   leaves the chamber end and arrives at the valve end tau later.

At each end a resistance R/2 (half the Darcy resistance of the whole tube, R = R_t L_t / (rho A),
R_t of :func:`physics.pipe.resistance_k`: Hagen-Poiseuille in laminar flow) sits between the line
and the valve or chamber. So the steady pressure drop is R m, the line holds the air of its
volume (pressure waves carry mass A/c^2 per pascal and metre), a disturbance needs exactly
tau to cross, and the element is passive: the line conserves the wave energy, the end
resistances only dissipate. The gas in the tube is at the supply temperature (the walls of a
thin tube keep it there; the waves travel at c = sqrt(gamma R T_sup)).

The waves live in the integrator's ring buffer (``layout.H_WF*``, ``H_WB*``): each step writes
the waves its ends emit, each stage reads the ones that arrive (interpolated in time). A
transit time shorter than one integration step is held for one step.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit
from .pipe import resistance_k


@njit
def line_constants(length: float, diameter: float, gamma: float, gas_r: float, t_gas: float) -> tuple:
    """(Z = c / A [Pa s/kg], tau = L_t / c [s]) of a tube of length [m] and diameter [m] holding
    gas at t_gas [K]."""
    c = math.sqrt(gamma * gas_r * t_gas)
    return c / (0.25 * math.pi * diameter * diameter), length / c


@njit
def half_resistance_k(
    m_dot: float, p: float, t_gas: float, length: float, diameter: float, area: float, r_lam: float,
    rough: float, f_hi: float, mu: float, gas_r: float,
) -> float:  # fmt: skip
    """R/2 [Pa s/kg]: half of the tube's flow resistance dp = R m_dot at mass flow m_dot [kg/s]
    and local pressure p [Pa] (density p / (R T_gas)); area, r_lam, rough, f_hi are the
    :func:`physics.pipe.pipe_constants`. Laminar: R = 128 mu L_t / (pi D^4 rho) (Hagen-Poiseuille)."""
    r_t = resistance_k(m_dot, diameter, area, r_lam, rough, f_hi, mu)
    return 0.5 * r_t * length * gas_r * t_gas / (p * area)


@njit
def chamber_end(
    w_in: float, p_ch: float, z: float, t_gas: float, length: float, diameter: float, area: float,
    r_lam: float, rough: float, f_hi: float, mu: float, gas_r: float,
) -> tuple:  # fmt: skip
    """(m_dot into the chamber [kg/s], d m_dot / d p_ch [kg/(s Pa)], emitted W- [Pa]) at the chamber
    end, where the wave w_in = W+ [Pa] arrives and the chamber is at p_ch [Pa].

    Solves m (Z + R/2(m)) = w_in - p_ch; R/2 grows with |m| in turbulent flow, so the left side
    is increasing in m and the root unique. Newton with slope Z + 2 R/2 (exact for a resistance
    linear in |m|, an overestimate for laminar flow: the iterates cannot overshoot).
    """
    dw = w_in - p_ch
    p_mid = max(0.5 * (w_in + p_ch), 1.0)
    r = half_resistance_k(0.0, p_mid, t_gas, length, diameter, area, r_lam, rough, f_hi, mu, gas_r)
    m = dw / (z + r)
    for _ in range(8):
        r = half_resistance_k(m, p_mid, t_gas, length, diameter, area, r_lam, rough, f_hi, mu, gas_r)
        g = m * (z + r) - dw
        step = g / (z + 2.0 * r)
        m -= step
        if abs(step) <= 1e-12 * (abs(m) + 1e-12):
            break
    r = half_resistance_k(m, p_mid, t_gas, length, diameter, area, r_lam, rough, f_hi, mu, gas_r)
    return m, -1.0 / (z + r), w_in - 2.0 * z * m


def air_mass_kg(waves_f: np.ndarray, waves_b: np.ndarray, h_s: float, tau_s: float, area_m2: float, c_m_per_s: float):
    """The line's air [kg] in the acoustic measure (A / c^2) times the integral of
    p = (W+ + W-)/2 over its length: its changes are the air the line gains (a pressure wave
    carries A / c^2 kg per pascal and metre); at rest it is A L p / c^2, 1/gamma of the
    isothermal content p A L / (R T). A wave emitted s seconds ago sits c s from its end, so
    the integral is c/2 times the time integral of the emitted waves over the last tau.

    waves_f, waves_b: the emitted W+ and W- [Pa], newest first, one per step h_s [s] (at least
    tau / h_s + 2 samples). Trapezoidal in time, the last interval cut at tau.
    """
    n = tau_s / h_s
    k = int(math.floor(n))
    w = np.asarray(waves_f[: k + 2], dtype=float) + np.asarray(waves_b[: k + 2], dtype=float)
    integral = h_s * (0.5 * w[0] + w[1:k].sum() + 0.5 * w[k]) if k >= 1 else 0.0
    frac = n - k
    w_tau = (1.0 - frac) * w[k] + frac * w[k + 1]
    integral += 0.5 * frac * h_s * (w[k] + w_tau)
    return area_m2 / (c_m_per_s * c_m_per_s) * 0.5 * c_m_per_s * integral
