"""Typed configuration: one pydantic model per params.yaml section (the schema).

The hardened YAML reader and ``load_params`` are :mod:`socialnav.params_yaml`, the run identity (budget,
fingerprint, params hash) :mod:`socialnav.run_identity`; both are importable from here as before.

This module is the single source of truth for every default (their meaning: docs/method.md).
Every model forbids unknown keys, so a misspelt key in params.yaml fails with its
name, and every numeric field carries its unit and its admissible range.
Angles are degrees here (as in params.yaml) and radians everywhere in the code.
"""

from __future__ import annotations

import re
import warnings
from typing import Annotated, Literal, get_args

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from socialnav.methods import (
    BASELINES,
    BENCHMARK_LEARNED,
    DEFAULT_BASELINES,
    DEFAULT_FEATURE_SETS,
    DEFAULT_LEARNED,
    FEATURE_SETS,
    KNOWN,
    LEARNED,
    SCHEDULED_FORM,
    TRAINERS,
    is_learned,
    method_spec,
)
from socialnav.params_yaml import MAX_ERRORS as MAX_ERRORS
from socialnav.params_yaml import MAX_LINE as MAX_LINE
from socialnav.params_yaml import MAX_PARAMS_BYTES as MAX_PARAMS_BYTES
from socialnav.params_yaml import MAX_YAML_VALUES as MAX_YAML_VALUES
from socialnav.params_yaml import ConfigError as ConfigError
from socialnav.params_yaml import load_params as load_params
from socialnav.params_yaml import parse_yaml as parse_yaml
from socialnav.params_yaml import read_yaml as read_yaml
from socialnav.params_yaml import validation_message as validation_message
from socialnav.run_identity import RUN_LAYOUT as RUN_LAYOUT
from socialnav.run_identity import TRAIN_RUN_KEYS as TRAIN_RUN_KEYS
from socialnav.run_identity import iterations_of as iterations_of
from socialnav.run_identity import params_hash as params_hash
from socialnav.run_identity import run_fingerprint as run_fingerprint
from socialnav.run_identity import train_run_keys as train_run_keys
from socialnav.run_identity import trainer_of as trainer_of
from socialnav.run_identity import trainer_section as trainer_section

# The six UCY scenes of the default scene registry (docs/method.md §1): name -> (OpenTraj folder, sha256 of the .vsp).
UCY_PINS = {
    "students001": ("students01", "9336fb77b6962caf5fa10eaece13c302c6012033558e41f7e07e33213b8c7b0d"),
    "students003": ("students03", "4bdb5ce1bbeccc66c74aa35e2fbd0e1ecc0bdc650d7f5382e704cc07cbb47838"),
    "crowds_zara01": ("zara01", "20ddd7a32b249315cdb9420dee07ed61ff2068f7032406dbf9fdf5725c2dc739"),
    "crowds_zara02": ("zara02", "e8498fa91f3d83785ff3a767800b868a6abde82a49711a6a35c516890f281861"),
    "crowds_zara03": ("zara03", "aa0b3dfa51f763f7ddd1645ffc8963a4ec40419b028f4f35b58863ccbfb932c3"),
    "uni_examples": ("uni_examples", "77b1bce56a629482af5b4cca53f1ac1b13a4c6358509bd5a65bea155dbc57296"),
}
UCY_SCENES = tuple(UCY_PINS)
# ETH's two scenes (BIWI walking pedestrians, obsmat in metres at 2.5 Hz): name -> (OpenTraj folder, video fps of the
# frame indices, sha256 of obsmat.txt). The mirror holds them as <name>_obsmat.txt.
ETH_PINS = {
    "seq_eth": ("seq_eth", 15.0, "d452ae2185ecb1164c2fdf31e75f6236f4c2ffc02c751a6b2ae921740cbc60d1"),
    "seq_hotel": ("seq_hotel", 25.0, "2b8577595204a6b780b80258fd50da35adb7293e3e06ad6f8e1b60965e7dde6e"),
}
ETH_SCENES = tuple(ETH_PINS)
MAX_SEED = 2**32 - 1   # numpy's SeedSequence and torch.Generator both take it
# Every name that becomes part of a file name or of a dvc.yaml command (scene, evaluation dataset, method,
# feature set): letters, digits, '_', '.', '-', starting with a letter or a digit, at most 64 characters and
# no '..'. No shell metacharacter, space, slash or path step can reach `dvc repro` from params.yaml.
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"
NAME_RULE = ("1-64 letters, digits, '_', '.', '-', starting with a letter or digit, no '..' (it becomes a file "
             "name and a DVC stage's address)")
