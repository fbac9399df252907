"""Cascaded servopneumatic controller (position and force tasks) with SB3's ``predict``.

The textbook structure for a pneumatic cylinder (Richer & Hurmuzlu 2000, part II; Bone &
Ning 2007): an outer motion or contact-force loop that asks for a pneumatic force, an inner
loop that closes on the *measured pressures* (the damping a compressible actuator lacks and
the reason a plain PID limit-cycles on heavy plants), a second loop that uses the two valves
independently to hold the mean chamber pressure, and a per-chamber inversion of the valve
(energy equation -> mass flow -> orifice law -> port area -> spool opening -> current, dead
band included). The law itself is :func:`pneumatic_gym.control.cascade_kernel.cascade_step`; this module
holds the gains, the nominal-plant constants and the observation plumbing.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from . import cascade_kernel
from .pid import unwrapped_env


@dataclass(frozen=True)
class CascadeGains:
    """Gains of one task (SI). Position task: the motion loop; force task: the force loop."""

    omega_rad_s: float = 40.0
    """motion-loop bandwidth w: k_p = w^2, k_v = 2 zeta w (position task; times the mass estimate;
    k_v also covers k_x with ``stiffness_damping``)"""
    zeta: float = 1.0
    """motion-loop damping ratio [-]"""
    ki_n_per_m_s: float = 1.0e4
    """integral force per integrated position error [N/(m s)] (not mass-scaled: breaks stiction)"""
    stiffness_n_per_m: float = 300.0
    """position stiffness k_x e added to the mass-scaled law [N/m] (holds light rods against stiction)"""
    force_bw_1_per_s: float = 100.0
    """pressure-force loop gain k_F [1/s]: F_p' = k_F (F_d - F_p)"""
    preview_lead_s: float = 0.03
    """how far ahead in the reference preview the prefilter aims [s] (0..50 ms)"""
    prefilter_rad_s: float = 60.0
    """reference prefilter bandwidth (critically damped, position; first order, force) [rad/s]"""
    friction_comp: float = 0.5
    """friction feedforward as a fraction of the estimated Coulomb friction [-]"""
    friction_time_s: float = 0.05
    """position error to speed in the friction feedforward's direction, e / t [s]"""
    mean_pressure_frac: float = 0.5
    """mean chamber pressure target p_atm + frac (p_sup - p_atm) [-]"""
    mean_pressure_bw_1_per_s: float = 20.0
    """mean-pressure loop gain k_S [1/s]"""
    spool_lead_s: float = 0.002
    """current lead t_lead against the spool lag [s]"""
    mass_init_kg: float = 0.3
    """moving-mass estimate at the start of an episode [kg] (the RLS refines it)"""
    rls_forgetting: float = 0.998
    """RLS forgetting factor per informative sample [-]"""
    friction_speed_m_per_s: float = 0.01
    """v_eps of the tanh friction shapes [m/s]"""
    velocity_filter_s: float = 0.003
    """time constant of the speed / pneumatic-force filters of the estimator [s]"""
    deadband_ramp: float = 0.005
    """port-area fraction below which the spool opening ramps to 0 (no chatter at zero flow)"""
    force_kp: float = 1.0
    """force task: proportional gain on the contact-force error [-] (N per N)"""
    force_ki_1_per_s: float = 20.0
    """force task: integral gain on the contact-force error [1/s]"""
    approach_speed_m_per_s: float = 0.05
    """force task: speed of the approach phase until contact is measured [m/s]"""
    force_kv_1_per_s: float = 20.0
    """force task: speed-loop gain (approach) and rod damping (in contact) per kg [1/s]"""
    friction_force_scale_n: float = 0.5
    """force task: force error at which the friction feedforward reaches tanh(1) of its size [N]"""
    approach_push: float = 0.0
    """force task approach: 0 tracks a position ramp at the approach speed; 1 pushes with the
    damped reference force r (1 - v / v_app) plus a breakaway integral until the rod moves"""
    mass_floor_frac: float = 0.5
    """lower clip of the RLS moving-mass estimate as a fraction of the piston mass M_p [-]
    (0.5 in version 0.1; 1.0 is the physical bound: the moving mass M_p + M_l is never below M_p)"""
    jump_lead_s: float = 0.05
    """how early a previewed jump of a held reference enters the target [s] (0..50 ms): the
    reference stays the target until the preview's first change is this close (resolved on
    the preview nodes); >= preview_lead_s (the default) is version 0.1's preview, bit for bit"""
    stiffness_damping: float = 0.0
    """position task: share d of the stiffness k_x that the damping also covers [-]: k_v =
    2 zeta sqrt(w^2 + d k_x / M^) (0, the default, is version 0.1's 2 zeta w; 1 damps the whole
    stiffness M^ w^2 + k_x, which on a light rod is mostly k_x)"""

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"CascadeGains.{f.name} = {v!r}: must be a finite number >= 0")
        for name in (
            "omega_rad_s",
            "zeta",
            "friction_time_s",
            "friction_speed_m_per_s",
            "velocity_filter_s",
            "friction_force_scale_n",
            "prefilter_rad_s",
        ):
            if getattr(self, name) <= 0:
                raise ValueError(f"CascadeGains.{name} = {getattr(self, name)!r}: must be > 0")
        if not 0 < self.rls_forgetting <= 1:
            raise ValueError(f"CascadeGains.rls_forgetting = {self.rls_forgetting!r}: valid (0, 1]")
        if not 0 < self.mean_pressure_frac < 1:
            raise ValueError(f"CascadeGains.mean_pressure_frac = {self.mean_pressure_frac!r}: valid (0, 1)")
        for name in ("preview_lead_s", "jump_lead_s"):
            if getattr(self, name) > 0.05:
                raise ValueError(f"CascadeGains.{name} = {getattr(self, name)!r}: valid [0, 0.05] s")

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    def vector(self) -> np.ndarray:
        g = np.zeros(cascade_kernel.NG)
        g[
            [
                cascade_kernel.G_OMEGA,
                cascade_kernel.G_ZETA,
                cascade_kernel.G_KI,
                cascade_kernel.G_KF,
                cascade_kernel.G_LEAD,
                cascade_kernel.G_PREFILTER,
                cascade_kernel.G_FRIC,
                cascade_kernel.G_FRIC_T,
                cascade_kernel.G_PMEAN,
                cascade_kernel.G_KS,
                cascade_kernel.G_TLEAD,
                cascade_kernel.G_M0,
                cascade_kernel.G_FORGET,
                cascade_kernel.G_VEPS,
                cascade_kernel.G_TV,
                cascade_kernel.G_RAMP,
                cascade_kernel.G_FKP,
                cascade_kernel.G_FKI,
                cascade_kernel.G_VAPP,
                cascade_kernel.G_FKV,
                cascade_kernel.G_KX,
                cascade_kernel.G_FSCALE,
                cascade_kernel.G_PUSH,
                cascade_kernel.G_MFLOOR,
                cascade_kernel.G_JUMP_LEAD,
                cascade_kernel.G_KXD,
            ]
        ] = [
            self.omega_rad_s,
            self.zeta,
            self.ki_n_per_m_s,
            self.force_bw_1_per_s,
            self.preview_lead_s,
            self.prefilter_rad_s,
            self.friction_comp,
            self.friction_time_s,
            self.mean_pressure_frac,
            self.mean_pressure_bw_1_per_s,
            self.spool_lead_s,
            self.mass_init_kg,
            self.rls_forgetting,
            self.friction_speed_m_per_s,
            self.velocity_filter_s,
            self.deadband_ramp,
            self.force_kp,
            self.force_ki_1_per_s,
            self.approach_speed_m_per_s,
            self.force_kv_1_per_s,
            self.stiffness_n_per_m,
            self.friction_force_scale_n,
            self.approach_push,
            self.mass_floor_frac,
            self.jump_lead_s,
            self.stiffness_damping,
        ]
        return g


