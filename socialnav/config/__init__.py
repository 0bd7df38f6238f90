"""Typed configuration: one pydantic model per params.yaml section (the schema).

The sections live in ``base`` (bounds, name rules, :class:`Section`), ``data``, ``world`` (env, features),
``trainers``, ``evaluation`` (baselines, eval), ``benchmark`` and ``params`` (:class:`Params`); the hardened YAML
reader and :func:`load_params` in ``reader``, the run identity (budget, fingerprint, params hash) in ``identity``.
Every name is importable from ``socialnav.config``. The comment-keeping params.yaml writer, which no stage runs, is
:mod:`socialnav.params_edit`.

This module is the single source of truth for every default (their meaning: docs/method.md).
Every model forbids unknown keys, so a misspelt key in params.yaml fails with its
name, and every numeric field carries its unit and its admissible range.
Angles are degrees here (as in params.yaml) and radians everywhere in the code.
"""

from __future__ import annotations

from socialnav.config.base import BASELINE_METHODS as BASELINE_METHODS
from socialnav.config.base import BUDGET_SECTIONS as BUDGET_SECTIONS
from socialnav.config.base import MAX_BATCH as MAX_BATCH
from socialnav.config.base import MAX_BOOTSTRAP as MAX_BOOTSTRAP
from socialnav.config.base import MAX_COUNT_CAP as MAX_COUNT_CAP
from socialnav.config.base import MAX_FLOAT as MAX_FLOAT
from socialnav.config.base import MAX_FPS as MAX_FPS
from socialnav.config.base import MAX_HIDDEN as MAX_HIDDEN
from socialnav.config.base import MAX_ITERATIONS as MAX_ITERATIONS
from socialnav.config.base import MAX_LIST as MAX_LIST
from socialnav.config.base import MAX_LR as MAX_LR
from socialnav.config.base import MAX_PEDS as MAX_PEDS
from socialnav.config.base import MAX_ROLLOUTS as MAX_ROLLOUTS
from socialnav.config.base import MAX_SEED as MAX_SEED
from socialnav.config.base import MAX_SEEDS as MAX_SEEDS
from socialnav.config.base import MAX_SEGMENT_FRAMES as MAX_SEGMENT_FRAMES
from socialnav.config.base import MAX_SEGMENTS as MAX_SEGMENTS
from socialnav.config.base import MAX_STEPS as MAX_STEPS
from socialnav.config.base import MAX_UPDATES as MAX_UPDATES
from socialnav.config.base import MAX_WEIGHT as MAX_WEIGHT
from socialnav.config.base import METHODS as METHODS
from socialnav.config.base import NAME_PATTERN as NAME_PATTERN
from socialnav.config.base import NAME_RULE as NAME_RULE
from socialnav.config.base import BaselineNames as BaselineNames
from socialnav.config.base import DatasetName as DatasetName
from socialnav.config.base import FeatureSetNames as FeatureSetNames
from socialnav.config.base import LearnedNames as LearnedNames
from socialnav.config.base import SceneName as SceneName
from socialnav.config.base import Section as Section
from socialnav.config.base import check_name as check_name
from socialnav.config.base import feature_set_of as feature_set_of
from socialnav.config.benchmark import BENCHMARK_TEST as BENCHMARK_TEST
from socialnav.config.benchmark import BENCHMARK_TRAIN_ONLY as BENCHMARK_TRAIN_ONLY
from socialnav.config.benchmark import FOLD_PATTERN as FOLD_PATTERN
from socialnav.config.benchmark import FOLD_RULE as FOLD_RULE
from socialnav.config.benchmark import UPDATE_SECTIONS as UPDATE_SECTIONS
from socialnav.config.benchmark import BenchmarkConfig as BenchmarkConfig
from socialnav.config.benchmark import Fold as Fold
from socialnav.config.benchmark import FoldName as FoldName
from socialnav.config.benchmark import literature_folds as literature_folds
from socialnav.config.data import ETH_PINS as ETH_PINS
from socialnav.config.data import ETH_SCENES as ETH_SCENES
from socialnav.config.data import OPENTRAJ_ETH_URL as OPENTRAJ_ETH_URL
from socialnav.config.data import OPENTRAJ_URL as OPENTRAJ_URL
from socialnav.config.data import SCENE_FORMATS as SCENE_FORMATS
from socialnav.config.data import UCY_PINS as UCY_PINS
from socialnav.config.data import UCY_SCENES as UCY_SCENES
from socialnav.config.data import DataConfig as DataConfig
from socialnav.config.data import PixelToMetre as PixelToMetre
from socialnav.config.data import SceneSource as SceneSource
from socialnav.config.data import default_registry as default_registry
from socialnav.config.data import eth_registry as eth_registry
from socialnav.config.data import ucy_registry as ucy_registry
from socialnav.config.evaluation import CROWDS as CROWDS
from socialnav.config.evaluation import DEFAULT_COMPARE_CROWDS as DEFAULT_COMPARE_CROWDS
from socialnav.config.evaluation import BaselinesConfig as BaselinesConfig
from socialnav.config.evaluation import Crowd as Crowd
from socialnav.config.evaluation import EvalConfig as EvalConfig
from socialnav.config.evaluation import controller_sections as controller_sections
from socialnav.config.identity import RUN_LAYOUT as RUN_LAYOUT
from socialnav.config.identity import TRAIN_RUN_KEYS as TRAIN_RUN_KEYS
from socialnav.config.identity import iterations_of as iterations_of
from socialnav.config.identity import params_hash as params_hash
from socialnav.config.identity import run_fingerprint as run_fingerprint
from socialnav.config.identity import train_run_keys as train_run_keys
from socialnav.config.identity import trainer_of as trainer_of
from socialnav.config.identity import trainer_section as trainer_section
from socialnav.config.params import Params as Params
from socialnav.config.params import RecordConfig as RecordConfig
from socialnav.config.params import ReportConfig as ReportConfig
from socialnav.config.params import RunnerConfig as RunnerConfig
from socialnav.config.reader import MAX_ERRORS as MAX_ERRORS
from socialnav.config.reader import MAX_LINE as MAX_LINE
from socialnav.config.reader import MAX_PARAMS_BYTES as MAX_PARAMS_BYTES
from socialnav.config.reader import MAX_YAML_VALUES as MAX_YAML_VALUES
from socialnav.config.reader import ConfigError as ConfigError
from socialnav.config.reader import load_params as load_params
from socialnav.config.reader import parse_yaml as parse_yaml
from socialnav.config.reader import read_yaml as read_yaml
from socialnav.config.reader import validation_message as validation_message
from socialnav.config.trainers import TrainConfig as TrainConfig
from socialnav.config.world import EnvConfig as EnvConfig
from socialnav.config.world import FeaturesConfig as FeaturesConfig
from socialnav.control.params import OrcaConfig as OrcaConfig
from socialnav.control.params import PotentialFieldConfig as PotentialFieldConfig
from socialnav.control.params import SocialForceConfig as SocialForceConfig
from socialnav.il.params import AdversarialConfig as AdversarialConfig
from socialnav.il.params import AirlConfig as AirlConfig
from socialnav.il.params import BcConfig as BcConfig
from socialnav.il.params import GailConfig as GailConfig
from socialnav.irl.params import IrlConfig as IrlConfig
from socialnav.methods import FEATURE_SETS as FEATURE_SETS
from socialnav.rl.params import RlConfig as RlConfig