# Bounds of the values that size memory or time (each Field says which it sizes).
MAX_SEEDS = 64                 # train.seeds: one training stage per method and seed (DVC plans them all)
MAX_HIDDEN = 4096              # rl.hidden, irl.reward_hidden: a 4096 x 4096 layer is 64 MB of float32
MAX_BOOTSTRAP = 100_000        # eval.bootstrap: time grows with resamples x episodes
MAX_COUNT_CAP = 255            # features.count_cap: counts are stored as uint8
MAX_SEGMENTS = 32              # eval.drift_segments: one drift rollout of every episode each
MAX_SEGMENT_FRAMES = 10_000    # a drift segment of 400 s at 25 fps
MAX_FPS = 1000.0               # data.fps, video_fps: frames per second
# Bounds a float32 optimiser can take. A learning rate above 10 moves every weight by more than its scale in one
# step, so nothing trains; the float32 weights overflow within a few steps above ~1e30, and torch refuses a
# scalar above 3.4e38 outright (an exception, not a message). Loss weights (L2, entropy, value) multiply a loss
# of order 1: 1e4 keeps their product far inside float32. Every other float is finite and |x| <= 1e6 unless its
# own Field says less (Section._bounded), so no product of two of them overflows float32.
MAX_LR = 10.0
MAX_WEIGHT = 1e4
MAX_FLOAT = 1e6
MAX_PEDS = 1_000_000           # train.max_peds, eval.max_peds
MAX_LIST = 1000                # scenes in a list, registered scenes, evaluation datasets, methods in a list
MAX_ITERATIONS = 10_000        # irl.iterations, bc.epochs, gail.iterations, airl.iterations: a checkpoint each
# Each trainer section's budget key (socialnav.methods.TrainerSpec: irl.iterations, bc.epochs, ...): what
# benchmark.budget may set for the folds' runs.
BUDGET_SECTIONS: dict[str, str] = {t.section: t.budget for t in TRAINERS.values()}
MAX_UPDATES = 100_000          # policy-solver updates per iteration (irl, gail, airl.rl_updates_per_iter)
# The trainer sections with a policy-solver budget per iteration (their rl_updates_per_iter): what
# benchmark.updates_per_iter may set for the folds' runs.
UPDATE_SECTIONS: tuple[str, ...] = ("irl", "gail", "airl")
MAX_STEPS = 10_000             # gradient steps per iteration on the same batch (irl.reward_steps, disc_steps)
MAX_BATCH = 1_000_000          # bc.batch_size: decisions per minibatch (memory: batch x features floats)
MAX_ROLLOUTS = 100             # gail, airl.agent_rollouts: each a lock-step rollout of every training pedestrian
OPENTRAJ_URL = "https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/{dir}/annotation.vsp"
OPENTRAJ_ETH_URL = "https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/ETH/{dir}/obsmat.txt"
SCENE_FORMATS = ("vsp", "social_gan", "obsmat")
BASELINE_METHODS = tuple(BASELINES)
METHODS = KNOWN   # the registry's named methods (scheduled baselines <controller>_k<N> come on top)


def feature_set_of(method: str) -> str:
    """The feature set a learned method reads (``socialnav.methods``); ValueError otherwise."""
    if not is_learned(method):
        raise ValueError(f"unknown learned method {method!r}; expected one of {list(LEARNED)}")
    feature_set = method_spec(method).feature_set
    assert feature_set is not None   # every learned method names its feature set (socialnav.methods)
    return feature_set


def _methods(what: str, *, learned: bool | None) -> AfterValidator:
    """Validator of a list of method names (``socialnav.methods``): known, of the right kind, none twice."""

    def check(values: list[str]) -> list[str]:
        bad = []
        for v in values:
            try:
                spec = method_spec(v)
            except ValueError:
                known = list(LEARNED) if learned else list(BASELINES) if learned is False else list(KNOWN)
                bad.append(f"unknown {what} {v!r}; expected one of {known}"
                           + ("" if learned else f" or {SCHEDULED_FORM}"))
                continue
            if learned is not None and spec.learned != learned:
                bad.append(f"{v!r} is {'a learned method' if spec.learned else 'a baseline'}, not a {what}")
        if bad:
            raise ValueError("; ".join(bad))
        return _unique(what)(values)

    return AfterValidator(check)


def _known(names: tuple[str, ...], what: str) -> AfterValidator:
    """Validator of a list of names: every one must be in ``names``, none twice."""

    def check(values: list[str]) -> list[str]:
        unknown = [v for v in values if v not in names]
        if unknown:
            raise ValueError(f"unknown {what}(s) {_short(unknown)}; expected some of {list(names)}")
        return _unique(what)(values)

    return AfterValidator(check)


def _short(value: object, limit: int = 200) -> str:
    """``repr(value)`` cut to ``limit`` characters (error messages never echo a whole input)."""
    from socialnav.errors import shown

    return shown(value, limit)


def check_name(name: object, what: str, pattern: str = NAME_PATTERN, rule: str = NAME_RULE) -> str:
    """``name`` if it matches ``pattern`` (:data:`NAME_PATTERN`) and has no '..'; ValueError naming what it is and
    ``rule`` otherwise."""
    if not isinstance(name, str) or not re.fullmatch(pattern, name) or ".." in name:
        raise ValueError(f"{what} name {_short(name, 80)}: expected {rule}")
    return name


def _name(what: str) -> AfterValidator:
    return AfterValidator(lambda v: check_name(v, what))


def _unique(what: str):
    def check(values: list[str]) -> list[str]:
        if len(set(values)) != len(values):
            raise ValueError(f"duplicate {what}(s) in {_short(values)}")
        return values

    return check


SceneName = Annotated[str, _name("scene")]
DatasetName = Annotated[str, _name("dataset")]
FeatureSetNames = Annotated[list[Annotated[str, _name("feature set")]], _known(FEATURE_SETS, "feature set")]
LearnedNames = Annotated[list[Annotated[str, _name("method")]], _methods("learned method", learned=True)]
BaselineNames = Annotated[list[Annotated[str, _name("method")]], _methods("baseline", learned=False)]


