"""The report's reading of ``data/reward_probe.json`` (the `reward_probe` stage, ``socialnav.irl.reward_probe``):
each learned reward on the demonstrations, by time to contact and by φ_R risk.

Per method, dataset and seed two contrasts, R(risky) − R(safe): ``ttc``, a course to contact within 1 s against
none within 4 s; ``risk``, a φ_R high-risk bin against none. Across seeds their mean and standard deviation
(ddof 1), the ``ttc`` one also in units of R's spread (each seed's contrast divided by its R's standard deviation).
A reward says "avoid" when its ``ttc`` contrast is negative beyond the seeds' spread (mean + sd < 0).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from pydantic import StrictFloat, StrictInt, StrictStr

from socialnav.artifacts import read_json, validate_json
from socialnav.report.tables import fmt, markdown_table

# contrast name -> (the risky group, the safe group)
CONTRASTS = {"ttc": ("ttc_soon", "ttc_clear"), "risk": ("risk_high", "risk_free")}


@dataclass(frozen=True)
class SeedProbe:
    """One seed's reward on one dataset's demonstrations: the mean R of each group (None: an empty group), and
    ``std``, R's standard deviation over the rows of every group."""

    ttc_soon: StrictFloat | None
    ttc_clear: StrictFloat | None
    risk_high: StrictFloat | None
    risk_free: StrictFloat | None
    std: StrictFloat | None

    def contrast(self, name: str, scaled: bool = False) -> float | None:
        """R(risky) − R(safe) of :data:`CONTRASTS`' ``name`` (divided by ``std`` when ``scaled``); None when a group
        is empty or, scaled, R is constant."""
        risky, safe = (getattr(self, g) for g in CONTRASTS[name])
        if risky is None or safe is None:
            return None
        if not scaled:
            return risky - safe
        return None if not self.std else (risky - safe) / self.std


@dataclass(frozen=True)
class DatasetProbe:
    n: dict[StrictStr, StrictInt]           # rows per group
    seeds: dict[StrictStr, SeedProbe]


@dataclass(frozen=True)
class MethodProbe:
    feature_set: StrictStr
    datasets: dict[StrictStr, DatasetProbe]


@dataclass(frozen=True)
class RewardProbe:
    groups: StrictStr                       # the feature set whose blocks define the groups
    methods: dict[StrictStr, MethodProbe]


def load_reward_probe(path: str | Path) -> RewardProbe:
    """``reward_probe.json``; InputError naming the file and the first bad key."""
    return validate_json(RewardProbe, read_json(path), Path(path))


@dataclass(frozen=True)
class Spread:
    mean: float
    sd: float | None          # across seeds, ddof 1 (None with one seed)
    values: list[float]       # by seed, in seed order

    @classmethod
    def of(cls, values: list[float | None]) -> Spread | None:
        kept = [v for v in values if v is not None and math.isfinite(v)]
        if not kept:
            return None
        return cls(statistics.fmean(kept), statistics.stdev(kept) if len(kept) > 1 else None, kept)

    def text(self, digits: int = 3) -> str:
        return fmt(self.mean, digits, signed=True) + ("" if self.sd is None else f" ± {fmt(self.sd, digits)}")

    def verdict(self) -> str:
        """``lower`` / ``higher`` beyond the seeds' spread (mean ± sd on one side of 0), else ``within spread``."""
        if self.sd is None:
            return "one seed"
        if self.mean + self.sd < 0:
            return "lower"
        if self.mean - self.sd > 0:
            return "higher"
        return "within spread"


def contrasts(entry: DatasetProbe) -> dict[str, Spread | None]:
    """``ttc``, ``ttc_scaled`` and ``risk`` across the seeds of one method's dataset entry."""
    seeds = [entry.seeds[k] for k in sorted(entry.seeds, key=int)]
    return {"ttc": Spread.of([s.contrast("ttc") for s in seeds]),
            "ttc_scaled": Spread.of([s.contrast("ttc", scaled=True) for s in seeds]),
            "risk": Spread.of([s.contrast("risk") for s in seeds])}


def probe_table(probe: RewardProbe, methods: list[str], dataset: str) -> str | None:
    """One row per method of ``methods`` with a probe on ``dataset`` (in that order); None when there is none."""
    rows = []
    for method in methods:
        entry = probe.methods.get(method)
        if entry is None or dataset not in entry.datasets:
            continue
        d = entry.datasets[dataset]
        c = contrasts(d)
        ttc, scaled, risk = c["ttc"], c["ttc_scaled"], c["risk"]
        rows.append([method, " / ".join(fmt(v, 3, signed=True) for v in ttc.values) if ttc else "—",
                     ttc.text() if ttc else "—", scaled.text(2) if scaled else "—",
                     ttc.verdict() if ttc else "—", risk.text() if risk else "—",
                     f"{d.n.get('ttc_soon', 0)} / {d.n.get('ttc_clear', 0)} / {d.n.get('risk_high', 0)}"])
    if not rows:
        return None
    return markdown_table(["Method", "R(< 1 s to contact) − R(no course), by seed", "mean ± sd", "in R's sd",
                           "at < 1 s", "R(φ_R high) − R(none)", "states: < 1 s / no course / φ_R high"], rows)


def probe_metrics(probe: RewardProbe) -> dict[str, dict[str, dict[str, float]]]:
    """``{dataset: {method: {"ttc_contrast": …, "ttc_contrast_sd": …, "ttc_contrast_scaled": …, "risk_contrast": …,
    "risk_contrast_sd": …}}}`` (metrics.json's ``reward_on_demonstrations``), finite values only."""
    keys = {"ttc": "ttc_contrast", "ttc_scaled": "ttc_contrast_scaled", "risk": "risk_contrast"}
    out: dict[str, dict[str, dict[str, float]]] = {}
    for method, entry in probe.methods.items():
        for dataset, d in entry.datasets.items():
            values = {}
            for name, spread in contrasts(d).items():
                if spread is not None:
                    values[keys[name]] = spread.mean
                    if spread.sd is not None and name != "ttc_scaled":
                        values[f"{keys[name]}_sd"] = spread.sd
            out.setdefault(dataset, {})[method] = values
    return out