# log10 search box of the tuned fields per task (pneumatic_gym/control/tune.py); the rest keep the defaults
SEARCH = {
    "position": {
        "omega_rad_s": (0.9, 2.0),
        "zeta": (-0.3, 0.4),
        "ki_n_per_m_s": (2.5, 5.0),
        "stiffness_n_per_m": (1.5, 3.5),
        "force_bw_1_per_s": (1.3, 2.8),
        "preview_lead_s": (-3.0, -1.31),
        "jump_lead_s": (-3.0, -1.31),
        "prefilter_rad_s": (1.0, 2.3),
        "friction_comp": (-2.0, 0.2),
        "mean_pressure_frac": (-0.7, -0.1),
        "spool_lead_s": (-4.0, -2.3),
        "mass_init_kg": (-1.3, 0.0),
        "stiffness_damping": (-2.0, 0.0),
    },
    "force": {
        "force_kp": (-1.5, 1.0),
        "force_ki_1_per_s": (0.0, 2.5),
        "force_bw_1_per_s": (1.3, 2.8),
        "prefilter_rad_s": (1.0, 2.5),
        "preview_lead_s": (-3.0, -1.31),
        "jump_lead_s": (-3.0, -1.31),
        "friction_comp": (-2.0, 0.2),
        "mean_pressure_frac": (-0.7, -0.1),
        "approach_speed_m_per_s": (-2.0, -0.5),
        "force_kv_1_per_s": (0.0, 2.0),
        "spool_lead_s": (-4.0, -2.3),
    },
}