class Section(BaseModel):
    """Base of every section: unknown keys are errors, models are immutable, values are not coerced.

    ``strict``: a YAML ``true`` or ``"5"`` is not an integer and ``1`` is not a boolean (an int is
    still a float); ``allow_inf_nan=False``: every float is finite (``.inf`` / ``.nan`` are errors).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    @field_validator("*")
    @classmethod
    def _bounded(cls, value: object) -> object:
        """Every float (alone or in a list) is within ±:data:`MAX_FLOAT`: 1e300 fails here, not in torch."""
        items = value if isinstance(value, (list, tuple)) else [value]
        big = [v for v in items if isinstance(v, float) and abs(v) > MAX_FLOAT]
        if big:
            raise ValueError(f"{big[0]:g} is out of range: every float parameter is within ±{MAX_FLOAT:g} (a "
                             "float32 network must take the products of two of them)")
        return value


class PixelToMetre(Section):
    """Fixed affine map from .vsp pixels (origin at image centre, y up) to metres."""

    x_scale: float = Field(0.02104651, ge=1e-5, le=10.0, description="metres per pixel in x, 1e-5 .. 10 (UCY: "
                           "0.021; beyond, a scene collapses to a point or leaves the range of float32)")
    x_offset: float = Field(360.0, ge=-1e5, le=1e5, description="pixels added to x before scaling, |x| <= 1e5")
    y_scale: float = Field(0.02386598, ge=1e-5, le=10.0, description="metres per pixel in y, 1e-5 .. 10")
    y_offset: float = Field(288.0, ge=-1e5, le=1e5, description="pixels added to y before scaling, |y| <= 1e5")


class SceneSource(Section):
    """One registered scene: where its raw file comes from and how to read it (``data.scenes.<name>``).

    Sources, first that has the file wins (each checked against ``sha256`` when it is set):
    ``data/raw/``, then ``file`` (an absolute path, a path relative to the working directory,
    or a file name looked up in the data mirror), then ``url`` (when ``data.download``).
    """

    format: Literal["vsp", "social_gan", "obsmat"] = Field(
        ..., description="vsp: UCY splines in pixels (25 fps); social_gan: 'frame ped x y' in metres; obsmat: ETH "
        "'frame ped x z y vx vz vy' in metres")
    file: str | None = Field(None, min_length=1, max_length=4096, description="local file: absolute, relative to "
                             "the working directory, or a name in the data mirror")
    url: str | None = Field(None, min_length=1, max_length=4096, description="pinned public URL (used when no "
                            "local copy has the file)")
    sha256: str | None = Field(None, pattern=r"^[0-9a-f]{64}$", description="full sha256 of the file (null: "
                               "accepted unpinned, its sha256 recorded in <scene>.json)")
    video_fps: float = Field(25.0, ge=1.0, le=MAX_FPS, description="frames per second of the file's frame "
                             "indices, 1 .. 1000")
    frame_step: int | None = Field(None, ge=1, le=10_000, description="text formats: video frames between "
                                   "annotated rows, 1 .. 10000; rows off that step are errors (null: any); "
                                   "<scene>.json records the spacing measured in the file either way")
    pixel_to_metre: PixelToMetre | None = Field(None, description="vsp: pixel -> metre map (null: UCY's)")

    @model_validator(mode="after")
    def _consistent(self) -> SceneSource:
        if self.file is None and self.url is None:
            raise ValueError("give file or url (or both)")
        if self.format == "vsp" and self.frame_step is not None:
            raise ValueError("frame_step is for frame-indexed text formats, not vsp")
        if self.format != "vsp" and self.pixel_to_metre is not None:
            raise ValueError(f"pixel_to_metre is for vsp (pixels); {self.format} files are in metres")
        return self

    @property
    def suffix(self) -> str:
        """Extension of the raw copy in ``data/raw``."""
        return ".vsp" if self.format == "vsp" else ".txt"

    @property
    def metres(self) -> PixelToMetre:
        """The pixel -> metre map of a vsp scene."""
        return self.pixel_to_metre or PixelToMetre()


def ucy_registry() -> dict[str, SceneSource]:
    """The six UCY .vsp files, pinned (mirror file name, OpenTraj URL, sha256)."""
    return {name: SceneSource(format="vsp", file=f"{name}.vsp", url=OPENTRAJ_URL.format(dir=folder), sha256=sha)
            for name, (folder, sha) in UCY_PINS.items()}


def eth_registry() -> dict[str, SceneSource]:
    """ETH's two obsmat files, pinned (mirror file name ``<name>_obsmat.txt``, OpenTraj URL, sha256, video fps)."""
    return {name: SceneSource(format="obsmat", file=f"{name}_obsmat.txt", url=OPENTRAJ_ETH_URL.format(dir=folder),
                              sha256=sha, video_fps=fps)
            for name, (folder, fps, sha) in ETH_PINS.items()}


def default_registry() -> dict[str, SceneSource]:
    """The default registry (``data.scenes``): the six UCY scenes, then ETH's two."""
    return ucy_registry() | eth_registry()


class DataConfig(Section):
    """The scene registry and how raw files become scenes at ``fps`` (docs/method.md §1)."""

    scenes: dict[SceneName, SceneSource] = Field(
        default_factory=default_registry, min_length=1, max_length=MAX_LIST,
        description="scene registry: name -> source (fetch + parse all); names: NAME_PATTERN")
    mirror: str | None = Field(None, min_length=1, max_length=4096, description="local folder with the raw files; "
                               "the SOCIALNAV_DATA_MIRROR environment variable takes precedence")
    download: bool = Field(True, description="fall back to the pinned public URLs")
    interpolation: Literal["linear", "pchip"] = "linear"
    min_control_points: int = Field(4, ge=2, le=1000, description="vsp splines with fewer control points are "
                                    "dropped, 2 .. 1000 (counted in <scene>.json)")
    min_track_rows: int = Field(2, ge=2, le=1000, description="text formats (social_gan, obsmat): pedestrians "
                                "with fewer rows are dropped, 2 .. 1000 (counted in <scene>.json; one row cannot "
                                "be interpolated)")
    max_gap_s: float = Field(120.0, gt=0, le=1e5, description="s: a pedestrian's track is split where two "
                             "consecutive samples (rows, control points) are further apart in time, so someone "
                             "who reappears is not interpolated as if they had walked (the pieces are new "
                             "pedestrians, counted in <scene>.json). UCY's longest gap: 110.8 s (crowds_zara02, "
                             "someone standing still)")
    max_speed: float = Field(5.0, gt=0, le=1000, description="m/s: faster motion between consecutive samples is "
                             "reported as implausible (a warning; count and maximum in <scene>.json); UCY's "
                             "fastest: 3.2 m/s")
    fps: float = Field(25.0, ge=1.0, le=MAX_FPS, description="frames per second of the resampled scenes, 1 .. 1000")

    @model_validator(mode="after")
    def _one_file_once(self) -> DataConfig:
        seen: dict[str, str] = {}
        for name, src in self.scenes.items():
            for key in (src.sha256, src.file):
                if key and key in seen and seen[key] != name:
                    warnings.warn(f"data.scenes: {name!r} and {seen[key]!r} register the same file ({key})",
                                  UserWarning, stacklevel=2)
                elif key:
                    seen[key] = name
        return self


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
        "baselines (socialnav.features.events)")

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


