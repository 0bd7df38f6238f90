"""Acting with a trained policy: the greedy action of every episode of a batch, once per distinct state.

Apart from the A2C solver so that the stages that only act (evaluation, recordings) do not import it.
"""

from __future__ import annotations

import numpy as np
import torch

from socialnav.features.core import distinct_index
from socialnav.rl.networks import PolicyNet


def greedy_actions(policy: PolicyNet, phi: np.ndarray, device: str | torch.device = "cpu") -> np.ndarray:
    """``policy.greedy`` of features ``phi [B, F]`` (uint8), computed once per distinct row: ``[B]`` int64 actions."""
    distinct, index = distinct_index(phi)
    x = torch.from_numpy(distinct).to(device=device, dtype=torch.float32)
    return policy.greedy(x).cpu().numpy().astype(np.int64)[index]
