"""Resistive pipe between valve and chamber (Richer & Hurmuzlu 2000; paper eq. (13)).

The chamber receives the valve flow delayed by L_t/c and attenuated by
exp(-R_t R T L_t / (2 p c)). Correction (docs/model.md#pipes): laminar f = 64/Re
(R_t = 32 mu / D^2) below Re = 2300, Haaland above 4000; in between f is blended linearly
so the attenuation is continuous in the flow (our choice; R&H switch abruptly, a 2 % jump).

The model runs the ``*_k`` forms, which take the state-independent :func:`pipe_constants`
computed once per integrator call; the plain forms compute those constants and call the
``*_k`` forms, so a test of either tests the code that runs.
"""

from __future__ import annotations

import math

from ..jit import njit

RE_LAMINAR = 2300.0
RE_TURBULENT = 4000.0


@njit
def haaland_k(re: float, rough: float) -> float:
    """Darcy friction factor of the Haaland equation at Reynolds number ``re`` [-], with the
    roughness term ``rough`` = (e_r / (3.7 D))^1.11 [-] given."""
    s = -1.8 * math.log10(6.9 / re + rough)
    return 1.0 / (s * s)


@njit
def pipe_constants(diameter: float, roughness: float, mu: float) -> tuple:
    """State-independent factors of the pipe resistance, computed once per integrator call:
    (area [m^2], laminar R_t [Pa s/m^2], Haaland roughness term [-], f at RE_TURBULENT [-])."""
    area = 0.25 * math.pi * diameter * diameter
    rough = (roughness / (3.7 * diameter)) ** 1.11
    return (area, 32.0 * mu / (diameter * diameter), rough, haaland_k(RE_TURBULENT, rough))


@njit
def resistance_k(
    m_dot: float, diameter: float, area: float, r_lam: float, rough: float, f_hi: float, mu: float
) -> float:
    """Pipe resistance R_t [Pa s/m^2], dp = R_t |u| L_t, for mass flow m_dot [kg/s], given
    the :func:`pipe_constants` (area, r_lam, rough, f_hi) of the tube."""
    re = abs(m_dot) * diameter / (area * mu)
    if re <= RE_LAMINAR:
        return r_lam
    if re >= RE_TURBULENT:
        f = haaland_k(re, rough)
    else:
        f_lo = 64.0 / RE_LAMINAR
        f = f_lo + (f_hi - f_lo) * (re - RE_LAMINAR) / (RE_TURBULENT - RE_LAMINAR)
    return f * abs(m_dot) / (2.0 * diameter * area)


@njit
def attenuation_k(
    m_dot: float,
    p: float,
    t: float,
    c: float,
    length: float,
    diameter: float,
    area: float,
    r_lam: float,
    rough: float,
    f_hi: float,
    mu: float,
    gas_r: float,
) -> float:
    """exp(-R_t R T L_t / (2 p c)) for length > 0 [m], chamber pressure p [Pa] and temperature
    t [K], speed of sound c [m/s], and the :func:`pipe_constants` of the tube (what the model runs)."""
    r_t = resistance_k(m_dot, diameter, area, r_lam, rough, f_hi, mu)
    return math.exp(-r_t * gas_r * t * length / (2.0 * p * c))


@njit
def haaland(re: float, diameter: float, roughness: float) -> float:
    """Darcy friction factor of the Haaland equation (turbulent flow); diameter, roughness [m]."""
    return haaland_k(re, (roughness / (3.7 * diameter)) ** 1.11)


@njit
def resistance(m_dot: float, diameter: float, roughness: float, mu: float) -> float:
    """:func:`resistance_k` with the constants computed from diameter, roughness [m], mu [Pa s]."""
    area, r_lam, rough, f_hi = pipe_constants(diameter, roughness, mu)
    return resistance_k(m_dot, diameter, area, r_lam, rough, f_hi, mu)


@njit
def attenuation(
    m_dot: float,
    p: float,
    t: float,
    length: float,
    diameter: float,
    roughness: float,
    mu: float,
    gas_r: float,
    gamma: float,
) -> float:
    """:func:`attenuation_k` with c = sqrt(gamma R T) and the constants computed; 1 for a
    zero-length pipe."""
    if length <= 0.0:
        return 1.0
    area, r_lam, rough, f_hi = pipe_constants(diameter, roughness, mu)
    return attenuation_k(
        m_dot, p, t, math.sqrt(gamma * gas_r * t), length, diameter, area, r_lam, rough, f_hi, mu, gas_r
    )


@njit
def delay(length: float, gas_r: float, gamma: float, t_ref: float) -> float:
    """Transport delay L_t / c [s] with the speed of sound at t_ref [K]."""
    return length / math.sqrt(gamma * gas_r * t_ref)