class IrlConfig(Section):
    """Deterministic MEDIRL (docs/method.md §4)."""

    iterations: int = Field(100, ge=1, le=MAX_ITERATIONS, description="IRL iterations (reward updates), 1 .. 10000 "
                            "(a checkpoint each)")
    rl_updates_per_iter: int = Field(6, ge=0, le=MAX_UPDATES, description="A2C updates before each SVF rollout, "
                                     "0 .. 100000")
    reward_lr: float = Field(0.005, gt=0, le=MAX_LR, description="SGD learning rate of the reward net, <= 10 "
                             "(paper: 5e-4 over 72 h; at 10 iterations 5e-4 moves the reward by ~3e-4 per iteration)")
    reward_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="reward net hidden units, 1 .. 4096")
    reward_output: Literal["tanh", "linear"] = Field("tanh", description="reward net output: tanh (bounded, "
                                                     "docs/method.md §4) or linear (scale held by reward_l2)")
    reward_optimizer: Literal["sgd", "adam"] = Field("sgd", description="optimiser of the reward net")
    reward_steps: int = Field(1, ge=1, le=MAX_STEPS, description="reward-net gradient steps per IRL iteration (same "
                              "SVFs), 1 .. 10000")
    reward_l2: float = Field(0.0, ge=0, le=MAX_WEIGHT, description="L2 penalty on the reward net's weights (added to "
                             "Eq. 3's loss), <= 1e4")


class RlConfig(Section):
    """Batched A2C policy solver (docs/method.md §4)."""

    lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate, <= 10 (paper: 1e-4, for a 72 h budget)")
    hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="shared hidden units, 1 .. 4096")
    gamma: float | None = Field(None, gt=0, le=1, description="discount per decision; null: from horizon_s "
                                "(0.99 per 1/25 s step lets the absorbing tail weight terminal rewards 100x and "
                                "A2C does not learn; see docs/ablations.md)")
    horizon_s: float | None = Field(8.0, gt=0, le=1e6, description="discount as a time horizon, s (<= 1e6): "
                                    "gamma = 1 - decision interval / horizon_s (0.95 at 2.5 Hz), so it keeps its "
                                    "meaning when env.control_every changes; null: use gamma")
    gae_lambda: float = Field(1.0, ge=0, le=1, description="GAE(lambda) of the advantages (1: n-step returns)")
    n_steps: int = Field(16, ge=1, le=10_000, description="rollout length per update, decisions (n-step returns), "
                         "1 .. 10000 (sizes the rollout buffers)")
    entropy_coef: float = Field(0.01, ge=0, le=MAX_WEIGHT, description="entropy bonus weight, <= 1e4")
    value_coef: float = Field(0.5, ge=0, le=MAX_WEIGHT, description="value loss weight, <= 1e4")
    max_grad_norm: float = Field(0.5, gt=0, description="gradient-norm clip")
    goal_reward: float = Field(1.0, description="rl baseline: reward at the goal")
    collision_reward: float = Field(-1.0, description="rl baseline: reward at a collision")
    progress_reward: float = Field(1.0, description="rl baseline: reward per metre of decrease of the distance "
                                   "to the goal (docs/method.md §4: 0.001; too weak to learn, see docs/ablations.md)")
    solver: Literal["a2c", "sb3_ppo"] = Field(
        "a2c", description="policy solver of the RL baseline and of MEDIRL's inner loop: a2c (ours) or sb3_ppo "
        "(Stable-Baselines3 PPO on the same slots, rewards and PolicyNet; the sb3 extra). One update of either "
        "takes n_steps decisions x B slots of environment steps (socialnav.rl.sb3_ppo)")
    ppo_epochs: int = Field(4, ge=1, le=1000, description="sb3_ppo: optimisation epochs over each rollout, 1 .. 1000")
    ppo_minibatches: int = Field(4, ge=1, le=100_000, description="sb3_ppo: minibatches per epoch (size n_steps x B "
                                 "/ this), 1 .. 100000")
    ppo_clip_range: float = Field(0.2, gt=0, description="sb3_ppo: PPO's clip range of the probability ratio")

    @model_validator(mode="before")
    @classmethod
    def _one_discount(cls, data: object) -> object:
        if isinstance(data, dict) and data.get("gamma") is not None:
            if data.get("horizon_s") is not None:
                raise ValueError("set rl.gamma or rl.horizon_s, not both (the other one: null)")
            data = {**data, "horizon_s": None}        # an explicit gamma replaces the default horizon
        return data

    @model_validator(mode="after")
    def _some_discount(self) -> RlConfig:
        if self.horizon_s is None and self.gamma is None:
            raise ValueError("set rl.gamma (per decision) or rl.horizon_s (seconds)")
        return self

    def discount(self, decision_dt: float) -> float:
        """gamma per decision of ``decision_dt`` seconds (from horizon_s when it is set)."""
        if self.horizon_s is None:
            assert self.gamma is not None   # _some_discount: one of the two is set
            return self.gamma
        return max(0.0, 1.0 - decision_dt / self.horizon_s)


class BcConfig(Section):
    """Behaviour cloning, ``bc_*`` (socialnav.il.bc): cross-entropy on the policy's action head."""

    epochs: int = Field(30, ge=1, le=MAX_ITERATIONS, description="most training epochs over the demonstrations (one "
                        "checkpoint each), 1 .. 10000")
    batch_size: int = Field(256, ge=1, le=MAX_BATCH, description="decisions per minibatch, 1 .. 1e6")
    lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate, <= 10")
    holdout: float = Field(0.2, ge=0, lt=1, description="fraction of the training pedestrians held out (drawn by "
                           "the seed) for the early-stopping loss; 0: no held-out set (the training loss instead)")
    patience: int = Field(5, ge=1, le=MAX_ITERATIONS, description="stop after this many epochs without a lower "
                          "held-out loss, 1 .. 10000")


