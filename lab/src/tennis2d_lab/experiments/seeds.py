"""Every seed of one run, derived from the run's seed in one place: :func:`run_seeds`.

A run's seed ``s`` (``RunConfig.seed``) fixes every random number the run draws. Episode
seeds are reset seeds of the environment (``env.reset(seed=...)``); the ranges never overlap,
so no training episode replays an evaluation's serve, and two runs of other seeds never share
a training episode (a run trains at most 10**6 episodes):

=========================== ======================================= ============================
what                        seed                                    where it is used
=========================== ======================================= ============================
agent of player ``i``       ``100 s + i``                           networks, noise, replay
the one self-play agent     ``100 s``                               (both players share it)
target relabeler            ``100 s + 50``                          hindsight goals
training episode ``e``      ``10**9 + 10**6 s + e``                 the episode loop
periodic evaluation ``i``   ``10**6 + i`` (every seed alike; fresh:  best-model selection
                            ``+ episode × n`` after each episode)
final evaluation ``i``      ``final_eval_seed + i`` (0: protocol)   the reported figures
calibration episode ``i``   ``3·10**9 + 10**6 s + i``               goal calibration's fit
calibrator                  ``s``; its batches ``s + 7002``         goal calibration's fit
fine-tuned predictor        ``s``                                   DynARL's online model
=========================== ======================================= ============================

The evaluations use the same episodes for every seed on purpose: two runs, a trained agent and
the reference policies are compared on the very same serves (``tennis2d evaluate`` plays the
final evaluation's episodes by default).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PERIODIC_EVAL_SEED", "RunSeeds", "run_seeds"]

PERIODIC_EVAL_SEED = 10**6
TRAINING_EPISODE_SEED = 10**9
CALIBRATION_EPISODE_SEED = 3 * 10**9
EPISODES_PER_SEED = 10**6  # the width of one run's range of training (or calibration) episodes


@dataclass(frozen=True)
class RunSeeds:
    """The seeds of one run (see the module docstring for how each is derived)."""

    run: int
    first_final_episode: int = 0

    def agent(self, player: int) -> int:
        """The seed of player ``player``'s agent (the self-play agent is player 0's)."""
        return 100 * self.run + player

    @property
    def relabeler(self) -> int:
        return 100 * self.run + 50

    @property
    def first_training_episode(self) -> int:
        return TRAINING_EPISODE_SEED + EPISODES_PER_SEED * self.run

    @property
    def first_periodic_episode(self) -> int:
        return PERIODIC_EVAL_SEED

    def periodic_episodes(self, episode: int, episodes: int, fresh: bool = False) -> int:
        """The first reset seed of the periodic evaluation after training episode ``episode``:
        the same ``episodes`` every time, or (``fresh``) episodes of its own."""
        return PERIODIC_EVAL_SEED + (episode * episodes if fresh else 0)

    @property
    def first_calibration_episode(self) -> int:
        return CALIBRATION_EPISODE_SEED + EPISODES_PER_SEED * self.run

    @property
    def calibrator(self) -> int:
        return self.run

    @property
    def calibrator_batches(self) -> int:
        return self.run + 7_002

    @property
    def finetuned_predictor(self) -> int:
        return self.run


def run_seeds(seed: int, final_eval_seed: int = 0) -> RunSeeds:
    """Every seed of the run of seed ``seed`` whose final evaluation starts at
    ``final_eval_seed`` (``RunConfig.seed`` and ``RunConfig.evaluation.final_seed``)."""
    if int(seed) != seed or seed < 0:
        raise ValueError(f"a run's seed must be a non-negative integer, got {seed!r}")
    return RunSeeds(int(seed), int(final_eval_seed))
