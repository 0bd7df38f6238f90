"""``train.demonstrations: no_contact``: the demonstrations without the ground truth's own contacts (issue 31).

A pedestrian's demonstration is dropped when its own motion, replayed as the agent among the others, touches another
disc (centre distance below the two radii, 0.24 m by default): exactly the episodes in which the ground_truth baseline
``collided``. Its episode leaves the agent's training set too, so expert and agent SVFs stay over the same starts.
"""

from __future__ import annotations

import numpy as np
import pytest

from socialnav.config import Params, params_hash, run_fingerprint
from socialnav.control.registry import make_controller
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.env.replay import EnvParams, ground_truth_contacts
from socialnav.errors import InputError
from socialnav.eval.metrics import episode_metrics
from socialnav.eval.rollout import rollout_scene
from socialnav.features.core import make_feature_set
from socialnav.runs import load_training_data, without_contacts
from tests.support import expert_of, write_stage_inputs

PARAMS = Params()
ENV = EnvParams.from_config(PARAMS.env, 25.0)


def _crossing_scene():
    """Three walkers, 3 s each: 0 walks +x along y = 0; 1 walks −x along y = 0.2 m, so the two centres pass 0.2 m
    apart (< 0.24: contact); 2 walks +x along y = 5 m, 5 m from both."""
    return scene_from_tracks([straight_track((0.0, 0.0), (1.0, 0.0), 76),
                              straight_track((3.0, 0.2), (-1.0, 0.0), 76),
                              straight_track((0.0, 5.0), (1.0, 0.0), 76)])


def test_contacts_of_hand_built_walkers():
    scene = _crossing_scene()
    assert ground_truth_contacts(scene, np.array([0, 1, 2]), ENV).tolist() == [True, True, False]
    # 0.3 m apart, the discs (0.12 m each) never touch.
    apart = scene_from_tracks([straight_track((0.0, 0.0), (1.0, 0.0), 76), straight_track((3.0, 0.3), (-1.0, 0.0), 76)])
    assert not ground_truth_contacts(apart, np.array([0, 1]), ENV).any()


def test_contacts_are_the_ground_truth_baselines_collisions(real_scene_factory):
    scene = real_scene_factory("students001")
    cols = np.arange(60)
    traces = rollout_scene(scene, cols, make_controller("ground_truth", ENV, PARAMS.baselines, PARAMS.features), ENV,
                           PARAMS.features, method="ground_truth", seed=0, dataset="students001")
    collided = episode_metrics(traces, 1 / 25.0, PARAMS.eval.intimate, PARAMS.eval.personal)["collided"].to_numpy()
    touched = ground_truth_contacts(scene, cols, ENV)
    assert 0 < touched.sum() < cols.size                   # both kinds occur among these 60
    np.testing.assert_array_equal(touched, collided)


def test_only_keeps_the_chosen_demonstrations_as_if_computed_alone():
    scene = _crossing_scene()
    fs = make_feature_set("risk", PARAMS.features, ENV)
    full = expert_of(scene, ENV, fs, np.array([0, 1, 2]))
    kept = full.only(np.array([True, False, True]))
    alone = expert_of(scene, ENV, fs, np.array([0, 2]))
    assert kept.cols.tolist() == [0, 2] and kept.ped_ids.tolist() == [1, 3]
    for name in ("states", "weights", "episode", "t", "offsets", "horizon", "reason", "steps", "actions"):
        np.testing.assert_array_equal(getattr(kept.trajectories, name), getattr(alone.trajectories, name), name)
    np.testing.assert_array_equal(kept.svf.states, alone.svf.states)
    np.testing.assert_allclose(kept.svf.mass, alone.svf.mass)
    with pytest.raises(ValueError, match="one flag per pedestrian"):
        full.only(np.array([True, False]))


def test_no_contact_training_data_drops_them_and_says_how_many(tmp_path, real_scene_factory, capsys):
    scene = real_scene_factory("students003")
    params = Params.model_validate({"train": {"max_peds": 40, "demonstrations": "no_contact"}})
    write_stage_inputs(tmp_path, scene, params, 40)
    everything = Params.model_validate({"train": {"max_peds": 40}})
    _, all_demos = load_training_data(everything, "irl_risk", tmp_path / "scenes", tmp_path / "features")
    _, kept = load_training_data(params, "irl_risk", tmp_path / "scenes", tmp_path / "features")
    touched = ground_truth_contacts(scene, np.arange(40), ENV)
    assert 0 < touched.sum() < 40
    assert kept.cols.tolist() == np.flatnonzero(~touched).tolist()
    assert all_demos.cols.tolist() == list(range(40))
    assert (f"train.demonstrations no_contact: {40 - touched.sum()} of 40 demonstrations of students003 kept "
            f"({touched.sum()} touch another disc)") in capsys.readouterr().err


