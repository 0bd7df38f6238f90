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
# - issue 48, second step: the networks run once per distinct state vector (the policy once per distinct state of a
#   rollout, the update's loss on those rows, the reward once per state met since its last update; RowTable in
#   socialnav.features.core), so the update's gradient sums its rows in another order and the nets see other
#   batches; actions are drawn from each distinct state's CDF (kernels.sample_rows: the same uniforms, and the CDF
#   summed as np.cumsum sums it). Moved all three (the earlier ones, in the order below: a7deb87c62eb…,
#   81ea7edcb035…, 728b121f891c…).
AMD_AVX512 = "AuthenticAMD/avx512"
DIGESTS: dict[tuple[str, str], dict[str, str]] = {
    ("irl_risk", "interval"): {AMD_AVX512: "51744112aa7181da715a455047ad22babb7198047dc300a2f97292810c2a046c"},
    ("rl_risk", "interval"): {AMD_AVX512: "feafe1156fde37f5af2fb7637e756499ab2a192668dcdd64bd597c8eec263ae4"},
    ("irl_risk", "any_change"): {AMD_AVX512: "955f3f59190554008286f0d0a1334e36d7418fd7cf2a9118ce2a2da437b25d0c"},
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