class AdversarialConfig(Section):
    """What GAIL and AIRL share (socialnav.il.adversarial): the budget, the discriminator's steps, the samples."""

    iterations: int = Field(10, ge=1, le=MAX_ITERATIONS, description="iterations: solver updates, then agent "
                            "rollouts, then discriminator steps, 1 .. 10000 (a checkpoint each)")
    rl_updates_per_iter: int = Field(60, ge=0, le=MAX_UPDATES, description="policy-solver updates (rl.solver) per "
                                     "iteration, 0 .. 100000")
    disc_steps: int = Field(10, ge=1, le=MAX_STEPS, description="discriminator gradient steps per iteration (full "
                            "batch), 1 .. 10000")
    disc_l2: float = Field(0.0, ge=0, le=MAX_WEIGHT, description="L2 penalty on the discriminator's weights, <= 1e4")
    agent_rollouts: int = Field(1, ge=1, le=MAX_ROLLOUTS, description="sampled lock-step rollouts of every "
                                "training pedestrian per iteration: the agent's samples for the discriminator, "
                                "1 .. 100 (each as long as MEDIRL's SVF rollout; their states are kept)")


class GailConfig(AdversarialConfig):
    """GAIL, ``gail_*`` (socialnav.il.adversarial, Ho & Ermon 2016): a state-only discriminator D(s)."""

    disc_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="discriminator hidden units, 1 .. 4096")
    disc_lr: float = Field(0.01, gt=0, le=MAX_LR, description="Adam learning rate of the discriminator, <= 10")
    reward: Literal["positive", "logit"] = Field(
        "positive", description="policy reward of a reached state: positive = -log(1 - D) (>= 0; states only the "
        "agent visits pay ~0); logit = log D - log(1 - D) (they pay < 0, which can trap the agent before the states "
        "between its start and the expert's, socialnav.il.adversarial)")


class AirlConfig(AdversarialConfig):
    """AIRL, ``airl_*`` (socialnav.il.adversarial, Fu et al. 2018): f = g(s) + gamma h(s') - h(s); its
    discriminator is g and h."""

    reward_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="hidden units of g(s), the learned reward, "
                               "1 .. 4096")
    shaping_hidden: int = Field(256, ge=1, le=MAX_HIDDEN, description="hidden units of the shaping term h(s), "
                                "1 .. 4096")
    reward_output: Literal["tanh", "linear"] = Field(
        "tanh", description="output of g and h: tanh (bounded in (-1, 1) like MEDIRL's reward, docs/method.md §4) or "
        "linear (unbounded, Fu et al.)")
    disc_lr: float = Field(1e-3, gt=0, le=MAX_LR, description="Adam learning rate of g and h, <= 10")
    entropy_weight: float = Field(0.1, ge=0, le=MAX_WEIGHT, description="weight of -log pi(a|s) in the policy's reward "
                                  "(<= 1e4) "
                                  "f(s, s') - w log pi(a|s): 1 = Fu et al.'s log D - log(1 - D); 0 = f alone (the "
                                  "solver's rl.entropy_coef applies either way)")


class TrainConfig(Section):
    """The train stage: which methods and seeds, where, on what hardware."""

    @model_validator(mode="before")
    @classmethod
    def _moved(cls, data: object) -> object:
        moved = sorted(k for k in ("executor", "workers", "ray_address") if isinstance(data, dict) and k in data)
        if moved:
            raise ValueError(f"train.{moved[0]} is now runner.{moved[0]} (socialnav repro runs every stale stage, "
                             "not only training)")
        return data

    scenes: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        default_factory=lambda: ["students003"], min_length=1, max_length=MAX_LIST,
        description="training scenes, their demonstrations pooled (the paper: students003 alone)")
    methods: LearnedNames = Field(default_factory=lambda: list(DEFAULT_LEARNED),
                               min_length=1, max_length=MAX_LIST, description="learned methods to train")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] = Field(
        default_factory=lambda: [0, 1, 2], min_length=1, max_length=MAX_SEEDS,
        description="seeds to train, 1 .. 64 distinct, each 0 .. 2**32 - 1 (>= 3 for intervals across seeds; "
        "the paper: 21); one training stage per method and seed")
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="use only the first N training pedestrians "
                                 "(tiny runs), 1 .. 1e6")
    device: Literal["cpu", "cuda"] = "cpu"
    num_threads: int = Field(1, ge=1, le=1024, description="torch threads per process, 1 .. 1024 (part of the run "
                             "fingerprint: another number gives other checkpoint bytes)")
    demonstrations: Literal["all", "no_contact"] = Field(
        "all", description="the demonstrations the learned methods train on: all, or no_contact (without the "
        "pedestrians whose own motion touches another disc, the ground truth's collisions; their episodes leave the "
        "agent's training set too); a method with its own choice keeps it (irl_risk_ttc_nc: no_contact)")
    pool_sample: int | None = Field(
        None, ge=1, le=MAX_PEDS, description="null: every training pedestrian in every iteration (the paper). N: "
        "a training pool's cost fixed at N pedestrians: the policy solver runs N lock-step episode slots cycling "
        "over the pool in an order drawn by the seed, and each iteration's greedy (SVF) rollout and the "
        "demonstrations it is compared with are N pedestrians drawn afresh by the seed; a pool of at most N "
        "pedestrians trains exactly as with null, 1 .. 1e6")
    select_by: Literal["svf_diff", "goal_rate"] = Field(
        "svf_diff", description="checkpoint kept per seed of irl_* and rl_risk: smallest SVF difference (paper Sec. "
        "V-B) or highest training goal rate of the greedy SVF rollout (ties: smaller SVF difference); bc_*, gail_* "
        "and airl_* keep theirs (socialnav.methods: lowest held-out loss, highest training goal rate), as does "
        "irl_risk_ttc_nc (goal_rate)")


class RunnerConfig(Section):
    """How ``socialnav repro`` runs the stale stages of dvc.yaml (``make repro``); no stage reads it."""

    executor: Literal["local", "ray"] = Field("local", description="local: worker processes on this machine; "
                                              "ray: one task per stage on an existing Ray cluster")
    workers: int | None = Field(None, ge=1, le=1024, description="local worker processes (null: every core)")
    ray_address: str | None = Field(None, max_length=4096, description="Ray cluster address for executor ray "
                                    "(null: $RAY_ADDRESS)")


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


