"""Every seed of a run comes from one function, and the episode ranges never overlap."""

import itertools

import pytest

from tennis2d_lab.experiments.config import RunConfig
from tennis2d_lab.experiments.seeds import EPISODES_PER_SEED, run_seeds


def _ranges(seed: int) -> dict[str, range]:
    s = run_seeds(seed)
    return {
        "training": range(s.first_training_episode, s.first_training_episode + EPISODES_PER_SEED),
        "calibration": range(
            s.first_calibration_episode, s.first_calibration_episode + EPISODES_PER_SEED
        ),
    }


def test_the_episode_ranges_of_runs_and_evaluations_never_overlap():
    evaluations = [range(0, 10**5), range(10**6, 10**6 + 10**5)]  # final, periodic
    spans = [r for seed in range(0, 1000, 37) for r in _ranges(seed).values()] + evaluations
    spans.sort(key=lambda r: r.start)
    for a, b in itertools.pairwise(spans):
        assert a.stop <= b.start, (a, b)


def test_a_runs_seeds_follow_its_config():
    cfg = RunConfig.from_dict({"task": "serve", "seed": 7, "final_eval_seed": 7_000_000})
    seeds = cfg.seeds
    assert seeds == run_seeds(7, 7_000_000)
    assert (seeds.agent(0), seeds.agent(1), seeds.relabeler) == (700, 701, 750)
    assert seeds.first_training_episode == 10**9 + 7 * 10**6
    assert seeds.first_final_episode == 7_000_000 and seeds.first_periodic_episode == 10**6
    assert (seeds.calibrator, seeds.calibrator_batches) == (7, 7_009)


@pytest.mark.parametrize("bad", [-1, 1.5])
def test_a_bad_seed_is_refused(bad):
    with pytest.raises(ValueError, match="seed"):
        run_seeds(bad)


def test_the_training_loop_resets_episode_e_with_the_runs_first_seed_plus_e(tmp_path):
    from tennis2d.envs import make_env
    from tennis2d_lab.agents import make_agent
    from tennis2d_lab.agents.agent_training import AgentTrainingConfig, train_agents

    seen = []

    class Spy:
        def __init__(self, env):
            self.env = env

        def __getattr__(self, name):
            return getattr(self.env, name)

        def reset(self, seed=None, options=None):
            seen.append(seed)
            return self.env.reset(seed=seed, options=options)

    env = Spy(make_env("serve"))
    agent = make_agent("ddpg", 10, 2, {"random_steps": 10, "batch_size": 8}, seed=0)
    first = run_seeds(3).first_training_episode
    config = AgentTrainingConfig(
        episodes=3, eval_every=0, checkpoint_every=3, first_episode_seed=first,
        tensorboard=False, progress=False,
    )  # fmt: skip
    train_agents(env, {"agent": agent}, config, tmp_path)
    assert seen == [first, first + 1, first + 2]
