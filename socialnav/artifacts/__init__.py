"""The on-disk contracts between stages: one layout, typed readers and writers, no fallbacks.

Every path a stage reads or writes is built here (dvc.yaml spells the same layout and passes
each stage its exact folders)::

    <scenes>/<scene>.parquet, <scene>.json                 ScenesFolder      (parse)
    <features>/<feature_set>/<scene>.npz, summary.json     FeaturesFolder, FeatureSetFolder (features)
    <models>/<method>/seeds/seed_<k>/                      RunFolder         (train, one seed)
        checkpoints/iter_<i>.pt, history.tsv, run.json
    <models>/<method>/selected.json                        Selection         (select)
    <eval>/<method>/<dataset>/episodes.parquet, metrics.json   EvalFolder    (evaluate)
        crowd_<crowd>/episodes.parquet, metrics.json       crowd_folder      (evaluate --crowd: compare_*)
    <recordings>/<method>/<dataset>/index.parquet, *.rrd   RecordingsFolder, build_recordings_index (evaluate, record)
    <recordings>/scenes/<dataset>/<scene>.rrd              scene_layer_path  (record --scene-layer)

Readers validate what they read and raise :class:`~socialnav.errors.InputError` naming the
file (and line or key) and what was expected; writers are atomic (``socialnav.io``). A JSON
artifact is validated by pydantic (as the params are, ``socialnav.config``): its dataclass's field
types say what each key must be (:func:`validate_json`). This module imports no torch and nothing
above ``socialnav.data``: any layer may use it.

The layout is split by stage: ``base`` (file names, the JSON reader and validation), ``scenes``, ``runs``,
``selection``, ``evaluation``, ``recordings``. Every name is importable from ``socialnav.artifacts``.
"""

from __future__ import annotations

from socialnav.artifacts.base import CHECKPOINT_DIR as CHECKPOINT_DIR
from socialnav.artifacts.base import CHECKPOINT_REMEDY as CHECKPOINT_REMEDY
from socialnav.artifacts.base import EPISODES_DIGEST_KEY as EPISODES_DIGEST_KEY
from socialnav.artifacts.base import EPISODES_FILE as EPISODES_FILE
from socialnav.artifacts.base import HISTORY_COLUMNS as HISTORY_COLUMNS
from socialnav.artifacts.base import HISTORY_FILE as HISTORY_FILE
from socialnav.artifacts.base import LOCK_FILE as LOCK_FILE
from socialnav.artifacts.base import METRIC_STATS as METRIC_STATS
from socialnav.artifacts.base import METRICS_FILE as METRICS_FILE
from socialnav.artifacts.base import RECORDINGS_INDEX as RECORDINGS_INDEX
from socialnav.artifacts.base import RUN_FILE as RUN_FILE
from socialnav.artifacts.base import SELECT_BY as SELECT_BY
from socialnav.artifacts.base import SELECTION_FILE as SELECTION_FILE
from socialnav.artifacts.base import Number as Number
from socialnav.artifacts.base import Sha256 as Sha256
from socialnav.artifacts.base import expected as expected
from socialnav.artifacts.base import read_json as read_json
from socialnav.artifacts.base import validate_json as validate_json
from socialnav.artifacts.evaluation import EvalFolder as EvalFolder
from socialnav.artifacts.evaluation import EvalMetrics as EvalMetrics
from socialnav.artifacts.evaluation import crowd_folder as crowd_folder
from socialnav.artifacts.evaluation import eval_folder as eval_folder
from socialnav.artifacts.evaluation import evaluate_stage_of as evaluate_stage_of
from socialnav.artifacts.recordings import EPISODE_KEYS as EPISODE_KEYS
from socialnav.artifacts.recordings import RECORDINGS_INDEX_COLUMNS as RECORDINGS_INDEX_COLUMNS
from socialnav.artifacts.recordings import RECORDINGS_INDEX_EXTRA as RECORDINGS_INDEX_EXTRA
from socialnav.artifacts.recordings import SCENE_LAYERS as SCENE_LAYERS
from socialnav.artifacts.recordings import RecordingsFolder as RecordingsFolder
from socialnav.artifacts.recordings import build_recordings_index as build_recordings_index
from socialnav.artifacts.recordings import recordings_folder as recordings_folder
from socialnav.artifacts.recordings import scene_layer_path as scene_layer_path
from socialnav.artifacts.recordings import scene_layers_folder as scene_layers_folder
from socialnav.artifacts.runs import RUN_REMEDY as RUN_REMEDY
from socialnav.artifacts.runs import CheckpointMeta as CheckpointMeta
from socialnav.artifacts.runs import MethodModels as MethodModels
from socialnav.artifacts.runs import RunFolder as RunFolder
from socialnav.artifacts.runs import RunSummary as RunSummary
from socialnav.artifacts.runs import TrainTimings as TrainTimings
from socialnav.artifacts.runs import run_folder as run_folder
from socialnav.artifacts.scenes import FeatureSetFolder as FeatureSetFolder
from socialnav.artifacts.scenes import FeaturesFolder as FeaturesFolder
from socialnav.artifacts.scenes import ScenesFolder as ScenesFolder
from socialnav.artifacts.selection import SeedChoice as SeedChoice
from socialnav.artifacts.selection import Selection as Selection
