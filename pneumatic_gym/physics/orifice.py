"""Compressible flow through an orifice modelled as a convergent nozzle (paper eq. (14)).

Corrections to the paper (docs/model.md#corrections): the flow is *choked* when
p_d/p_u <= b_cr = (2/(gamma+1))^(gamma/(gamma-1)) and subsonic above, so the two branches
meet continuously at b_cr. Near equal pressures the subsonic branch has an infinite
slope; above ``b_lam`` (ISO 6358 style) the flow is made linear in (p_u - p_d), joined
continuously, so the Jacobian stays finite and fixed-step integration does not chatter.
"""

from __future__ import annotations

import math

from ..jit import njit


@njit
def critical_ratio(gamma: float) -> float:
    """b_cr = (2/(gamma+1))^(gamma/(gamma-1)), 0.5283 for air."""
    return (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))


@njit
def gas_constants(gamma: float, b_lam: float) -> tuple:
    """Constants of the flow function, computed once per integrator call (pow is costly).

    Returns (b_cr, phi_choked, 1/gamma, 2/(gamma-1), b_lam, slope of the linear region).
    """
    b_cr = critical_ratio(gamma)
    phi_c = (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))
    inv_g = 1.0 / gamma
    k = 2.0 / (gamma - 1.0)
    q = b_lam**inv_g
    phi_l = math.sqrt(k * q * (q - b_lam))
    return b_cr, phi_c, inv_g, k, b_lam, phi_l / (1.0 - b_lam)


@njit
def flow_function(r: float, gc: tuple) -> tuple:
    """Dimensionless flow phi(r) and d phi/d r for pressure ratio r = p_d/p_u in [0, 1].

    m_dot = c_d A p_u sqrt(gamma / (R T_u)) phi(r); gc from :func:`gas_constants`. With
    q = r^(1/gamma): r^(2/gamma) - r^((gamma+1)/gamma) = q (q - r), one pow per call.
    """
    b_cr, phi_c, inv_g, k, b_lam, slope = gc
    if r <= b_cr:
        return phi_c, 0.0
    if r < b_lam:
        q = r**inv_g
        phi = math.sqrt(k * q * (q - r))
        # d/dr [q^2 - r q] = (2/gamma) q^2 / r - q - q / gamma
        dphi = k * ((2.0 * inv_g) * q * q / r - q - inv_g * q) / (2.0 * phi)
        return phi, dphi
    return slope * (1.0 - r), -slope


@njit
def orifice_flow(
    cd_area: float, pa: float, ta: float, pb: float, tb: float, gas_r: float, gamma: float, gc: tuple
) -> tuple:
    """Mass flow from side a to side b [kg/s] and its partial derivatives.

    cd_area: effective area c_d A [m^2]; pa, pb [Pa]; ta, tb [K] (the upstream one is used);
    gc from :func:`gas_constants`.
    Returns (m_dot, d m_dot / d pa, d m_dot / d pb); m_dot < 0 when b is upstream.
    """
    if cd_area <= 0.0:
        return 0.0, 0.0, 0.0
    if pa >= pb:
        return orifice_flow_k(cd_area, pa, math.sqrt(gamma / (gas_r * ta)), pb, 0.0, gc)
    return orifice_flow_k(cd_area, pa, 0.0, pb, math.sqrt(gamma / (gas_r * tb)), gc)


@njit
def orifice_flow_k(cd_area: float, pa: float, ka: float, pb: float, kb: float, gc: tuple) -> tuple:
    """:func:`orifice_flow` with k = sqrt(gamma / (R T)) [s/m] of each side given instead of T.

    The right-hand side computes k once per chamber (or once per call for supply and
    ambient) instead of once per orifice; only the upstream side's k is used.
    """
    if cd_area <= 0.0:
        return 0.0, 0.0, 0.0
    pu, ku, r, sign = _upstream(pa, ka, pb, kb)
    c = cd_area * ku
    phi, dphi = flow_function(r, gc)
    return _oriented(c * pu * phi, c * (phi - r * dphi), c * dphi, sign)


@njit
def _upstream(pa: float, ka: float, pb: float, kb: float) -> tuple:
    """(p_u, k_u, r = p_d / p_u, sign): the upstream side of a flow between a and b (+1: a)."""
    if pa >= pb:
        return pa, ka, pb / pa, 1.0
    return pb, kb, pa / pb, -1.0


@njit
def _oriented(m: float, dm_dpu: float, dm_dpd: float, sign: float) -> tuple:
    """(m_dot from a to b, d/d pa, d/d pb) of a flow m from upstream to downstream."""
    if sign > 0.0:
        return m, dm_dpu, dm_dpd
    return -m, -dm_dpd, -dm_dpu


