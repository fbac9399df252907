"""pneumatic_gym: a servopneumatic actuator simulator and Gymnasium benchmark.

Public API: :class:`ActuatorParams`, :func:`simulate`, :func:`paper_scenarios`,
:func:`warmup` / :func:`jit_status` (kernel compilation and cache),
:func:`iso6358_from_orifice` / :func:`orifice_from_iso6358` (valve datasheet C, b <-> c_d A),
and the Gymnasium ids
``ServoPneumatic-v0`` and ``ServoPneumaticForce-v0`` registered on import.
"""

from .accuracy import AccuracyError, AccuracyWarning
from .paper_runs import paper_scenarios
from .params import PARAMETER_TABLE, ActuatorParams
from .physics.orifice import iso6358_from_orifice, orifice_from_iso6358
from .simulate import DEFAULT_DT_S, SimulationFault, SimulationFaultWarning, Trajectory, simulate
from .warmup import jit_status, warmup

__all__ = [
    "ActuatorParams",
    "PARAMETER_TABLE",
    "simulate",
    "Trajectory",
    "SimulationFault",
    "SimulationFaultWarning",
    "AccuracyWarning",
    "AccuracyError",
    "paper_scenarios",
    "DEFAULT_DT_S",
    "warmup",
    "jit_status",
    "iso6358_from_orifice",
    "orifice_from_iso6358",
]
__version__ = "0.1.0"

from .envs import register_envs as _register_envs  # ServoPneumatic-v0, ServoPneumaticForce-v0

_register_envs()
