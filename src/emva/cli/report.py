"""``emva report``: every figure and table of the paper for a parameter set."""

from __future__ import annotations

from pathlib import Path

from ..errors import EmvaInputError
from ..report import build_report
from ._common import (
    add_param_args,
    add_run_args,
    params_from_args,
    print_json,
    runner_from_args,
    with_timings,
)


def register(sub) -> None:
    p = sub.add_parser(
        "report", help="write the whole analysis as an HTML page with figures and tables",
        description="Compute every section of the paper for a parameter set and write "
        "DIR/index.html, figures (PNG, SVG) and tables (CSV). Unchanged sections are reused "
        "from the previous run in DIR, and so are the finished sections of an interrupted "
        "one; one report at a time writes into DIR.")
    add_param_args(p)
    p.add_argument("--out", metavar="DIR", default="report", help="output folder (report)")
    p.add_argument("--quick", action="store_true",
                   help="coarser grids and fewer samples (under two minutes)")
    add_run_args(p, scheduler=False)
    p.add_argument("--json", action="store_true", help="print a summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    params = params_from_args(args)  # bad parameters fail before any work
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise EmvaInputError(f"--out {out}: exists and is not a folder")
    with runner_from_args(args) as runner:
        say = None if args.quiet else runner.progress.message
        result = build_report(params, out, quick=args.quick, runner=runner, progress=say)
    if args.json:
        print_json(with_timings({
            "index": str(result.index), "computed": result.computed,
            "reused": result.reused, "seconds": result.seconds,
            "comparison": {"columns": result.comparison.columns,
                           "rows": result.comparison.rows}}, runner))
    else:
        print(f"report written: {result.index}")
        print(f"  figures: {out / 'figures'}   tables: {out / 'tables'}")
    return 0
