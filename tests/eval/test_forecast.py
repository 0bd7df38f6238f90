"""ADE/FDE at 4.8 s against the replaced human (socialnav.eval.rollout.forecast): windows and known answers."""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import Params
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams
from socialnav.eval.rollout import forecast, forecast_windows

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, fps=25.0)


def test_forecast_windows_follow_the_observed_samples_and_do_not_overlap():
    # 2.5 Hz at 25 fps: a sample every 10 frames; 8 observed samples (80 frames), then windows of 120 frames.
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 321), straight_track((0, 2), (1, 0), 200),
                               straight_track((0, 4), (1, 0), 201)], [5, 0, 0])
    episode, start = forecast_windows(scene, np.array([0, 1, 2]), every=10)
    assert episode.tolist() == [0, 0, 2] and start.tolist() == [85, 205, 80]   # 199 − 80 < 120: none for column 1


def test_forecast_of_a_straight_walker():
    # Keep course follows a constant-velocity pedestrian exactly; an agent that cannot move falls behind by
    # 0.4 m per sample at 1 m/s: ADE = 0.4 · (1 + … + 12) / 12 = 2.6 m, FDE = 4.8 m.
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 400), np.tile([[5.0, 5.0]], (400, 1))])
    kc = forecast(scene, np.array([0]), make_controller("keep_course", ENV, PARAMS.baselines, PARAMS.features), ENV)
    assert kc.windows.tolist() == [2] and kc.ade[0] == pytest.approx(0.0, abs=1e-5)
    assert kc.fde[0] == pytest.approx(0.0, abs=1e-5)
    env_rest = EnvParams.from_config(PARAMS.env, fps=25.0, v_max=1e-9)
    still = forecast(scene, np.array([0, 1]), make_controller("keep_course", env_rest, PARAMS.baselines,
                                                              PARAMS.features), env_rest)
    assert still.ade[0] == pytest.approx(2.6, abs=1e-4) and still.fde[0] == pytest.approx(4.8, abs=1e-4)
    assert still.windows.tolist() == [2, 2] and still.ade[1] == pytest.approx(0.0, abs=1e-6)   # column 1 stands


def test_ground_truth_forecasts_itself(real_scene_factory):
    scene = real_scene_factory("crowds_zara02")
    cols = np.arange(12)
    gt = make_controller("ground_truth", ENV, PARAMS.baselines, PARAMS.features)
    f = forecast(scene, cols, gt, ENV)
    ok = f.windows > 0
    assert ok.any()
    np.testing.assert_allclose(f.ade[ok], 0.0, atol=1e-6)
    np.testing.assert_allclose(f.fde[ok], 0.0, atol=1e-6)
    assert np.isnan(f.ade[~ok]).all() and np.isnan(f.fde[~ok]).all()


def test_forecast_needs_whole_frames_per_sample():
    scene = scene_from_tracks([straight_track((0, 0), (1, 0), 400)], fps=24.0)
    with pytest.raises(ValueError, match="no whole number of frames per 2.5 Hz sample"):
        forecast(scene, np.array([0]), make_controller("keep_course", ENV, PARAMS.baselines, PARAMS.features), ENV)