class BaselinesConfig(Section):
    potential_field: PotentialFieldConfig = Field(default_factory=PotentialFieldConfig)
    social_force: SocialForceConfig = Field(default_factory=SocialForceConfig)
    orca: OrcaConfig = Field(default_factory=OrcaConfig)


Crowd = Literal["replay", "reactive"]   # eval.crowd's choices (docs/method.md §6 "Reactive crowd")
DEFAULT_COMPARE_CROWDS: tuple[Crowd, ...] = ("reactive",)
CROWDS: tuple[str, ...] = get_args(Crowd)


class EvalConfig(Section):
    """Evaluation (docs/method.md §6)."""

    def scenes_of(self, dataset: str) -> list[str]:
        """The scenes pooled in ``dataset``; InputError naming the datasets of eval.datasets otherwise."""
        if dataset not in self.datasets:
            from socialnav.errors import InputError, shown

            raise InputError(f"unknown dataset {shown(dataset, 80)}; eval.datasets has {shown(sorted(self.datasets))}")
        return list(self.datasets[dataset])

    datasets: dict[DatasetName, Annotated[list[SceneName], Field(max_length=MAX_LIST)]] = Field(
        default_factory=lambda: {
            "students001": ["students001"],
            "zara": ["crowds_zara01", "crowds_zara02", "crowds_zara03"],
            "students003": ["students003"],
        },
        max_length=MAX_LIST,
        description="evaluation dataset -> scenes pooled in it; names: NAME_PATTERN (a dataset is a dvc.yaml "
        "stage and a folder)",
    )
    baselines: BaselineNames = Field(default_factory=lambda: list(DEFAULT_BASELINES), max_length=MAX_LIST,
                                 description="baseline controllers to evaluate (learned methods: train.methods)")
    drift_segments: Annotated[list[Annotated[int, Field(ge=1, le=MAX_SEGMENT_FRAMES)]],
                              AfterValidator(_unique("drift segment"))] = Field(
        default_factory=lambda: [10, 25, 50, 100, 200], min_length=1, max_length=MAX_SEGMENTS,
        description="drift segment lengths S_T, frames: 1 .. 32 distinct lengths, each 1 .. 10000 (one drift "
        "rollout of every episode each)")
    intimate: float = Field(0.45, gt=0, le=100.0, description="intimate-space radius, m (<= 100)")
    personal: float = Field(1.2, gt=0, le=100.0, description="personal-space radius, m (<= 100)")
    bootstrap: int = Field(1000, ge=10, le=MAX_BOOTSTRAP, description="bootstrap resamples over episodes, "
                           "10 .. 100000 (time grows with resamples x episodes)")
    confidence: float = Field(0.95, gt=0, lt=1)
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="evaluate only the first N pedestrians per "
                                 "scene, 1 .. 1e6")
    # The crowd of the evaluation episodes (docs/method.md §6 "Reactive crowd"; socialnav.env.crowd). Training replays.
    crowd: Crowd = Field("replay", description="replay: the pedestrians follow the data "
                                                 "(the paper's protocol); reactive: they step round the agent")
    crowd_reaction_distance: float = Field(2.0, gt=0, le=100.0, description="reactive: a pedestrian farther than "
                                           "this from the agent follows its recording, m (<= 100)")
    crowd_rejoin_time: float = Field(1.0, gt=0, le=100.0, description="reactive: time constant of a pedestrian's "
                                     "return to its recorded path, s (<= 100)")
    compare_crowds: Annotated[list[Crowd], AfterValidator(_unique("crowd"))] = Field(
        default_factory=lambda: list(DEFAULT_COMPARE_CROWDS), max_length=2,
        description="crowds every method is evaluated against besides eval.crowd (stages compare_learned, "
        "compare_baseline: outcomes only, no drift, ADE/FDE or recordings); the report sets the protocols side by "
        "side. [] : none")

    @model_validator(mode="after")
    def _other_crowds(self) -> EvalConfig:
        if self.crowd in self.compare_crowds:
            raise ValueError(f"compare_crowds: {self.crowd!r} is eval.crowd itself (the main evaluation); list only "
                             "the other crowds, or []")
        return self

    @field_validator("datasets")
    @classmethod
    def _scenes(cls, v: dict[str, list[str]]) -> dict[str, list[str]]:
        for name, scenes in v.items():
            if not scenes or len(set(scenes)) != len(scenes):
                raise ValueError(f"dataset {name!r}: expected distinct scenes, got {_short(scenes)}")
        return v


# The five-scene ETH/UCY leave-one-out split of the trajectory literature (Alahi et al. 2016, Gupta et al.'s
# Social GAN 2018; docs/benchmark.md): each fold tests on one scene group and trains on the other four, plus
# uni_examples and crowds_zara03, which Social GAN's split uses for training only.
BENCHMARK_TEST = {
    "eth": ["seq_eth"],
    "hotel": ["seq_hotel"],
    "univ": ["students001", "students003"],
    "zara1": ["crowds_zara01"],
    "zara2": ["crowds_zara02"],
}
BENCHMARK_TRAIN_ONLY = ["uni_examples", "crowds_zara03"]
# A fold name is a scene name without '-': dvc.yaml's stage addresses join a fold and a method with it.
FOLD_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.]{0,63}"
FOLD_RULE = ("1-64 letters, digits, '_', '.', starting with a letter or digit, no '-' (it joins a fold and a method in "
             "a DVC stage's address) and no '..'")
FoldName = Annotated[str, AfterValidator(lambda v: check_name(v, "fold", FOLD_PATTERN, FOLD_RULE))]


def literature_folds() -> dict[str, Fold]:
    """The default ``benchmark.folds``: :data:`BENCHMARK_TEST`, each trained on every other fold's test scenes
    plus :data:`BENCHMARK_TRAIN_ONLY`."""
    every = [s for scenes in BENCHMARK_TEST.values() for s in scenes]
    return {name: Fold(test=list(test), train=[s for s in every if s not in test] + BENCHMARK_TRAIN_ONLY)
            for name, test in BENCHMARK_TEST.items()}


