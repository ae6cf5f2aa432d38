"""tennis2d: a physics-based tennis benchmark for reinforcement learning under changing dynamics.

``import tennis2d`` registers the Gymnasium ids ``Tennis2D/Serve-v1``, ``Tennis2D/Counter-v1``
and ``Tennis2D/Smash-v1`` (``preset="thesis"``: the system the thesis's numbers were made in,
:mod:`tennis2d.envs.thesis`), and their goal-conditioned forms for hindsight replay
(``Tennis2D/ServeGoal-v1`` ..., :mod:`tennis2d.envs.goal`); the two-agent rally is
``tennis2d.rally_v0.parallel_env(...)``.

v1 (this version): success is the landing ball touching the drawn 40-px target. v0 counted only
ball centres within 20 px; it is no longer registered, and Gymnasium's ``make`` says so.
"""

from gymnasium.envs.registration import register, registry

from tennis2d.envs.single import MAX_EPISODE_STEPS
from tennis2d.physics import CourtConfig, PhysicalParams
from tennis2d.tasks import TASKS

__version__ = "0.1.0"
__all__ = ["GYM_IDS", "CourtConfig", "PhysicalParams", "__version__"]

GYM_IDS = {task: f"Tennis2D/{task.capitalize()}-v1" for task in TASKS}

for _task, _id in GYM_IDS.items():
    for _env_id, _entry in (
        (_id, "tennis2d.envs:task_env"),
        (_id.replace("-v", "Goal-v"), "tennis2d.envs.goal:TargetGoalEnv"),
    ):
        if _env_id not in registry:
            register(
                id=_env_id,
                entry_point=_entry,
                max_episode_steps=MAX_EPISODE_STEPS,
                kwargs={"task": _task},
            )
