"""System identification from rig logs: fit :class:`~pneumatic_gym.ActuatorParams` to measurements.

    python -m pneumatic_gym.identify design excitation.csv       # what to play on the rig
    python -m pneumatic_gym.identify fit rig.csv --out runs/ident   # -> runs/ident/params.json, randomization.json
    python train.py --nominal-params runs/ident/params.json --randomization runs/ident/randomization.json
    python evaluate.py --nominal-params runs/ident/params.json --agents runs/<run>,cascade

(``pneumatic-gym identify``, ``pneumatic-gym train`` and ``pneumatic-gym evaluate`` are the same
commands for an installed wheel.)

Modules: :mod:`.logs` (log format and checks), :mod:`.sim` (batched replay, the only
user of kernel internals), :mod:`.fit` (global + local fit, uncertainty), :mod:`.design`
(excitation), :mod:`.synth` (synthetic logs of a hidden plant), :mod:`.ranges` (randomization
ranges from the fit's sigmas), :mod:`.fit_report` (outputs), :mod:`.args` (the command line's
options), :mod:`.validation` (the study of docs/identification.md).
See docs/identification.md for the validation on synthetic logs.
"""

from .design import Design, design
from .fit import DEFAULT_FIT, FitResult, FitSettings, default_fit, fit, rms_errors
from .logs import Log, LogError, read_log, validate, write_log
from .synth import Sensors, hidden_params, synth_log

__all__ = [
    "DEFAULT_FIT",
    "default_fit",
    "Design",
    "FitResult",
    "FitSettings",
    "Log",
    "LogError",
    "Sensors",
    "design",
    "fit",
    "hidden_params",
    "read_log",
    "rms_errors",
    "synth_log",
    "validate",
    "write_log",
]
