"""``emva report``: the whole analysis of a valve as one HTML page.

Adding a section is one entry in ``SECTIONS`` (``sections.py``)::

    Section("landing", "Soft landing and energy",
            ("plant", "friction", "impact", "magnet", "control", "target"),
            compute_landing, _quick_full({"gains": [20.0, 22.0]}, {"gains": [...]}))

that is: a name (file stem of its cache entry and anchor of the page), a
title, the parameter sections its result depends on, a function
``compute(params, settings) -> SectionOutput`` (text, figures as matplotlib
figures, tables, headline numbers for the paper table) and its settings in
quick and full mode. The report does the rest:

- the cache key is the section's name, settings, the values of the declared
  parameter sections and the digest of the package's code, so editing a
  parameter recomputes exactly the sections that declare it. Each run
  records the sections a computation actually reads and the tests check
  that every section declares them all: declare every section the
  analyses it calls read, not only the ones it uses on purpose;
- a computed section is staged whole (figures in PNG and SVG, written so
  that equal figures are equal files, tables as CSV, its entry with the
  digests of those files) and published with the others at the end; a
  section that finished before an interrupt is reused by the next run;
- an entry is reused only when intact (its digest, its key, every file's
  digest); anything else is recomputed, with a one-line notice when the
  entry was damaged;
- one report at a time writes into a folder (``DIR/.lock``).
"""

from ._lock import FolderBusyError
from .build import ReportResult, build_report

__all__ = ["FolderBusyError", "ReportResult", "build_report"]
