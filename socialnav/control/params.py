"""The hand-made controllers' parameters, each a section of ``baselines`` (:mod:`socialnav.control.baselines`;
the registry names each one's model, :attr:`socialnav.methods.MethodSpec.params_model`). Torch-free."""

from __future__ import annotations

from pydantic import Field

from socialnav.config.base import (
    Section,
)


class PotentialFieldConfig(Section):
    k_att: float = Field(1.0, gt=0, description="goal attraction gain")
    k_rep: float = Field(0.5, ge=0, description="pedestrian repulsion gain")
    influence: float = Field(1.35, gt=0, description="repulsion range, m")
    slow_distance: float = Field(0.8, gt=0, description="below this distance to a pedestrian the agent slows, m")
    preferred_speed: float = Field(1.2, gt=0, description="walking speed wanted by the potential field, m/s")


class SocialForceConfig(Section):
    tau: float = Field(0.5, gt=0, description="relaxation time, s")
    a: float = Field(2.1, ge=0, description="repulsion strength, m/s^2")
    b: float = Field(0.3, gt=0, description="repulsion range, m")
    lambda_: float = Field(0.35, ge=0, le=1, alias="lambda", description="anisotropy")
    preferred_speed: float = Field(1.2, gt=0, description="desired walking speed, m/s")


class OrcaConfig(Section):
    neighbor_dist: float = Field(3.0, gt=0, le=1000.0, description="m (<= 1000)")
    max_neighbors: int = Field(10, ge=1, le=1000, description="count, 1 .. 1000")
    time_horizon: float = Field(2.0, gt=0, le=1000.0, description="s (<= 1000)")
    preferred_speed: float = Field(1.2, gt=0, description="m/s")
