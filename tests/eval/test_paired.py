"""Paired comparisons (socialnav.eval.paired): pairing rule, and McNemar, Wilcoxon, Holm on hand-worked data."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from socialnav.eval.paired import McNemar, Wilcoxon, holm, mcnemar, pair_episodes, wilcoxon

PEDS = [("s1", 1), ("s1", 2), ("s2", 7)]   # (scene, ped_id)


def episodes(seeds: list[int], value, peds=PEDS) -> pd.DataFrame:
    """One row per (seed, scene, ped_id), ``spl = value(seed, scene, ped_id)``, rows shuffled (not sorted)."""
    rows = [(s, sc, p) for s in seeds for sc, p in peds]
    df = pd.DataFrame(rows, columns=["seed", "scene", "ped_id"]).astype({"seed": np.int64, "ped_id": np.int64})
    df["spl"] = [value(s, sc, p) for s, sc, p in rows]
    df["success"] = df["spl"] > 0.5
    return df.sample(frac=1.0, random_state=0).reset_index(drop=True)


def code(seed: int, scene: str, ped: int) -> float:
    """A value that names its episode: 100·seed + 10·scene number + ped_id."""
    return 100.0 * seed + 10.0 * int(scene[1:]) + ped


# -- pair_episodes ---------------------------------------------------------------------------------------------


def test_a_baseline_is_paired_with_every_seed_of_a_learned_method_in_key_order():
    baseline = episodes([0], lambda s, sc, p: -code(0, sc, p))           # its one outcome per pedestrian
    learned = episodes([0, 1, 2], code)
    x, y = pair_episodes(baseline, learned, "spl")
    # Sorted by (seed, scene, ped_id): for seeds 0, 1, 2 the pedestrians s1/1, s1/2, s2/7.
    assert y.tolist() == [11, 12, 27, 111, 112, 127, 211, 212, 227]
    assert x.tolist() == [-11, -12, -27] * 3
    x2, y2 = pair_episodes(learned, baseline, "spl")                     # the other way round: same pairs
    assert x2.tolist() == y.tolist() and y2.tolist() == x.tolist()


def test_a_baseline_with_another_seed_number_still_pairs_with_every_seed():
    baseline = episodes([5], lambda s, sc, p: 1.0)
    x, y = pair_episodes(baseline, episodes([0, 1], code), "spl")
    assert x.tolist() == [1.0] * 6 and y.tolist() == [11, 12, 27, 111, 112, 127]


def test_two_baselines_pair_by_pedestrian():
    x, y = pair_episodes(episodes([0], code), episodes([0], lambda s, sc, p: 2 * code(s, sc, p)), "spl")
    assert x.tolist() == [11, 12, 27] and y.tolist() == [22, 24, 54]


def test_two_learned_methods_pair_seed_by_seed_on_the_shared_seeds():
    a = episodes([0, 1, 2], code)
    b = episodes([1, 2, 3], lambda s, sc, p: -code(s, sc, p))
    x, y = pair_episodes(a, b, "spl")
    assert x.tolist() == [111, 112, 127, 211, 212, 227]
    assert y.tolist() == [-v for v in x.tolist()]


def test_two_learned_methods_sharing_no_seed_raise():
    with pytest.raises(ValueError, match="share no seed"):
        pair_episodes(episodes([0, 1], code), episodes([2, 3], code), "spl")


def test_nan_pairs_are_dropped():
    a = episodes([0, 1], lambda s, sc, p: np.nan if (s, p) == (1, 2) else code(s, sc, p))
    b = episodes([0], lambda s, sc, p: np.nan if p == 7 else -code(s, sc, p))
    x, y = pair_episodes(a, b, "spl")
    assert x.tolist() == [11, 12, 111] and y.tolist() == [-11, -12, -11]


def test_booleans_keep_their_type():
    x, y = pair_episodes(episodes([0], code), episodes([0, 1], lambda s, sc, p: 0.0), "success")
    assert x.dtype == bool and y.dtype == bool and x.all() and not y.any() and x.size == 6


def test_mismatched_pedestrians_raise_naming_a_missing_key():
    a = episodes([0], code)
    b = episodes([0, 1], code, peds=PEDS[:2])                             # no s2/7
    with pytest.raises(ValueError, match=r"in a only \('s2', 7\) on seeds \[0, 1\]"):
        pair_episodes(a, b, "spl")
    with pytest.raises(ValueError, match=r"in b only \('s3', 4\)"):
        pair_episodes(a, episodes([0, 1], code, peds=[*PEDS, ("s3", 4)]), "spl")


def test_a_seed_missing_a_pedestrian_raises():
    a = episodes([0, 1], code)
    b = episodes([0, 1], code)
    b = b[~((b["seed"] == 1) & (b["ped_id"] == 2))]
    with pytest.raises(ValueError, match=r"in a only \('s1', 2\) on seeds \[1\]"):
        pair_episodes(a, b, "spl")


def test_many_missing_keys_are_cut_short():
    a = episodes([0], code, peds=[("s1", i) for i in range(20)])
    with pytest.raises(ValueError, match=r"and 15 more"):
        pair_episodes(a, episodes([0], code, peds=[]), "spl")


def test_repeated_episodes_and_absent_columns_raise():
    a = episodes([0], code)
    with pytest.raises(ValueError, match="repeats episodes"):
        pair_episodes(pd.concat([a, a.head(1)]), a, "spl")
    with pytest.raises(ValueError, match="no column 'jerk_mean'"):
        pair_episodes(a, a, "jerk_mean")


def test_empty_tables_give_no_pair():
    x, y = pair_episodes(episodes([], code), episodes([], code), "spl")
    assert x.size == 0 and y.size == 0


# -- mcnemar ---------------------------------------------------------------------------------------------------


def pairs(both: int, a_only: int, b_only: int, neither: int) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([True] * both + [True] * a_only + [False] * b_only + [False] * neither)
    b = np.array([True] * both + [False] * a_only + [True] * b_only + [False] * neither)
    return a, b


def test_mcnemar_by_hand():
    # 1 against 9 discordant pairs: P(X ≤ 1) for Bin(10, 1/2) = (1 + 10) / 1024, two-sided p = 22 / 1024.
    assert mcnemar(*pairs(5, 1, 9, 3)) == McNemar(n=18, a_only=1, b_only=9, p=22 / 1024)
    assert mcnemar(*pairs(5, 9, 1, 3)).p == pytest.approx(0.021484375, abs=1e-15)
    # 0 against 5: 2 · (1/32) = 0.0625.
    assert mcnemar(*pairs(0, 0, 5, 0)).p == pytest.approx(0.0625, abs=1e-15)


def test_mcnemar_without_a_difference_gives_one():
    assert mcnemar(*pairs(2, 4, 4, 1)).p == 1.0
    assert mcnemar(*pairs(3, 0, 0, 2)) == McNemar(n=5, a_only=0, b_only=0, p=1.0)
    assert mcnemar(np.zeros(0, bool), np.zeros(0, bool)) == McNemar(n=0, a_only=0, b_only=0, p=1.0)


def test_mcnemar_takes_zeros_and_ones_but_not_nan():
    assert mcnemar(np.array([1, 1, 0]), np.array([0, 1, 0])).a_only == 1
    with pytest.raises(ValueError, match="not boolean"):
        mcnemar(np.array([1.0, np.nan]), np.array([True, False]))
    with pytest.raises(ValueError, match="differ in length"):
        mcnemar(np.ones(3, bool), np.ones(2, bool))


# -- wilcoxon --------------------------------------------------------------------------------------------------


def test_wilcoxon_all_equal_pairs_give_one():
    w = wilcoxon(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0]))
    assert w.n == 3 and w.median_diff == 0.0 and w.p == 1.0 and np.isnan(w.statistic)
    empty = wilcoxon(np.zeros(0), np.zeros(0))
    assert empty.n == 0 and empty.p == 1.0 and np.isnan(empty.statistic) and np.isnan(empty.median_diff)


def test_wilcoxon_exact_by_hand():
    # 5 distinct positive differences: ranks all on the + side, rank sums 15 and 0. Under the null each of the
    # 2^5 sign patterns is equally likely; only all-plus and all-minus are as extreme: p = 2/32.
    a = np.array([1.5, 2.0, 3.5, 4.0, 10.0])
    b = np.array([0.5, 0.0, 0.5, 0.0, 5.0])                    # differences 1, 2, 3, 4, 5
    assert wilcoxon(a, b) == Wilcoxon(n=5, median_diff=3.0, statistic=0.0, p=0.0625)
    assert wilcoxon(b, a) == Wilcoxon(n=5, median_diff=-3.0, statistic=0.0, p=0.0625)


def test_wilcoxon_exact_with_one_negative_difference():
    # Differences −1, 2, 3, 4: rank sums 9 and 1, statistic 1. Sign patterns with R− ≤ 1: {} and {1}, 2 of 16;
    # two-sided p = 2 · 2/16 = 0.25.
    w = wilcoxon(np.array([0.0, 2.0, 3.0, 4.0]), np.array([1.0, 0.0, 0.0, 0.0]))
    assert w.statistic == 1.0 and w.p == pytest.approx(0.25, abs=1e-12) and w.median_diff == 2.5


def test_wilcoxon_drops_zero_differences_but_counts_them_in_n_and_the_median():
    # Differences 0, 0, 1, 2, 3: the zeros are dropped from the ranks (rank sums 6 and 0 over 3 pairs); of the
    # 2^3 sign patterns of the rest, all-plus and all-minus are as extreme: p = 2/8.
    w = wilcoxon(np.array([5.0, 5.0, 1.0, 2.0, 3.0]), np.array([5.0, 5.0, 0.0, 0.0, 0.0]))
    assert w.n == 5 and w.median_diff == 1.0 and w.statistic == 0.0 and w.p == pytest.approx(0.25, abs=1e-12)


def test_wilcoxon_refuses_nan():
    with pytest.raises(ValueError, match="NaN"):
        wilcoxon(np.array([1.0, np.nan]), np.array([0.0, 0.0]))


# -- holm ------------------------------------------------------------------------------------------------------


def test_holm_by_hand():
    # Sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04 → running max 0.02, 0.03, 0.06, 0.06.
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02], rtol=1e-12)


def test_holm_leaves_nan_out_of_m():
    # m = 2: 0.01 · 2 = 0.02, then max(0.02, 0.04 · 1) = 0.04.
    out = holm([0.04, np.nan, 0.01])
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2]], [0.04, 0.02], rtol=1e-12)


def test_holm_caps_at_one_and_stays_monotone():
    # Sorted 0.2, 0.3, 0.5 times 3, 2, 1: 0.6, 0.6, 0.5 → 0.6, 0.6, 0.6; and 0.4 · 3 = 1.2 caps at 1.
    np.testing.assert_allclose(holm([0.5, 0.2, 0.3]), [0.6, 0.6, 0.6], rtol=1e-12)
    np.testing.assert_allclose(holm([0.4, 0.9, 0.45]), [1.0, 1.0, 1.0])
    np.testing.assert_allclose(holm([0.03]), [0.03])


def test_holm_of_nothing_and_bad_input():
    assert holm([]).shape == (0,)
    assert np.isnan(holm([np.nan])).all()
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        holm([0.5, 1.5])
