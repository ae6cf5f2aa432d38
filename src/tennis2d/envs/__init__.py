"""The environments: Gymnasium (single agent) and PettingZoo (rally)."""

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.single import Tennis2DEnv

__all__ = ["RallyEnv", "Tennis2DEnv"]
