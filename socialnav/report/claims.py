"""The paper's claims (docs/method.md §7), each checked against this run's measured means.

A claim evaluates to ``True`` (holds), ``False`` (does not) or ``None`` (not measurable: a method
or metric it needs was not run). Every check is on the means that the result tables print, so a
reader can redo it from the tables. The thresholds that make "about" and "roughly" testable are
constants here and are printed next to each verdict.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

from socialnav.report.tables import fmt

RISK = "irl_risk"
COMPARATORS = ("irl_sam_gc", "irl_vasquez_f1_gc", "irl_vasquez_f3_gc")
POTENTIAL_FIELD = "potential_field"
PAPER_METHODS = (RISK, *COMPARATORS, "rl_risk", POTENTIAL_FIELD)   # the methods in the paper's figures
PF_GAP_POINTS = 9.0             # "about 9 points less often"
PF_GAP_TOLERANCE = 5.0          # accepted: 9 ± 5 percentage points
RATE_RANGE = (0.2, 0.8)         # "roughly between 0.2 and 0.8"

# get(method, dataset, metric) -> mean or None
Getter = Callable[[str, str, str], "float | None"]


@dataclass(frozen=True)
class Claim:
    id: str
    dataset: str
    paper: str          # what the paper says
    measured: str       # what this run measured (numbers)
    holds: bool | None  # None: not measurable

    @property
    def verdict(self) -> str:
        return {True: "✅ holds", False: "❌ does not", None: "— not measurable"}[self.holds]


def _values(get: Getter, methods: tuple[str, ...], dataset: str, metric: str) -> dict[str, float]:
    out = {}
    for m in methods:
        v = get(m, dataset, metric)
        if v is not None and math.isfinite(v):
            out[m] = v
    return out


def mean_drift(get: Getter, method: str, dataset: str, segments: list[int]) -> float | None:
    """Mean of drift(S_T) over the segment lengths (None unless every S_T was measured)."""
    vals = [get(method, dataset, f"drift_{s}") for s in segments]
    if not segments or any(v is None or not math.isfinite(v) for v in vals):
        return None
    return sum(cast("list[float]", vals)) / len(vals)   # none is None (checked above)


def _missing(methods: tuple[str, ...], have: dict) -> str:
    miss = [m for m in methods if m not in have]
    return f" (not run: {', '.join(miss)})" if miss else ""


def _better_than_comparators(cid: str, dataset: str, paper: str, metric_label: str, values: dict[str, float],
                             lower_is_better: bool, digits: int = 3) -> Claim:
    ours = values.get(RISK)
    others = {m: v for m, v in values.items() if m != RISK}
    if ours is None or not others:
        return Claim(cid, dataset, paper, f"{metric_label}: needs {RISK} and at least one of "
                     f"{', '.join(COMPARATORS)}" + _missing((RISK, *COMPARATORS), values), None)
    better = {m: (ours < v if lower_is_better else ours > v) for m, v in others.items()}
    text = (f"{metric_label}: {RISK} {fmt(ours, digits)} vs "
            + ", ".join(f"{m} {fmt(v, digits)}" for m, v in others.items())
            + _missing(COMPARATORS, others))
    return Claim(cid, dataset, paper, text, all(better.values()))


def dataset_claims(get: Getter, dataset: str, segments: list[int], prefix: tuple[str, str, str],
                   same_rate: str | None = None) -> list[Claim]:
    """Claims (a)–(c) on one dataset; ``prefix`` names them (("a", "b", "c") on students001).

    Claim (c) is judged twice when ``same_rate`` (the potential field deciding on irl_risk's schedule,
    ``potential_field_k<N>``) is given: against the every-frame potential field (c.1–c.3) and against it
    (c.1k–c.3k), because a controller that decides every k frames reacts k times more slowly.
    """
    a, b, c = prefix
    claims = [
        _better_than_comparators(
            a, dataset, "risk + IRL reaches the goal more often than SAM-gc, F1-gc and F3-gc",
            "goal-reaching rate", _values(get, (RISK, *COMPARATORS), dataset, "success"), lower_is_better=False),
        _better_than_comparators(
            f"{b}.1", dataset, "slightly smoother (lower orientation change) than SAM-gc, F1-gc, F3-gc",
            "orientation change (deg/step)", _values(get, (RISK, *COMPARATORS), dataset, "orientation_change_deg"),
            lower_is_better=True, digits=2),
    ]
    drifts = {m: d for m in (RISK, *COMPARATORS) if (d := mean_drift(get, m, dataset, segments)) is not None}
    claims.append(_better_than_comparators(
        f"{b}.2", dataset, "slightly lower drift than SAM-gc, F1-gc, F3-gc",
        f"drift averaged over S_T ∈ {{{', '.join(map(str, segments))}}} (m)", drifts, lower_is_better=True))

    for pf_name, suffix, who in _potential_fields(same_rate):
        claims += _potential_field_claims(get, dataset, c, pf_name, suffix, who)
    return claims


def _potential_fields(same_rate: str | None) -> list[tuple[str, str, str]]:
    """``(method, id suffix, label)`` of the potential fields claim c is judged against: every frame, and
    deciding on irl_risk's own schedule when that baseline is configured."""
    out = [(POTENTIAL_FIELD, "", "potential field (decides every frame)")]
    if same_rate:
        out.append((same_rate, "k", f"potential field deciding on {RISK}'s schedule ({same_rate})"))
    return out


