"""Regression guard: a tiny fixed training run whose outputs are pinned by digest.

Training is deterministic (same params and seed → the same bytes), so any change that moves a random
draw, a rollout order or a float operation of training shows up here. Such a change is a decision:
update the digest in the same commit and say why in its message (and rerun what it moves).
"""

from __future__ import annotations

import hashlib

import pytest

from pipeline import train as stage
from socialnav import floatpath
from socialnav.artifacts import RunFolder
from socialnav.config import Params
from tests.support import write_stage_inputs

PARAMS = {
    "train": {"max_peds": 24, "seeds": [0]},
    "irl": {"iterations": 2, "rl_updates_per_iter": 3, "reward_hidden": 32, "reward_lr": 0.05},
    "rl": {"hidden": 32, "n_steps": 4},
}
# sha256 of history.tsv and every checkpoint (in iteration order) of each tiny run. History of these digests (each
# move with its reason; the trained weights, rows and draws were bit-identical through all of them):
# - a24a8a1b / 6372005e: first pinned;
# - issue 22: the history's solver_* column names and the fingerprint's layout version;
# - issue 23: the run fingerprint each checkpoint stores also holds train.num_threads;
# - issue 21: env.decide_on became any_change by default; these two runs pin interval (their digests did not
#   move) and a third, irl_risk on the event rule, is pinned beside them;
# - issue 27: the portable CPU float path (socialnav.floatpath: ATen avx2, MKL COMPATIBLE, numpy's AVX2 loops) is
#   the default. The earlier digests were this machine's native AVX-512 kernels, and another AVX-512 machine (an
#   AMD EPYC) gave others; these hold on every x86-64 machine with AVX2. Native digests are not pinned (the test
#   skips under SOCIALNAV_FLOAT_PATH=native);
# - issue 28: checkpoint format 2 (the solver's state under "solver", not "a2c") and run layout 3 (the fingerprint
#   leaves out features.sets and features.scenes). history.tsv and every tensor are the issue-27 digests' (checked
#   file by file); only the key name and the stored fingerprint moved. Issue 27's portable digests were
#   0d1ea41eb925…, 2c056c94676f…, bfb8f355ab95… (these three runs, in this order);
# - 2026-12-23: the portable path's bytes are not the same on every x86-64 CPU. An AMD EPYC (Zen 3, AVX2 only) gives
#   other digests than the Intel Xeon (AVX-512) that pinned the first ones, deterministically (two runs agree), and no
#   setting of MKL's branch, OpenBLAS's core type or numpy's loops there gave the Xeon's. So each processor class
#   (socialnav.floatpath.cpu_class) that has run them has its own pin; a class not listed checks that two runs give
#   the same bytes and skips the pin, printing the digest to add.
# - 2026-12-24: an AMD EPYC of family 26 (Zen 5, AVX-512: class AuthenticAMD/avx512) gives the Zen 3 machine's
#   digests, twice each, so the AMD pins are its too: on the portable path the vendor moves the bytes, not the
#   vector width.
# - issue 48: MKL's code path is its AVX2 branch (socialnav.floatpath, MKL_CBWR=AVX2, about 3x faster matrix
#   products here than COMPATIBLE), which moved all three digests. The compiled kernels of the decision step
#   (socialnav.env.kernels) moved none: with MKL_CBWR=COMPATIBLE they gave the earlier AMD digests, all three.
#   Only AuthenticAMD/avx512 (a Zen 5 EPYC) has been measured on the new path; the Intel and Zen 3 pins are
#   dropped, not guessed: those classes check that two runs agree and print the digest to pin.
# - issue 48, second step: the networks run once per distinct state vector (policy and reward, rollout and update;
#   socialnav.features.core.distinct_index), so the update's gradient sums its rows in another order; and actions are
#   sampled from each distinct row's CDF (kernels.sample_rows: the same draws and CDF sums as before). Moved all three
#   (the earlier ones, in the order below: a7deb87c62eb…, 81ea7edcb035…, 728b121f891c…).
AMD_AVX512 = "AuthenticAMD/avx512"
DIGESTS: dict[tuple[str, str], dict[str, str]] = {
    ("irl_risk", "interval"): {AMD_AVX512: "24504481ed55f1ee461c377f1c2399b2c00e6c904137d1d9d57081b6a32e8d83"},
    ("rl_risk", "interval"): {AMD_AVX512: "c00699decbc6378a2580697e1ac009c5c9c7898a8b381473c73ef38b53be085f"},
    ("irl_risk", "any_change"): {AMD_AVX512: "7130802d299519611aa4c1ec206f14434f84134e5f25fa6614e7e1a4bba23b08"},
}


def run_digest(run: RunFolder) -> str:
    h = hashlib.sha256(run.history_path.read_bytes())
    for path in run.checkpoints().values():
        h.update(path.read_bytes())
    return h.hexdigest()


@pytest.mark.skipif(floatpath.mode() != "portable" or not floatpath.applies(),
                    reason="the digests are the portable float path's (x86-64 with AVX2)")
@pytest.mark.parametrize(("method", "decide_on"), sorted(DIGESTS))
def test_a_tiny_training_run_is_bit_for_bit_what_it_was(tmp_path, mirror, method, decide_on):
    from socialnav.data.vsp import load_vsp_scene

    params = Params.model_validate({**PARAMS, "env": {"decide_on": decide_on}})
    write_stage_inputs(tmp_path, load_vsp_scene(mirror / "students003.vsp", "students003", params.data).scene,
                       params, 24)
    stage.run(params, method, 0, tmp_path / "scenes", tmp_path / "features", tmp_path / "run")
    got = run_digest(RunFolder(tmp_path / "run"))
    pinned = DIGESTS[method, decide_on].get(floatpath.cpu_class())
    if pinned is None:             # a processor class never measured: deterministic at least, then say what to pin
        stage.run(params, method, 0, tmp_path / "scenes", tmp_path / "features", tmp_path / "again")
        assert run_digest(RunFolder(tmp_path / "again")) == got
        pytest.skip(f"no digest pinned for {floatpath.cpu_class()}: this run's is {got} (two runs agree)")
    assert got == pinned