# the hand design each task's tuning starts from (and the untuned fields it keeps)
START = {
    "position": {},
    "force": {
        "approach_push": 1.0,
        "spool_lead_s": 0.0005,
        "force_kv_1_per_s": 100.0,
        "approach_speed_m_per_s": 0.02,
        "force_kp": 0.1,
        "force_ki_1_per_s": 50.0,
        "force_bw_1_per_s": 60.0,
    },
}


def _discharge_coefficients(p) -> tuple[float, float]:
    """(c_d in, c_d out) of the valve model the inversion uses: the plant's own, or with ISO 6358
    valves (``valve_flow_model = 1``) those of the same choked flow (the inversion keeps its
    nozzle form; the ISO subsonic branch differs from it by b, docs/model.md#valve-options)."""
    if p.valve_flow_model != 1.0:
        return p.inlet_discharge_coeff, p.exhaust_discharge_coeff
    from pneumatic_gym.params import ISO_CONDUCTANCE_OF
    from pneumatic_gym.physics.orifice import orifice_from_iso6358

    full = p.port_count * math.pi * p.port_radius_m**2
    g, r = p.heat_capacity_ratio, p.gas_constant_j_per_kg_k
    cd_in, cd_ex = (min(orifice_from_iso6358(getattr(p, c), g, r) / full, 1.0) for c in ISO_CONDUCTANCE_OF.values())
    return cd_in, cd_ex


def plant_constants(params, control_dt_s: float, max_current_a: float, force_task: bool) -> np.ndarray:
    """The nominal plant as the kernel's constant vector (SI)."""
    p = params
    c = np.zeros(cascade_kernel.NC)
    c[cascade_kernel.C_A1], c[cascade_kernel.C_A2], c[cascade_kernel.C_AR] = (
        p.area_cap_m2,
        p.area_annulus_m2,
        p.area_rod_m2,
    )
    c[cascade_kernel.C_PATM], c[cascade_kernel.C_PSUP] = p.ambient_pressure_pa, p.supply_pressure_pa
    c[cascade_kernel.C_TSUP], c[cascade_kernel.C_TAMB] = p.supply_temperature_k, p.ambient_temperature_k
    c[cascade_kernel.C_V01], c[cascade_kernel.C_V02], c[cascade_kernel.C_STROKE] = (
        p.dead_volume_1_m3,
        p.dead_volume_2_m3,
        p.stroke_m,
    )
    c[cascade_kernel.C_GAMMA], c[cascade_kernel.C_R] = p.heat_capacity_ratio, p.gas_constant_j_per_kg_k
    c[cascade_kernel.C_CDIN], c[cascade_kernel.C_CDEX] = _discharge_coefficients(p)
    c[cascade_kernel.C_RH], c[cascade_kernel.C_PW], c[cascade_kernel.C_NP] = (
        p.port_radius_m,
        p.spool_half_width_m,
        p.port_count,
    )
    c[cascade_kernel.C_KS], c[cascade_kernel.C_KSOL], c[cascade_kernel.C_IMAX] = (
        p.spool_spring_n_per_m,
        p.solenoid_gain_n_per_a,
        max_current_a,
    )
    c[cascade_kernel.C_MP], c[cascade_kernel.C_FC], c[cascade_kernel.C_SIG2] = (
        p.moving_mass_kg,
        p.coulomb_friction_n,
        p.viscous_friction_n_s_per_m,
    )
    c[cascade_kernel.C_DT], c[cascade_kernel.C_FORCE_TASK], c[cascade_kernel.C_BLAM] = (
        control_dt_s,
        float(force_task),
        p.laminar_pressure_ratio,
    )
    return c


