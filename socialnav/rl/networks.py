"""Reward and policy networks (docs/method.md §4, paper Sec. V-B).

Both constructors take an optional ``torch.Generator``: with it, the weights are drawn from
that generator (PyTorch's default Linear initialisation), so a seed passed down from the
entry point fixes them without touching the global RNG (randomness is explicit: one seed, passed down, no global state).
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from socialnav.env.actions import N_ACTIONS


def init_linear_(module: nn.Module, generator: torch.Generator) -> None:
    """Re-draw every ``nn.Linear`` of ``module`` with PyTorch's default scheme, from ``generator``.

    Default scheme: weight ~ U(±1/sqrt(fan_in)) (kaiming_uniform with a = sqrt(5)), bias the same.
    """
    for m in module.modules():
        if isinstance(m, nn.Linear):
            nn.init.kaiming_uniform_(m.weight, a=math.sqrt(5), generator=generator)
            if m.bias is not None:
                bound = 1.0 / math.sqrt(m.in_features) if m.in_features > 0 else 0.0
                nn.init.uniform_(m.bias, -bound, bound, generator=generator)


class RewardNet(nn.Module):
    """R_θ(s): state vector (F features + 2 terminal bits) → 256 ELU → 1.

    ``output="tanh"`` (docs/method.md §4) bounds R to (−1, 1); ``"linear"`` leaves it unbounded (its
    scale is then held by ``irl.reward_l2``).
    """

    OUTPUTS = ("tanh", "linear")

    def __init__(self, state_dim: int, hidden: int = 256, generator: torch.Generator | None = None,
                 output: str = "tanh") -> None:
        super().__init__()
        if output not in self.OUTPUTS:
            raise ValueError(f"reward output {output!r}; expected one of {self.OUTPUTS}")
        self.state_dim = state_dim
        self.hidden = hidden
        self.output = output
        last = nn.Tanh() if output == "tanh" else nn.Identity()
        self.net = nn.Sequential(nn.Linear(state_dim, hidden), nn.ELU(), nn.Linear(hidden, 1), last)
        if generator is not None:
            init_linear_(self, generator)
        # The output layer starts at zero: R ≡ 0 before the first reward update, so the policy's
        # first preferences (e.g. goal vs collision terminal states, whose reward the absorbing
        # tail multiplies by up to 1/(1 − γ)) come from the demonstrations, not from the random init.
        nn.init.zeros_(self.net[2].weight)
        nn.init.zeros_(self.net[2].bias)

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """``states [N, F + 2]`` float → rewards ``[N]``."""
        return self.net(states).squeeze(-1)


class PolicyNet(nn.Module):
    """Actor-critic: shared F → 256 ELU, then a 35-way action head (logits) and a value head."""

    def __init__(self, feature_dim: int, hidden: int = 256, n_actions: int = N_ACTIONS,
                 generator: torch.Generator | None = None) -> None:
        super().__init__()
        self.feature_dim = feature_dim
        self.hidden = hidden
        self.shared = nn.Sequential(nn.Linear(feature_dim, hidden), nn.ELU())
        self.action_head = nn.Linear(hidden, n_actions)
        self.value_head = nn.Linear(hidden, 1)
        if generator is not None:
            init_linear_(self, generator)

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``features [N, F]`` float → ``(logits [N, 35], value [N])``."""
        return self.heads(self.shared(features))

    def heads(self, hidden: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(logits [N, 35], value [N])`` of the shared layer's output ``hidden [N, H]``."""
        return self.action_head(hidden), self.value_head(hidden).squeeze(-1)

    @torch.no_grad()
    def greedy(self, features: torch.Tensor) -> torch.Tensor:
        """Deterministic (argmax) actions ``[N]`` int64: the logits of :meth:`forward` (the same kernels, so the same
        bits) without the value head or the modules' call overhead, which a greedy rollout's tail of a few episodes
        pays at every decision."""
        linear, act = self.shared[0], self.action_head
        hidden = F.elu(F.linear(features, linear.weight, linear.bias))
        return F.linear(hidden, act.weight, act.bias).argmax(dim=-1)
