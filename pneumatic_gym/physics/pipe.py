"""Resistive pipe between valve and chamber (Richer & Hurmuzlu 2000; seed eq. mass_flow1).

The chamber receives the valve flow delayed by L_t/c and attenuated by
exp(-R_t R T L_t / (2 p c)). Erratum (MODEL_NOTES): laminar f = 64/Re (R_t = 32 mu / D^2)
below Re = 2300, Haaland above 4000; in between f is blended linearly so the attenuation
is continuous in the flow (our choice; R&H switch abruptly, a 2 % jump here).
"""
from __future__ import annotations

import math

from .._jit import njit

RE_LAMINAR = 2300.0
RE_TURBULENT = 4000.0


@njit
def haaland(re: float, diameter: float, roughness: float) -> float:
    """Darcy friction factor of the Haaland equation (turbulent flow)."""
    s = -1.8 * math.log10(6.9 / re + (roughness / (3.7 * diameter)) ** 1.11)
    return 1.0 / (s * s)


@njit
def resistance(m_dot: float, diameter: float, roughness: float, mu: float) -> float:
    """Pipe resistance R_t [Pa s/m^2] defined by dp = R_t |u| L_t, for mass flow m_dot [kg/s]."""
    area = 0.25 * math.pi * diameter * diameter
    re = abs(m_dot) * diameter / (area * mu)
    r_lam = 32.0 * mu / (diameter * diameter)
    if re <= RE_LAMINAR:
        return r_lam
    if re >= RE_TURBULENT:
        f = haaland(re, diameter, roughness)
    else:
        f_lo = 64.0 / RE_LAMINAR
        f_hi = haaland(RE_TURBULENT, diameter, roughness)
        f = f_lo + (f_hi - f_lo) * (re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR)
    return f * abs(m_dot) / (2.0 * diameter * area)


@njit
def attenuation(m_dot: float, p: float, t: float, length: float, diameter: float,
                roughness: float, mu: float, gas_r: float, gamma: float) -> float:
    """exp(-R_t R T L_t / (2 p c)), c = sqrt(gamma R T); 1 for a zero-length pipe."""
    if length <= 0.0:
        return 1.0
    c = math.sqrt(gamma * gas_r * t)
    r_t = resistance(m_dot, diameter, roughness, mu)
    return math.exp(-r_t * gas_r * t * length / (2.0 * p * c))


@njit
def delay(length: float, gas_r: float, gamma: float, t_ref: float) -> float:
    """Transport delay L_t / c [s] with the speed of sound at t_ref [K]."""
    return length / math.sqrt(gamma * gas_r * t_ref)


@njit
def pipe_constants(diameter: float, roughness: float, mu: float) -> tuple:
    """State-independent factors of :func:`resistance`, computed once per integrator call:
    (area [m^2], laminar R_t [Pa s/m^2], Haaland roughness term [-], f at RE_TURBULENT [-])."""
    area = 0.25 * math.pi * diameter * diameter
    return (area, 32.0 * mu / (diameter * diameter), (roughness / (3.7 * diameter)) ** 1.11,
            haaland(RE_TURBULENT, diameter, roughness))


@njit
def attenuation_k(m_dot: float, p: float, t: float, c: float, length: float, diameter: float,
                  area: float, r_lam: float, rough: float, f_hi: float, mu: float,
                  gas_r: float) -> float:
    """:func:`attenuation` for length > 0 with the speed of sound c [m/s] and the
    :func:`pipe_constants` (area, r_lam, rough, f_hi) given; same expressions, same bits."""
    re = abs(m_dot) * diameter / (area * mu)
    if re <= RE_LAMINAR:
        r_t = r_lam
    else:
        if re >= RE_TURBULENT:
            s = -1.8 * math.log10(6.9 / re + rough)
            f = 1.0 / (s * s)
        else:
            f_lo = 64.0 / RE_LAMINAR
            f = f_lo + (f_hi - f_lo) * (re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR)
        r_t = f * abs(m_dot) / (2.0 * diameter * area)
    return math.exp(-r_t * gas_r * t * length / (2.0 * p * c))
