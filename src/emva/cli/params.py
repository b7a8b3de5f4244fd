"""``emva params show|list|schema``: inspect parameter sets."""

from __future__ import annotations

from ..params import available_presets, describe_schema
from ._common import add_param_args, params_from_args, print_json


def register(sub) -> None:
    p = sub.add_parser("params", help="show the resolved parameter set, list presets")
    ps = p.add_subparsers(dest="action", metavar="ACTION")
    ps.required = True
    show = ps.add_parser("show", help="print the resolved parameter set (TOML or --json)")
    add_param_args(show)
    show.add_argument("--json", action="store_true", help="print JSON instead of TOML")
    show.set_defaults(func=_show)
    lst = ps.add_parser("list", help="list the shipped presets")
    lst.set_defaults(func=lambda a: print("\n".join(available_presets())))
    sch = ps.add_parser("schema", help="every key with unit, default and allowed range")
    sch.add_argument("--json", action="store_true", help="print JSON instead of a table")
    sch.set_defaults(func=_schema)


def _show(args) -> int:
    params = params_from_args(args)
    if args.json:
        print_json({"source": params.source, "digest": params.digest(), **params.to_dict()})
    else:
        print(f"# source: {params.source}")
        print(params.to_toml(), end="")
    return 0


def _schema(args) -> int:
    rows = describe_schema()
    if args.json:
        print_json(rows)
        return 0
    for r in rows:
        default = "(required)" if r["default"] is None else repr(r["default"])
        print(f"{r['section']}.{r['key']:<18} {r['unit']:<10} {default:<18} {r['allowed']}")
    return 0