class Fold(Section):
    """One benchmark fold: the scenes it tests on (pooled into one evaluation dataset named after the fold) and
    the scenes whose demonstrations its learned methods train on (pooled)."""

    test: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        ..., min_length=1, max_length=MAX_LIST, description="scenes evaluated (pooled)")
    train: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        ..., min_length=1, max_length=MAX_LIST, description="training scenes (demonstrations pooled)")

    @model_validator(mode="after")
    def _disjoint(self) -> Fold:
        both = [s for s in self.test if s in self.train]
        if both:
            raise ValueError(f"scene(s) {_short(both)} both in test and in train: a fold never trains on what it "
                             "tests")
        return self


class BenchmarkConfig(Section):
    """The leave-one-out benchmark (``make benchmark``; docs/benchmark.md): every fold's learned methods trained on
    its training scenes and evaluated, with every baseline, on its test scenes. A fold's runs are the main
    pipeline's with ``train.scenes`` = the fold's ``train``, ``train.methods`` / ``train.seeds`` /
    ``train.pool_sample`` = this section's, and one evaluation dataset, the fold's ``test`` (:meth:`Params.fold`)."""

    folds: dict[FoldName, Fold] = Field(
        default_factory=literature_folds, min_length=1, max_length=MAX_LIST,
        description="fold name -> {test, train} scenes; names: NAME_PATTERN without '-' (a fold is part of a dvc.yaml "
        "stage address); the default is the literature's five folds")
    methods: LearnedNames = Field(default_factory=lambda: list(BENCHMARK_LEARNED), max_length=MAX_LIST,
                               description="learned methods trained and evaluated per fold")
    baselines: BaselineNames = Field(default_factory=lambda: list(DEFAULT_BASELINES), max_length=MAX_LIST,
                                 description="baselines evaluated per fold")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] = Field(
        default_factory=lambda: [0, 1, 2, 3, 4], min_length=1, max_length=MAX_SEEDS,
        description="seeds per fold and learned method, 1 .. 64 distinct (5 by default: with 3, a t interval over "
        "the seeds is wide and a resampled one too narrow)")
    pool_sample: int | None = Field(430, ge=1, le=MAX_PEDS, description="train.pool_sample of the folds' runs: "
                                    "an iteration costs what one of N pedestrians does, whatever the pool (430: "
                                    "students003's pedestrians, the main run's); null: every pedestrian")
    budget: dict[str, Annotated[int, Field(ge=1, le=MAX_ITERATIONS)]] = Field(
        default_factory=dict, max_length=len(BUDGET_SECTIONS),
        description="trainer section -> its budget in the folds' runs (irl: irl.iterations, for irl_* and rl_risk; "
        "gail / airl: their iterations; bc: bc.epochs), 1 .. 10000; a section not named keeps the main run's (the "
        "default: every one). A smaller budget is a quick run of the whole benchmark, not its numbers: "
        "docs/benchmark.md#cost measures what it costs")
    updates_per_iter: dict[str, Annotated[int, Field(ge=1, le=MAX_UPDATES)]] = Field(
        default_factory=dict, max_length=len(UPDATE_SECTIONS),
        description="trainer section -> its rl_updates_per_iter in the folds' runs (irl: for irl_* and rl_risk; "
        "gail; airl), 1 .. 100000; a section not named keeps the main run's (the default: every one). With "
        "benchmark.budget it shapes a shorter run (profiles/benchmark_hour.yaml: fewer iterations of more policy "
        "updates each, docs/benchmark.md#the-benchmark-in-an-hour)")
    reference: Annotated[str, _name("method")] = Field(
        "irl_risk", description="the method every other is compared with, episode by episode (McNemar, Wilcoxon, "
        "Holm); one of benchmark.methods")

    @field_validator("budget", "updates_per_iter")
    @classmethod
    def _trainer_sections(cls, value: dict[str, int], info: ValidationInfo) -> dict[str, int]:
        keys = BUDGET_SECTIONS if info.field_name == "budget" else dict.fromkeys(UPDATE_SECTIONS, "rl_updates_per_iter")
        unknown = [k for k in value if k not in keys]
        if unknown:
            raise ValueError(f"unknown trainer section(s) {_short(unknown)}; expected some of {_short(list(keys))} "
                             f"(each one's {info.field_name}: {', '.join(f'{k}.{v}' for k, v in keys.items())})")
        return value

    @model_validator(mode="after")
    def _one_fold_per_scene(self) -> BenchmarkConfig:
        """The paired tests and the five-fold means read each scene's episodes once: no scene is tested twice."""
        seen: dict[str, str] = {}
        for name, fold in self.folds.items():
            for scene in fold.test:
                if scene in seen:
                    raise ValueError(f"folds: scene {scene!r} is tested by both fold {seen[scene]!r} and fold "
                                     f"{name!r}; each scene is tested by one fold at most")
                seen[scene] = name
        return self

    @model_validator(mode="after")
    def _reference(self) -> BenchmarkConfig:
        if self.methods and self.reference not in self.methods:
            raise ValueError(f"reference: {self.reference!r} is not in benchmark.methods {_short(self.methods)}")
        return self


class RecordConfig(Section):
    """Which evaluated episodes get a Rerun recording."""

    episodes: Literal["all", "sample", "none"] = Field(
        "all", description="all: every evaluated episode (every method, dataset and seed; the crowd is in one "
        "scene layer per scene, so each file holds only its episode); sample: the first per_dataset episodes "
        "of the dataset plus up to per_dataset collided episodes from anywhere in it (best seed); none")
    per_dataset: int = Field(20, ge=0, le=MAX_PEDS, description="episodes recorded per method and dataset with "
                             "'sample', 0 .. 1e6")
    methods: Annotated[list[Annotated[str, _name("method")]], _methods("method", learned=None)] | None = Field(
        None, max_length=MAX_LIST, description="record only these methods (null: all evaluated)")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] | None = Field(
        None, max_length=MAX_SEEDS, description="with all: record the episodes of only these seeds of the learned "
        "methods (null: every seed; baselines have seed 0 and are always recorded). For many seeds: every "
        "pedestrian's episode is still recorded for these, the others' are in episodes.parquet")