def _potential_field_claims(get: Getter, dataset: str, c: str, pf_name: str, suffix: str, who: str) -> list[Claim]:
    claims = []
    pf = _values(get, (RISK, pf_name), dataset, "success")
    lo, hi = PF_GAP_POINTS - PF_GAP_TOLERANCE, PF_GAP_POINTS + PF_GAP_TOLERANCE
    paper = f"vs {who}: reaches the goal about {PF_GAP_POINTS:g} points less often"
    if len(pf) == 2:
        gap = 100 * (pf[pf_name] - pf[RISK])
        claims.append(Claim(f"{c}.1{suffix}", dataset, paper,
                            f"goal-reaching rate {RISK} {fmt(pf[RISK])} vs {pf_name} {fmt(pf[pf_name])}: "
                            f"{gap:+.1f} points for the potential field (accepted: {lo:g} to {hi:g})",
                            lo <= gap <= hi))
    else:
        claims.append(Claim(f"{c}.1{suffix}", dataset, paper, "needs both" + _missing((RISK, pf_name), pf), None))
    for cid, text, metric, label, digits in (
        (f"{c}.2{suffix}", f"vs {who}: collides slightly less", "collided", "collision rate", 3),
        (f"{c}.3{suffix}", f"vs {who}: smoother", "orientation_change_deg", "orientation change (deg/step)", 2),
    ):
        v = _values(get, (RISK, pf_name), dataset, metric)
        if len(v) == 2:
            claims.append(Claim(cid, dataset, text, f"{label}: {RISK} {fmt(v[RISK], digits)} vs {pf_name} "
                                f"{fmt(v[pf_name], digits)}", v[RISK] < v[pf_name]))
        else:
            claims.append(Claim(cid, dataset, text, "needs both" + _missing((RISK, pf_name), v), None))
    return claims


def paper_claims(get: Getter, segments: list[int], main: str = "students001", second: str = "zara",
                 same_rate: str | None = None) -> list[Claim]:
    """Claims (a)–(e) of docs/method.md §7 in order (claim c also against ``same_rate``: see :func:`dataset_claims`)."""
    claims = dataset_claims(get, main, segments, ("a", "b", "c"), same_rate)
    zara = dataset_claims(get, second, segments, ("d.a", "d.b", "d.c"), same_rate)
    claims += [Claim(z.id, z.dataset, "same trend on Zara: " + z.paper, z.measured, z.holds) for z in zara]

    d_main, d_second = mean_drift(get, RISK, main, segments), mean_drift(get, RISK, second, segments)
    if d_main is None or d_second is None:
        claims.append(Claim("d.d", f"{main}, {second}", "drift is larger on Zara than on students001",
                            f"needs {RISK} drift on both datasets", None))
    else:
        all_methods = sorted({m for m in PAPER_METHODS})
        larger = [m for m in all_methods if (x := mean_drift(get, m, main, segments)) is not None
                  and (y := mean_drift(get, m, second, segments)) is not None and y > x]
        both = [m for m in all_methods if mean_drift(get, m, main, segments) is not None
                and mean_drift(get, m, second, segments) is not None]
        claims.append(Claim("d.d", f"{main}, {second}", "drift is larger on Zara than on students001",
                            f"{RISK} mean drift {fmt(d_second)} m on {second} vs {fmt(d_main)} m on {main} "
                            f"(larger on {second} for {len(larger)} of {len(both)} paper methods)",
                            d_second > d_main))

    rates = {(m, ds): v for ds in (main, second) for m, v in _values(get, PAPER_METHODS, ds, "success").items()}
    lo, hi = RATE_RANGE
    if rates:
        outside = [f"{m} on {ds} {fmt(v)}" for (m, ds), v in rates.items() if not lo <= v <= hi]
        text = (f"{len(rates)} method×dataset rates from {fmt(min(rates.values()))} to {fmt(max(rates.values()))}"
                + (f"; outside [{lo:g}, {hi:g}]: " + ", ".join(outside) if outside else ""))
        claims.append(Claim("e", f"{main}, {second}", f"goal-reaching rates roughly between {lo:g} and {hi:g}",
                            text, not outside))
    else:
        claims.append(Claim("e", f"{main}, {second}", f"goal-reaching rates roughly between {lo:g} and {hi:g}",
                            "no paper method was run", None))
    return claims
