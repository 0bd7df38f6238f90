"""The generated report: markdown, PNG figures, DVC metrics and plot data (docs/method.md §6–7).

- :mod:`socialnav.report.results`: read metrics.json, training histories, recordings indexes, scene metadata;
- :mod:`socialnav.report.tables`: the metric catalogue and the markdown result tables;
- :mod:`socialnav.report.claims`: the paper's claims checked against the measured means;
- :mod:`socialnav.report.figures`: the paper-style figures (matplotlib, Agg);
- :mod:`socialnav.report.recordings`: the most informative Rerun recordings to link;
- :mod:`socialnav.report.markdown`: report sections;
- :mod:`socialnav.report.build`: everything into one folder.
"""

from socialnav.report.build import ReportInputs, build_report, metrics_json
from socialnav.report.claims import Claim, paper_claims

__all__ = ["Claim", "ReportInputs", "build_report", "metrics_json", "paper_claims"]
