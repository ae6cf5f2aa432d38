"""tennis2d-lab: the thesis's agents, dynamics models and experiments, beside the benchmark.

:mod:`tennis2d_lab.agents` (DDPG, TD3, SAC; they know nothing of tennis),
:mod:`tennis2d_lab.dynamics` (the ball's dynamics models, DynARL's predictors) and
:mod:`tennis2d_lab.experiments` (run configs, the runner, the thesis's tables as data, reports
and verdicts). ``tennis2d train`` / ``reproduce`` / ... come from :mod:`tennis2d_lab.cli`.
"""

__version__ = "0.1.0"
