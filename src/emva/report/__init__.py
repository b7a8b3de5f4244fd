"""``emva report``: the whole analysis of a valve as one HTML page."""

from .build import ReportResult, build_report

__all__ = ["ReportResult", "build_report"]
