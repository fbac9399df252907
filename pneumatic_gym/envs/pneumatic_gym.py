"""The entry points the registration names: ``pneumatic_gym.envs.pneumatic_gym:ServoPneumaticEnv``
and ``...:ServoPneumaticVectorEnv``.

Why this module: ``gymnasium.pprint_registry()`` lists an id without a namespace under the
third dotted part of its entry point (``gymnasium.envs.mujoco.ant_v5:AntEnv`` under "mujoco"),
so the module's name is the heading our ids list under ("pneumatic_gym", not "servo_env").
"""

from .servo_env import ServoPneumaticEnv
from .vector_env import ServoPneumaticVectorEnv

__all__ = ["ServoPneumaticEnv", "ServoPneumaticVectorEnv"]
