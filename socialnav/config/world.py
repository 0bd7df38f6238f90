"""``env`` and ``features``: the replay environment and the feature sets (docs/method.md §2-3)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, field_validator, model_validator

from socialnav.config.base import MAX_COUNT_CAP, MAX_LIST, FeatureSetNames, SceneName, Section, _unique
from socialnav.methods import (
    DEFAULT_FEATURE_SETS,
)


class EnvConfig(Section):
    """The deterministic replay environment (docs/method.md §2)."""

    heading_deltas_deg: list[float] = Field(default_factory=lambda: [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0],
                                            description="heading changes per step, degrees (7)")
    speed_deltas: list[float] = Field(default_factory=lambda: [-0.225, -0.1125, 0.0, 0.1125, 0.225],
                                      description="speed changes per step, m/s (5)")
    v_max: float = Field(1.8, gt=0, le=100.0, description="maximum agent speed, m/s (<= 100)")
    agent_radius: float = Field(0.12, gt=0, le=100.0, description="agent disc radius, m (<= 100)")
    ped_radius: float = Field(0.12, gt=0, le=100.0, description="pedestrian disc radius, m (<= 100)")
    goal_radius: float = Field(0.3, gt=0, le=100.0, description="goal reached within this distance, m (<= 100)")
    horizon_factor: float = Field(1.5, ge=1.0, le=10.0, description="H_p = ceil(factor * T_p) steps, 1 .. 10 "
                                  "(sizes every episode)")
    init_motion: Literal["pedestrian", "rest"] = "pedestrian"
    terminate_on_collision: bool = Field(True, description="end training episodes at a collision")
    control_every: int = Field(10, ge=1, le=250, description="frames per decision of a learned policy: the action "
                               "is held for this many frames (10 = 2.5 Hz; 1 = the paper's 25 Hz)")
    decide_on: Literal["interval", "new_high", "any_change"] = Field(
        "any_change", description="when a policy also decides before control_every frames have passed: interval "
        "(never), new_high (at once when a risk bin becomes high compared with the last decision), any_change (when "
        "any risk bin changes level); training, both SVFs and evaluation use it, and so do the <controller>_k<N> "
        "baselines (socialnav.features.core.RiskEvents)")

    @field_validator("heading_deltas_deg")
    @classmethod
    def _seven_headings(cls, v: list[float]) -> list[float]:
        if len(v) != 7 or 0.0 not in v or sorted(v) != v:
            raise ValueError("expected 7 increasing heading changes including 0")
        return v

    @field_validator("speed_deltas")
    @classmethod
    def _five_speeds(cls, v: list[float]) -> list[float]:
        if len(v) != 5 or 0.0 not in v or sorted(v) != v:
            raise ValueError("expected 5 increasing speed changes including 0")
        return v


class FeaturesConfig(Section):
    """Feature extraction (docs/method.md §3). Radii in metres, speeds in m/s."""

    sets: FeatureSetNames = Field(default_factory=lambda: list(DEFAULT_FEATURE_SETS), min_length=1,
                            description="feature sets to precompute (the paper's five and risk_ttc)")
    scenes: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        default_factory=lambda: ["students003", "students001", "crowds_zara01", "crowds_zara02", "crowds_zara03",
                                 "uni_examples", "seq_eth", "seq_hotel"],
        min_length=1, max_length=MAX_LIST,
        description="registered scenes whose expert features are precomputed (must hold train.scenes and every "
        "benchmark fold's training scenes)")
    r1: float = Field(0.8, gt=0, le=100.0, description="inner risk ring radius, m (<= 100)")
    r2: float = Field(1.35, gt=0, le=100.0, description="outer risk ring radius, m (<= 100)")
    tau: float = Field(0.36, gt=0, description="apparent-safety threshold for high risk, m")
    intimate: float = Field(0.36, gt=0, description="risk_ext intimate-space radius, m")
    speed_eps: float = Field(1e-6, ge=0, description="speeds below this count as zero, m/s")
    count_cap: int = Field(5, ge=1, le=MAX_COUNT_CAP, description="cap on pedestrian counts in sam_gc / "
                           "vasquez_f3_gc, 1 .. 255 (stored as uint8)")
    sf_a: float = Field(2.0, gt=0, description="vasquez_f3 repulsion strength A")
    sf_b: float = Field(0.3, gt=0, description="vasquez_f3 repulsion range B, m")
    sf_lambda: float = Field(0.35, ge=0, le=1, description="vasquez_f3 anisotropy lambda")
    sf_threshold: float = Field(0.5, ge=0, description="vasquez_f3 magnitude counted above this")
    terminal_features: Literal["last", "zero"] = Field(
        "last", description="features of an absorbing terminal state: last (those where the episode ended, plus "
        "its at_goal/collided bit) or zero (all zero, one canonical goal and one collision state)")

    @model_validator(mode="after")
    def _rings(self) -> FeaturesConfig:
        if self.r2 <= self.r1:
            raise ValueError(f"r2 ({self.r2}) must be larger than r1 ({self.r1})")
        return self
