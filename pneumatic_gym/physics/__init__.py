"""Pure ``@njit`` kernels of the actuator model: floats in, floats out, no randomness.

Symbols follow the paper (p: pressure [Pa], T: temperature [K], x: position [m], ...);
each kernel's docstring maps them to units. The assembled right-hand side is
:func:`pneumatic_gym.physics.model.rhs`.
"""
