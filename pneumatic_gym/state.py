"""Building initial state rows and pipe histories for the kernels (Python side)."""

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from .params import ActuatorParams


def initial_state(
    params: ActuatorParams,
    *,
    x0_m: float = 0.0,
    v0_m_per_s: float = 0.0,
    p1_pa: float | None = None,
    p2_pa: float | None = None,
    t1_k: float | None = None,
    t2_k: float | None = None,
) -> np.ndarray:
    """A state row float64[NS]: rod at rest at x0_m, spools at rest, bristles relaxed.

    Pressures default to ambient, temperatures to the ambient temperature. The spools rest
    where their springs centre them at zero current (``spool_offset_m``, 0 = centred); the
    coil and effective currents start at 0 A (no current before t = 0).
    """
    half = 0.5 * params.stroke_m
    check_range("x0_m", x0_m, -half, half, "m")
    p1 = params.ambient_pressure_pa if p1_pa is None else p1_pa
    p2 = params.ambient_pressure_pa if p2_pa is None else p2_pa
    t1 = params.ambient_temperature_k if t1_k is None else t1_k
    t2 = params.ambient_temperature_k if t2_k is None else t2_k
    for name, val in (("p1_pa", p1), ("p2_pa", p2)):
        check_range(name, val, 1.0, 1e8, "Pa")
    for name, val in (("t1_k", t1), ("t2_k", t2)):
        check_range(name, val, 1.0, 2000.0, "K")
    check_range("v0_m_per_s", v0_m_per_s, -100.0, 100.0, "m/s")
    s = np.zeros(L.NS)
    s[L.X] = x0_m
    s[L.V] = v0_m_per_s
    s[L.P1], s[L.P2], s[L.T1], s[L.T2] = p1, p2, t1, t2
    s[L.XS1] = s[L.XS2] = params.spool_offset_m
    s[L.I_COIL1] = s[L.I_COIL2] = s[L.I_EFF1] = s[L.I_EFF2] = 0.0
    return s


def history_length(delay_s: float, h_s: float) -> int:
    """Ring-buffer length [samples] that holds a delay of delay_s [s] at step h_s [s]."""
    return int(math.ceil(delay_s / h_s)) + 3


def empty_history(params: ActuatorParams, h_s: float, length: int | None = None) -> np.ndarray:
    """Pipe history float64[H, NHIST] as :func:`rest_history` leaves it."""
    n = history_length(params.pipe_delay_s, h_s) if length is None else length
    return rest_history(params, np.empty((n, L.NHIST)))


def rest_history(params: ActuatorParams, hist: np.ndarray) -> np.ndarray:
    """Reset ``hist`` [H, NHIST] in place (and return it): the spools at rest before t = 0 (zero
    current; ``spool_offset_m``, 0 = centred); the line waves zero until the integrator's first
    call sets them to the chambers' pressures (``layout.LINE_READY``)."""
    hist[:] = 0.0
    hist[:, [L.H_XS1, L.H_XS2]] = params.spool_offset_m
    return hist


def chamber_masses_kg(params: ActuatorParams, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Air mass [kg] in each chamber, m = p V / (R T), including the dead volumes; state: one
    row or rows [..., NS], so the masses are arrays of state's leading shape."""
    a1, a2 = params.area_cap_m2, params.area_annulus_m2
    half = 0.5 * params.stroke_m
    v_tube = params.tube_volume_in_chamber * 0.25 * math.pi * params.tube_diameter_m**2 * params.tube_length_m
    x = state[..., L.X]
    v1 = params.dead_volume_1_m3 + v_tube + a1 * (half + x)
    v2 = params.dead_volume_2_m3 + v_tube + a2 * (half - x)
    r = params.gas_constant_j_per_kg_k
    return state[..., L.P1] * v1 / (r * state[..., L.T1]), state[..., L.P2] * v2 / (r * state[..., L.T2])


def check_range(name: str, val: float, lo: float, hi: float, unit: str) -> None:
    """Raise TypeError/ValueError naming ``name``, its valid range [lo, hi] and ``unit`` unless ``val`` is a finite real in it."""
    if not isinstance(val, (int, float, np.floating, np.integer)) or isinstance(val, bool):
        raise TypeError(f"{name} must be a real number, got {type(val).__name__}")
    if not math.isfinite(val) or val < lo or val > hi:
        raise ValueError(f"{name} = {val!r} is out of range: valid [{lo:g}, {hi:g}] {unit}")