class ReportConfig(Section):
    confidence: float = Field(0.95, gt=0, lt=1)
    recordings_per_kind: int = Field(3, ge=0, le=1000, description="recordings linked per kind (collisions, drift, "
                                     "successes), 0 .. 1000")


class Params(Section):
    """The whole params.yaml."""

    data: DataConfig = Field(default_factory=DataConfig)
    env: EnvConfig = Field(default_factory=EnvConfig)
    features: FeaturesConfig = Field(default_factory=FeaturesConfig)
    irl: IrlConfig = Field(default_factory=IrlConfig)
    rl: RlConfig = Field(default_factory=RlConfig)
    bc: BcConfig = Field(default_factory=BcConfig)
    gail: GailConfig = Field(default_factory=GailConfig)
    airl: AirlConfig = Field(default_factory=AirlConfig)
    train: TrainConfig = Field(default_factory=TrainConfig)
    baselines: BaselinesConfig = Field(default_factory=BaselinesConfig)
    eval: EvalConfig = Field(default_factory=EvalConfig)
    record: RecordConfig = Field(default_factory=RecordConfig)
    report: ReportConfig = Field(default_factory=ReportConfig)
    benchmark: BenchmarkConfig = Field(default_factory=BenchmarkConfig)
    runner: RunnerConfig = Field(default_factory=RunnerConfig)

    @model_validator(mode="after")
    def _registered(self) -> Params:
        """Every scene named outside ``data.scenes`` is registered there; training scenes have features."""
        known = list(self.data.scenes)
        uses = [("features.scenes", self.features.scenes), ("train.scenes", self.train.scenes)]
        uses += [(f"eval.datasets.{name}", scenes) for name, scenes in self.eval.datasets.items()]
        for key, names in uses:
            unknown = [n for n in names if n not in self.data.scenes]
            if unknown:
                raise ValueError(f"{key}: scene(s) {_short(unknown)} not registered in data.scenes (registered: "
                                 f"{_short(known)})")
        self._check_training(("train.scenes", self.train.scenes), ("train.methods", self.train.methods))
        return self

    def _check_training(self, scenes: tuple[str, list[str]], methods: tuple[str, list[str]]) -> None:
        """The ``(key, scenes)`` have expert features (features.scenes) and the ``(key, methods)`` their feature
        sets; ValueError naming the key otherwise."""
        key, names = scenes
        missing = [n for n in names if n not in self.features.scenes]
        if missing:
            raise ValueError(f"{key}: {missing} must also be in features.scenes (their expert features are the "
                             "demonstrations)")
        key, learned = methods
        without = {m: feature_set_of(m) for m in learned if feature_set_of(m) not in self.features.sets}
        if without:
            raise ValueError(f"{key}: {sorted(without)} read feature set(s) {sorted(set(without.values()))} "
                             f"that features.sets ({self.features.sets}) does not compute")

    def check_fold(self, name: str) -> None:
        """Benchmark fold ``name`` can run: its scenes registered, its training scenes with expert features, the
        benchmark's methods with their feature sets. Checked where a fold's stage starts (:meth:`fold`), not when
        the file loads, so a params file that trims the registry for the main run needs no benchmark of its own;
        InputError naming the key."""
        from socialnav.errors import InputError

        fold = self.benchmark.folds[name]
        for part in ("test", "train"):
            unknown = [n for n in getattr(fold, part) if n not in self.data.scenes]
            if unknown:
                raise InputError(f"benchmark.folds.{name}.{part}: scene(s) {_short(unknown)} not registered in "
                                 f"data.scenes (registered: {_short(list(self.data.scenes))})")
        try:
            self._check_training((f"benchmark.folds.{name}.train", fold.train),
                                 ("benchmark.methods", self.benchmark.methods))
        except ValueError as e:
            raise InputError(str(e)) from None

    def check_benchmark(self) -> None:
        """Every benchmark fold can run (:meth:`check_fold`): what `socialnav validate` checks, since dvc.yaml holds
        the benchmark's stages beside the main run's. InputError naming the first fold's key that cannot."""
        for name in self.benchmark.folds:
            self.check_fold(name)

    def fold(self, name: str) -> Params:
        """The params of benchmark fold ``name``: these, with ``train.scenes`` = the fold's training scenes,
        ``train.methods``, ``train.seeds`` and ``train.pool_sample`` = ``benchmark``'s, each trainer section's budget
        key (its iterations or epochs) = ``benchmark.budget``'s where it names the section, each one's
        ``rl_updates_per_iter`` = ``benchmark.updates_per_iter``'s where it names the section, and one evaluation
        dataset, ``name``, pooling the fold's test scenes, evaluated against ``benchmark.baselines`` without drift (its
        cost; so without ADE/FDE either). Every stage of a fold runs the main pipeline's code on these. InputError
        naming the folds for an unknown one, and :meth:`check_fold`'s for a fold that cannot run."""
        if name not in self.benchmark.folds:
            from socialnav.errors import InputError, shown

            raise InputError(f"unknown benchmark fold {shown(name, 80)}; benchmark.folds has "
                             f"{shown(sorted(self.benchmark.folds))}")
        self.check_fold(name)
        fold, bench = self.benchmark.folds[name], self.benchmark
        train = self.train.model_copy(update={"scenes": list(fold.train), "methods": list(bench.methods),
                                              "seeds": list(bench.seeds), "pool_sample": bench.pool_sample})
        changes: dict[str, dict[str, int]] = {}
        for section, value in bench.budget.items():
            changes.setdefault(section, {})[BUDGET_SECTIONS[section]] = value
        for section, value in bench.updates_per_iter.items():
            changes.setdefault(section, {})["rl_updates_per_iter"] = value
        budgets = {section: getattr(self, section).model_copy(update=update) for section, update in changes.items()}
        # No drift segments: a fold's evaluation skips drift and, with it, ADE/FDE (outcomes and per-episode metrics).
        evaluation = self.eval.model_copy(update={"datasets": {name: list(fold.test)},
                                                  "baselines": list(bench.baselines), "drift_segments": []})
        return self.model_copy(update={"train": train, "eval": evaluation, **budgets})
