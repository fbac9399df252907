"""LuGre friction (Canudas de Wit et al. 1995; paper eqs. (22)-(23)).

Correction (docs/model.md#friction): the Stribeck curve is g(v) = F_c + (F_s - F_c)
exp(-(v/v_s)^2); the paper's exp(-(v/v_s)) diverges for v < 0. The model runs
:func:`lugre_slope`, which takes g from :func:`stribeck_slope`; :func:`stribeck` and
:func:`lugre` are views of the same code.
"""

from __future__ import annotations

import math
import warnings

from ..jit import njit


@njit
def stribeck_slope(v: float, f_c: float, f_s: float, v_s: float) -> tuple:
    """(g(v) [N], dg/dv [N s/m]) for velocity v [m/s]."""
    q = v / v_s
    e = math.exp(-q * q)
    return f_c + (f_s - f_c) * e, -2.0 * (f_s - f_c) * q / v_s * e


@njit
def stribeck(v: float, f_c: float, f_s: float, v_s: float) -> float:
    """g(v) [N] for velocity v [m/s]."""
    return stribeck_slope(v, f_c, f_s, v_s)[0]


@njit
def lugre(v: float, z: float, sigma0: float, sigma1: float, sigma2: float, f_c: float, f_s: float, v_s: float) -> tuple:
    """(F_f [N], dz/dt [m/s], stiffness rate sigma0 |v| / g [1/s]) at velocity v, bristle z [m]."""
    f, zdot, rate, _ = lugre_slope(v, z, sigma0, sigma1, sigma2, f_c, f_s, v_s)
    return f, zdot, rate


@njit
def lugre_slope(
    v: float, z: float, sigma0: float, sigma1: float, sigma2: float, f_c: float, f_s: float, v_s: float
) -> tuple:
    """:func:`lugre` and d(dz/dt)/dv [-] (for the integrator's Jacobian estimate of the rod).

    d(dz/dt)/dv = 1 - z d(sigma0 |v| / g)/dv: 1 while sticking (z << g/sigma0), about 0 in
    steady sliding (z = g/sigma0 sign v), where the bristle damping sigma1 no longer damps v.
    """
    g, dg = stribeck_slope(v, f_c, f_s, v_s)
    rate = sigma0 * abs(v) / g
    zdot = v - rate * z
    drate = sigma0 * (math.copysign(1.0, v) - abs(v) * dg / g) / g
    return sigma0 * z + sigma1 * zdot + sigma2 * v, zdot, rate, 1.0 - z * drate


# --------------------------------------------------------------------- passivity check
class PassivityWarning(UserWarning):
    """A LuGre parameter set whose map v -> F is not passive (it can return energy)."""


def lugre_passivity_bound(sigma2: float, f_c: float, f_s: float) -> float:
    """Largest bristle damping sigma_1 [N s/m] for which LuGre's map v -> F is passive.

    Barabanov & Ortega (2000), "Necessary and sufficient conditions for passivity of the
    LuGre friction model", IEEE TAC 45(4):830-832, doi:10.1109/9.847131, treat the model
    with a Stribeck curve F_c <= g(v) <= F_s. In our words: the operator v -> F (from bristle
    states |z| <= F_s / sigma_0) is passive if and only if

        sigma_1 <= sigma_2 F_c / (F_s - F_c),

    independent of sigma_0 and v_s. Why: F v = d/dt(sigma_0 z^2 / 2) + D with
    D = v [g w^2 - sigma_1 v w + (sigma_1 + sigma_2) v], w = sigma_0 z / g(v) in
    [-F_s/g, F_s/g]; D >= 0 for all v exactly when sigma_1 + sigma_2 >= sigma_1 F_s / F_c,
    and otherwise a fast stroke from a bristle loaded to F_s / sigma_0 returns energy that
    grows without bound with the speed (tests/physics/test_passivity.py simulates both).
    F_s == F_c (no Stribeck dip) gives +inf: any sigma_1 >= 0 is passive.
    (The bound is restated from this derivation; the paper's text was not at hand to quote.)
    """
    dip = f_s - f_c
    return math.inf if dip <= 0.0 else sigma2 * f_c / dip


def lugre_passivity_margin(params) -> float:
    """Bound minus sigma_1 [N s/m] for an :class:`~pneumatic_gym.params.ActuatorParams`; < 0: not passive."""
    bound = lugre_passivity_bound(
        params.viscous_friction_n_s_per_m, params.coulomb_friction_n, params.static_friction_n
    )
    return bound - params.bristle_damping_n_s_per_m


_WARNED: set[tuple[float, ...]] = set()


def warn_if_not_passive(params, where: str = "", stacklevel: int = 2) -> bool:
    """Issue one :class:`PassivityWarning` per distinct friction set that fails the bound.

    Returns True if the set is passive. Cheap (a few flops); the set of sets already warned
    about keeps repeated checks of the same set (env construction, resets) quiet.
    """
    if lugre_passivity_margin(params) >= 0.0:
        return True
    key = (
        params.bristle_damping_n_s_per_m,
        params.viscous_friction_n_s_per_m,
        params.coulomb_friction_n,
        params.static_friction_n,
    )
    if key not in _WARNED:
        _WARNED.add(key)
        bound = params.bristle_damping_n_s_per_m + lugre_passivity_margin(params)
        warnings.warn(
            f"{where}bristle_damping_n_s_per_m (LuGre sigma_1) = {key[0]:g} N s/m exceeds the passivity bound "
            f"sigma_2 F_c / (F_s - F_c) = {bound:g} N s/m (sigma_2 = {key[1]:g} N s/m, F_c = {key[2]:g} N, "
            f"F_s = {key[3]:g} N; Barabanov & Ortega 2000): the friction model can return energy "
            "(a warning, not an error; the calibrated paper preset is one such set: docs/model.md, LuGre passivity)",
            PassivityWarning,
            stacklevel=stacklevel + 1,
        )
    return False