# --- ISO 6358 valve flow: sonic conductance C and critical pressure ratio b --------------
ISO_RHO0 = 1.185
"""Density of the ISO 8778 reference atmosphere (ANR) [kg/m^3], the rho_0 of ISO 6358."""
ISO_T0 = 293.15
"""Temperature of the ISO 8778 reference atmosphere [K], the T_0 of ISO 6358."""


@njit
def iso_constants(b: float, b_lam: float) -> tuple:
    """Constants of :func:`iso_flow_function` for critical ratio b < b_lam (once per call).

    Returns (b, 1/(1-b), b_lam, slope of the linear region above b_lam).
    """
    inv = 1.0 / (1.0 - b)
    s = (b_lam - b) * inv
    return b, inv, b_lam, math.sqrt(1.0 - s * s) / (1.0 - b_lam)


@njit
def iso_flow_function(r: float, ic: tuple) -> tuple:
    """ISO 6358 flow function psi(r) and d psi/d r for r = p_d/p_u in [0, 1].

    psi = 1 for r <= b (choked), the ellipse sqrt(1 - ((r - b)/(1 - b))^2) above, and, as
    :func:`flow_function`, linear in (1 - r) above b_lam, joined continuously (finite slope).
    m_dot = C rho_0 p_u sqrt(T_0 / T_u) psi(r); ic from :func:`iso_constants`.
    """
    b, inv, b_lam, slope = ic
    if r <= b:
        return 1.0, 0.0
    if r < b_lam:
        s = (r - b) * inv
        psi = math.sqrt(1.0 - s * s)
        return psi, -s * inv / psi
    return slope * (1.0 - r), -slope


@njit
def iso_flow_k(area: float, pa: float, ka: float, pb: float, kb: float, ic: tuple) -> tuple:
    """:func:`orifice_flow_k` with the ISO 6358 flow function: m_dot = area k_u p_u psi(r).

    With k = sqrt(gamma / (R T)) and area = C rho_0 sqrt(R T_0 / gamma) [m^2], area k_u is
    C rho_0 sqrt(T_0 / T_u); with k = sqrt(T_0 / T) and area = C rho_0 it is that directly.
    Returns (m_dot, d m_dot / d pa, d m_dot / d pb); m_dot < 0 when b is upstream.
    """
    if area <= 0.0:
        return 0.0, 0.0, 0.0
    pu, ku, r, sign = _upstream(pa, ka, pb, kb)
    c = area * ku
    psi, dpsi = iso_flow_function(r, ic)
    return _oriented(c * pu * psi, c * (psi - r * dpsi), c * dpsi, sign)


@njit
def iso6358_flow(conductance: float, pa: float, ta: float, pb: float, tb: float, ic: tuple) -> tuple:
    """ISO 6358 mass flow from side a to side b [kg/s] and its partial derivatives.

    conductance: sonic conductance C [m^3/(s Pa)]; pa, pb [Pa]; ta, tb [K] (the upstream one
    is used); ic from :func:`iso_constants`. m_dot = C rho_0 p_u sqrt(T_0/T_u) psi(p_d/p_u).
    """
    return iso_flow_k(conductance * ISO_RHO0, pa, math.sqrt(ISO_T0 / ta), pb, math.sqrt(ISO_T0 / tb), ic)


def iso6358_from_orifice(cd_area_m2: float, gamma: float = 1.4, gas_r: float = 287.05) -> tuple[float, float]:
    """(C [m^3/(s Pa)], b [-]) of ISO 6358 with the choked flow of an orifice of effective area
    c_d A [m^2]: C = c_d A sqrt(gamma / R) phi_choked / (rho_0 sqrt(T_0)), b = b_cr.

    The choked flows agree exactly at any upstream state; the subsonic branches differ by
    the ellipse's fit to the nozzle curve (docs/model.md#valve-options).
    """
    phi_c = (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))
    c = cd_area_m2 * math.sqrt(gamma / gas_r) * phi_c / (ISO_RHO0 * math.sqrt(ISO_T0))
    return c, critical_ratio(gamma)


def orifice_from_iso6358(conductance: float, gamma: float = 1.4, gas_r: float = 287.05) -> float:
    """Effective area c_d A [m^2] with the choked flow of sonic conductance C [m^3/(s Pa)]
    (the inverse of :func:`iso6358_from_orifice`; b is not represented by the c_d form)."""
    phi_c = (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))
    return conductance * ISO_RHO0 * math.sqrt(ISO_T0) / (math.sqrt(gamma / gas_r) * phi_c)