def test_ablate_chooses_its_demonstrations_as_train_does(real_scene_factory):
    # socialnav ablate computes its demonstrations itself (a variant may change what they depend on), then goes
    # through the same choice as the train stage: a no_contact variant must train on the same pedestrians.
    from socialnav.demos.expert import expert_demonstrations
    from socialnav.runs import chosen_demonstrations

    scene = real_scene_factory("students003")
    params = Params.model_validate({"train": {"max_peds": 40, "demonstrations": "no_contact"}})
    expert = expert_demonstrations(scene, "risk", params.env, params.features).first(40)
    _, kept = chosen_demonstrations(params, "irl_risk", [scene], [expert])
    untouched = np.flatnonzero(~ground_truth_contacts(scene, np.arange(40), ENV)).tolist()
    assert kept.cols.tolist() == untouched
    everything_params = Params.model_validate({"train": {"max_peds": 40}})
    _, everything = chosen_demonstrations(everything_params, "irl_risk", [scene], [expert])
    assert everything is expert
    # A method with its own choice keeps it, whatever train.demonstrations says: irl_risk_ttc_nc trains without
    # contacts under the default `all`, and irl_risk_ttc beside it on every demonstration.
    _, own = chosen_demonstrations(everything_params, "irl_risk_ttc_nc", [scene], [expert])
    assert own.cols.tolist() == untouched
    assert chosen_demonstrations(everything_params, "irl_risk_ttc", [scene], [expert])[1] is expert


def test_a_method_with_its_own_demonstrations_records_them_in_its_run_identity():
    from socialnav.config import train_run_keys

    default, run_wide = Params(), Params.model_validate({"train": {"demonstrations": "no_contact"}})
    # Its runs train on no_contact either way: the same identity, which says so (run.json, method_params).
    assert train_run_keys(default, "irl_risk_ttc_nc")["demonstrations"] == "no_contact"
    assert run_fingerprint(default, "irl_risk_ttc_nc", 0) == run_fingerprint(run_wide, "irl_risk_ttc_nc", 0)
    # Another method follows train.demonstrations: left out at `all` (the runs of earlier commits), in at no_contact.
    assert "demonstrations" not in train_run_keys(default, "irl_risk_ttc")
    assert train_run_keys(run_wide, "irl_risk_ttc")["demonstrations"] == "no_contact"
    assert run_fingerprint(default, "irl_risk_ttc", 0) != run_fingerprint(run_wide, "irl_risk_ttc", 0)


def test_a_scene_where_every_demonstration_touches_is_refused():
    scene = _crossing_scene()
    fs = make_feature_set("risk", PARAMS.features, ENV)
    with pytest.raises(InputError, match="no_contact leaves no demonstration of synthetic .all 2 touch"):
        without_contacts(scene, expert_of(scene, ENV, fs, np.array([0, 1])), ENV)


def test_the_default_keeps_the_fingerprints_and_hash_of_runs_before_the_key():
    # `demonstrations: all` means what every run meant before the key existed: their fingerprints, run.json and the
    # report's params hash stay as they were; no_contact is another run.
    default = Params()
    before = default.model_dump(mode="json", by_alias=True)
    del before["train"]["demonstrations"]
    del before["train"]["pool_sample"]           # added since, left out at its default (null) the same way
    del before["benchmark"]                      # the benchmark report's, not the main run's (its own hash)
    del before["eval"]["compare_crowds"]         # another key added since, left out at its default the same way
    import hashlib
    import json

    assert params_hash(default) == hashlib.sha256(json.dumps(before, sort_keys=True).encode()).hexdigest()[:12]
    other = Params.model_validate({"train": {"demonstrations": "no_contact"}})
    assert run_fingerprint(other, "irl_risk", 0) != run_fingerprint(default, "irl_risk", 0)
    assert params_hash(other) != params_hash(default)