class CascadePolicy:
    """Batched cascaded controller reading the env's normalized observation, SB3-style.

    ``predict(obs, state, episode_start, deterministic)`` -> (actions, None) for obs of
    shape [obs_dim] or [n, obs_dim]; envs flagged in ``episode_start`` (or all, when the
    batch size changes) restart their estimator and integrators from the measurement.
    """

    KEYS = ("x", "v", "p1", "p2", "force", "ref")

    def __init__(self, gains: CascadeGains, obs_layout: dict, obs_scale: dict, constants: np.ndarray, preview_steps):
        need = [k for k in ("x", "v", "p1", "p2", "ref", "ref_preview") if k not in obs_layout]
        if need:
            raise KeyError(f"observation lacks {need}; keys: {sorted(obs_layout)}")
        self.gains, self.g = gains, gains.vector()
        self.layout, self.scale, self.c = dict(obs_layout), dict(obs_scale), constants
        self.offsets = np.asarray(preview_steps, dtype=np.int64)
        self._alloc(1)

    @classmethod
    def from_env(cls, env, gains: CascadeGains) -> CascadePolicy:
        u = unwrapped_env(env)
        task = u.spec_task
        c = plant_constants(u.nominal_params, float(u.control_dt_s), float(task.max_current_a), task.task == "force")
        return cls(gains, u.obs_layout, u.obs_scale, c, task.preview_steps)

    def _alloc(self, n: int):
        self.n_envs = n
        self.state = np.zeros((n, cascade_kernel.NS))
        self.meas = np.zeros((n, cascade_kernel.M_PREVIEW + len(self.offsets)))
        self.actions = np.zeros((n, 2))

    def _measure(self, obs: np.ndarray) -> None:
        for j, key in enumerate(self.KEYS):
            if key in self.layout:
                self.meas[:, j] = obs[:, self.layout[key]].reshape(len(obs), -1)[:, 0] * self.scale[key]
        sl = self.layout["ref_preview"]
        self.meas[:, cascade_kernel.M_PREVIEW :] = obs[:, sl] * self.scale["ref_preview"]

    def reset(self, mask=None):
        m = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.state[m, cascade_kernel.S_FRESH] = 0.0

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs2 = obs[None] if single else obs
        n = len(obs2)
        if n != self.n_envs:
            self._alloc(n)
        start = np.zeros(n, dtype=np.int64)
        if episode_start is not None:
            start[:] = np.asarray(episode_start, dtype=bool).reshape(n)
        self._measure(obs2)
        cascade_kernel.cascade_step(self.meas, start, self.state, self.g, self.c, self.offsets, self.actions)
        act = self.actions.astype(np.float32)
        return (act[0].copy() if single else act.copy()), None


def policy_from_env(env, gains: CascadeGains) -> CascadePolicy:
    """The registry's constructor (pneumatic_gym/control/baselines.py)."""
    return CascadePolicy.from_env(env, gains)
