"""Evaluation results and the report written from them (markdown tables in the paper's style, plots).

    from factr_api.report import EvalResults, write_report
    results = [EvalResults.load(p) for p in paths]
    write_report(results, "runs/exp/report", results_paths=paths)

No torch or MuJoCo here; matplotlib is imported only when a plot is drawn.
"""

from factr_api.report.markdown import write_report
from factr_api.report.results import FORMAT, Count, EpisodeResult, EvalResults, ObjectResult
from factr_api.report.tables import grid_table, percent, rate_table, recovery_table, success_table

__all__ = [
    "FORMAT",
    "Count",
    "EpisodeResult",
    "EvalResults",
    "ObjectResult",
    "grid_table",
    "percent",
    "rate_table",
    "recovery_table",
    "success_table",
    "write_report",
]
