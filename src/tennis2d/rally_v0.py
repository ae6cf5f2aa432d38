"""PettingZoo-style entry point: ``from tennis2d import rally_v0``."""

from tennis2d.envs.rally import RallyEnv, env, parallel_env, raw_env

__all__ = ["RallyEnv", "env", "parallel_env", "raw_env"]
