"""``docs/parameters.md`` documents every key of :data:`emva.params.SCHEMA`.

Each key has a table row ``| section | key | unit | default | allowed | meaning |``
whose unit, default and allowed range agree with the schema. After changing
the schema, regenerate the page with ``python tests/test_docs.py --write``
(then edit the prose around the tables by hand if needed).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from emva.params import _SECTION_DOCS, SCHEMA, Key

DOC = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"
HEADER = "| section | key | unit | default | allowed | meaning |"


def default_text(section: str, key: Key) -> str:
    if key.required_if is not None:
        ref, want = key.required_if
        return f"required when {section}.{ref} = {want!r}"
    if key.default is None:
        return "required"
    return repr(key.default)


def row(section: str, key: Key) -> list[str]:
    cells = [section, key.name, key.unit or "-", default_text(section, key), key.allowed(),
             key.doc]
    return [c.replace("|", "\\|") for c in cells]


def render() -> str:
    out = [
        "# Parameter files",
        "",
        "A parameter set is a TOML file in SI units (metres, newtons, seconds, amperes).",
        "Shipped presets: `emva params list`; the resolved set: `emva params show [--json]`.",
        "Every computing command takes `--preset NAME` or `--params FILE` and repeatable",
        "overrides `--set section.key=value` (the value is TOML: `--set friction.Fc=3.5`,",
        "`--set magnet.law=table`).",
        "",
        "Validation stops at the first problem with one line naming the key and what is",
        "allowed (exit status 2 on the command line): unknown sections or keys, missing",
        "required keys, non-finite or out-of-range values, and these cross-checks:",
        "`Fs >= Fc`; `0 < x_min < x_max < xM`; the rest position `x0 = xM / 2` between",
        "the stops; target centres inside the stroke; a CSV path when `magnet.law =",
        "'table'`; and the digital-loop checks of `[coil]` and `[sensor]`.",
        "",
        "Sections `plant`, `friction`, `impact` and `magnet` are required; the others",
        "have a default for every key. This page is generated from `emva.params.SCHEMA`",
        "(`python tests/test_docs.py --write`); a test keeps the two in agreement.",
    ]
    for section, keys in SCHEMA.items():
        out += ["", f"## [{section}]", "", _SECTION_DOCS.get(section, ""), "", HEADER,
                "|---|---|---|---|---|---|"]
        out += ["| " + " | ".join(row(section, key)) + " |" for key in keys]
    return "\n".join(out) + "\n"


def documented_rows(text: str) -> dict[tuple[str, str], list[str]]:
    rows = {}
    for line in text.splitlines():
        if not line.startswith("| ") or line == HEADER:
            continue
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) == 6:
            rows[(cells[0], cells[1])] = cells
    return rows


def test_every_schema_key_is_documented() -> None:
    assert DOC.exists(), "docs/parameters.md is missing: python tests/test_docs.py --write"
    rows = documented_rows(DOC.read_text(encoding="utf-8"))
    missing = [f"{s}.{k.name}" for s, keys in SCHEMA.items() for k in keys
               if (s, k.name) not in rows]
    assert not missing, f"undocumented keys {missing}: python tests/test_docs.py --write"
    for section, keys in SCHEMA.items():
        for key in keys:
            expected = [c.strip() for c in row(section, key)]
            got = rows[(section, key.name)]
            assert got[:5] == expected[:5], f"{section}.{key.name}: doc row out of date"
            assert got[5], f"{section}.{key.name}: no meaning given"


def test_no_documented_key_is_unknown() -> None:
    rows = documented_rows(DOC.read_text(encoding="utf-8"))
    known = {(s, k.name) for s, keys in SCHEMA.items() for k in keys}
    assert set(rows) <= known, f"documented but not in SCHEMA: {sorted(set(rows) - known)}"


@pytest.mark.parametrize("section", list(SCHEMA))
def test_every_section_has_a_heading(section: str) -> None:
    assert f"## [{section}]" in DOC.read_text(encoding="utf-8")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        DOC.parent.mkdir(exist_ok=True)
        DOC.write_text(render(), encoding="utf-8")
        print(f"wrote {DOC}")
    else:
        sys.stdout.write(render())
