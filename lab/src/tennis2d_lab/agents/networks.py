"""The networks: multilayer perceptrons for deterministic and Gaussian actors, Q critics and
the twin critic pair of TD3 and SAC."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

__all__ = ["DeterministicActor", "GaussianActor", "QNetwork", "TwinQ", "mlp"]

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(
    in_dim: int, hidden: Sequence[int], out_dim: int, final_scale: float | None = None
) -> nn.Sequential:
    """Linear → ReLU blocks, then a linear output layer.

    ``final_scale`` draws the output layer from U(−s, s) (DDPG's 3e-3) so that the first
    actions and Q values are near zero rather than saturated.
    """
    layers: list[nn.Module] = []
    last = in_dim
    for h in hidden:
        layers += [nn.Linear(last, h), nn.ReLU()]
        last = h
    out = nn.Linear(last, out_dim)
    if final_scale is not None:
        nn.init.uniform_(out.weight, -final_scale, final_scale)
        nn.init.uniform_(out.bias, -final_scale, final_scale)
    layers.append(out)
    return nn.Sequential(*layers)


class DeterministicActor(nn.Module):
    """``a = tanh(mlp(s))`` in [-1, 1]^act_dim (DDPG, TD3)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.net = mlp(obs_dim, hidden, act_dim, final_scale=3e-3)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(obs))

    def forward_with_preactivation(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(tanh(u), u)``: the action and the activation before the squashing."""
        u = self.net(obs)
        return torch.tanh(u), u

    def preactivation(self, obs: torch.Tensor) -> torch.Tensor:
        """``u``, the activation before the squashing: the action is ``tanh(u)``."""
        return self.net(obs)


class QNetwork(nn.Module):
    """``Q(s, a)``; the action joins the state at the input (the thesis's critic)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.net = mlp(obs_dim + act_dim, hidden, 1, final_scale=3e-3)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat((obs, action), dim=-1)).squeeze(-1)

    def loss(self, obs: torch.Tensor, action: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Squared error against ``target``."""
        return nn.functional.mse_loss(self(obs, action), target)


class TwinQ(nn.Module):
    """Two independent critics ``Q1, Q2`` (clipped double Q-learning: TD3, SAC).

    Their parameters are ``q1``'s then ``q2``'s (one optimiser updates both); a copy of the
    pair is the target pair.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.q1 = QNetwork(obs_dim, act_dim, hidden)
        self.q2 = QNetwork(obs_dim, act_dim, hidden)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.q1(obs, action), self.q2(obs, action)

    def min(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``min(Q1, Q2)``: the pessimistic value both algorithms bootstrap from."""
        return torch.minimum(self.q1(obs, action), self.q2(obs, action))

    def loss(self, obs: torch.Tensor, action: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """The sum of both critics' losses (:meth:`QNetwork.loss`) against one target."""
        return self.q1.loss(obs, action, target) + self.q2.loss(obs, action, target)


class GaussianActor(nn.Module):
    """A tanh-squashed Gaussian policy (SAC); ``sample`` returns the action and its log-density."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.trunk = mlp(obs_dim, hidden[:-1], hidden[-1])
        self.mean = nn.Linear(hidden[-1], act_dim)
        self.log_std = nn.Linear(hidden[-1], act_dim)

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The pre-tanh Gaussian's mean and log standard deviation at ``obs``."""
        h = torch.relu(self.trunk(obs))
        log_std = self.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
        return self.mean(h), log_std

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic (mean) action, for evaluation."""
        return torch.tanh(self.distribution(obs)[0])

    def preactivation(self, obs: torch.Tensor) -> torch.Tensor:
        """The mean before the squashing: the deterministic action is its ``tanh``."""
        return self.distribution(obs)[0]

    def sample(
        self, obs: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.distribution(obs)
        std = log_std.exp()
        eps = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        u = mean + std * eps
        action = torch.tanh(u)
        # log N(u; mean, std) minus the tanh Jacobian, in the numerically stable softplus form.
        log_prob = (-0.5 * eps.pow(2) - log_std - 0.5 * torch.log(torch.tensor(2 * torch.pi))).sum(
            -1
        )
        log_prob = log_prob - (
            2 * (torch.log(torch.tensor(2.0)) - u - nn.functional.softplus(-2 * u))
        ).sum(-1)
        return action, log_prob
