"""``docs/scenario.md``: the reference of every scenario key, generated from the schema.

    python -m trailersim.scenario.docs            # rewrite docs/scenario.md (from the repository root)
    python -m trailersim.scenario.docs --check    # exit 1 if it is stale

A test fails when the file in the repository differs from :func:`render`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

from trailersim.scenario.schema import KEYS, MOVED, OPTIONAL, REQUIRED, RULES, SECTIONS, Derived, Key

DOC_PATH = Path("docs") / "scenario.md"  # relative to the repository root

INTRO = """\
# Scenario files

A scenario is a TOML file: one file, one experiment. Every key is optional
unless marked *required*, and the defaults are the PSR2's (3 trailers,
R = F = 0.52 m, |v0| ≤ 0.1 m/s, |ω0| ≤ 0.1 rad/s, both rates ≤ 0.1 /s²).
Unknown keys, wrong types, non-finite numbers and values out of range are
errors: `trailersim check FILE` names the file, the key and what was expected,
and exits with status 2.

A key given as "a number or a list of n" takes one value for every trailer
(or every body, n + 1) or a list with one value each. Angles in degrees are
marked `deg`; everything else is SI.

A built-in controller's own settings may also sit in a table of its name,
`[controller.lq_path]`, `[controller.pursuit_lq]`, `[controller.vltm]`: the
running controller's table reads as if its keys were written in
`[controller]` (a key in both is an error), and the others are checked but
do not touch the run. So one file carries each controller's tuning, and
`trailersim compare --controllers ...` runs each with its own
(`scenarios/truck_figure_eight.toml` does).

This page is generated from the schema in `trailersim/scenario/schema.py`
(`python -m trailersim.scenario.docs`); a test fails when it is stale.
"""

SECTION_TITLES = {
    "": "Top level",
    "vehicle": "`[vehicle]`: the links",
    "vehicle.robot": "`[vehicle.robot]`: the robot's footprint (its chassis box in physics)",
    "vehicle.trailer": "`[vehicle.trailer]`: the trailers' footprints (a number, or a list of n)",
    "limits": "`[limits]`: input limits and the jackknife threshold",
    "controller": "`[controller]`: the controller and the control loop",
    "path": "`[path]`: the reference path of the controlled point",
    "initial": "`[initial]`: the start (default: train straight, controlled point on the path)",
    "sensors": "`[sensors]`: sensor error and hitch sensing as fielded (default: ideal, 16-bit ADC, every "
    "hitch read every period)",
    "estimator": "`[estimator]`: how measurements become the controller's state",
    "physics": "`[physics]`: the MuJoCo engine",
    "world": "`[world]`: walls, boxes, ramps and sills (absent: a flat, empty floor)",
    "world.heightfield": "`[world.heightfield]`: uneven ground (absent: none)",
    "metrics": "`[metrics]`: what the summary counts",
}


def _number(x: float) -> str:
    if isinstance(x, int) and not isinstance(x, bool) and abs(x) > 1e6:
        return f"2^{round(math.log2(x + 1))} − 1" if x + 1 == 2 ** round(math.log2(x + 1)) else f"{x:g}"
    for name, value in (("2π", 2 * math.pi), ("π", math.pi), ("8π", 8 * math.pi)):
        if abs(abs(x) - value) < 1e-12:
            return ("−" if x < 0 else "") + name
    return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("-", "−")


def _bound(b: float | Derived) -> str:
    return f"`{b.doc}`" if isinstance(b, Derived) else _number(b)


def _type(key: Key) -> str:
    if key.words:
        return " or ".join([_type(replace(key, words=())), *(f'`"{w}"`' for w in key.words)])
    if key.type == "choice":
        return " \\| ".join(f'`"{c}"`' for c in key.choices)
    return {
        "number": "number",
        "integer": "integer",
        "boolean": "boolean",
        "string": "string",
        "numbers": f"number or list of {key.count}"
        if key.count.isdigit()
        else "number or list of " + ("n" if key.count == "n" else "n + 1"),
        "booleans": "boolean or list of n",
        "point": "`[x, y]`",
        "points": "list of `[x, y]`",
        "tables": "list of tables",
    }[key.type]


def _default(key: Key) -> str:
    if key.default is REQUIRED:
        return "*required*"
    if key.default is OPTIONAL:
        return "—"
    if isinstance(key.default, Derived):
        return key.default.doc
    return f"`{json.dumps(key.default)}`"


def _range(key: Key) -> str:
    lower = [f"> {_bound(key.gt)}"] if key.gt is not None else []
    lower += [f"≥ {_bound(key.ge)}"] if key.ge is not None else []
    upper = [f"< {_bound(key.lt)}"] if key.lt is not None else []
    upper += [f"≤ {_bound(key.le)}"] if key.le is not None else []
    return ", ".join(lower + upper) or "—"


def _row(key: Key, name: str) -> str:
    doc = key.doc.replace("|", "\\|")
    cells = [f"`{name}`", _type(key), _default(key), key.unit or "—", _range(key), doc]
    return "| " + " | ".join(cells) + " |"


def _table(keys: list[Key], strip: str) -> list[str]:
    lines = ["| key | type | default | unit | range | meaning |", "|---|---|---|---|---|---|"]
    for key in keys:
        lines.append(_row(key, key.name.removeprefix(strip)))
        for item in key.items:
            lines.append(_row(item, item.name.removeprefix(strip)))
    return lines


def render() -> str:
    """The Markdown text of ``docs/scenario.md``."""
    out = [INTRO]
    for section in SECTIONS:
        keys = [k for k in KEYS if k.section == section]
        out.append(f"## {SECTION_TITLES[section]}\n")
        strip = f"{section}." if section else ""
        out += [*_table([k for k in keys if not k.kinds], strip), ""]
        choices: dict[tuple[str, str], list[Key]] = {}
        for key in keys:
            for kind in key.kinds:
                choices.setdefault((key.selector, kind), []).append(key)
        for (selector, kind), group in choices.items():
            out.append(f'### `{selector} = "{kind}"`\n')
            out += [*_table(group, strip), ""]
        if section == "controller":
            out.append(
                "A controller `kind` that is not built in (`package.module:factory`, or `file.py:factory` "
                "relative to the scenario file) gets every other key of `[controller]` as its own "
                "parameters, unchecked here: see [controllers.md](controllers.md).\n"
            )
    out.append("## Rules between keys\n")
    out += [f"- `{r.key}`: {r.doc}." for r in RULES]
    out += ["- A choice's keys (under `### ...` above) are unknown keys under another choice."]
    out += [f"- `{old}` moved: use {new}." for old, new in MOVED.items()]
    out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write (or check) docs/scenario.md from the scenario schema.")
    ap.add_argument("--check", action="store_true", help="exit 1 if the file is stale, write nothing")
    ap.add_argument("--out", type=Path, default=DOC_PATH, help=f"the file (default: {DOC_PATH})")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        stale = not args.out.is_file() or args.out.read_text(encoding="utf-8") != text
        print(f"{args.out}: {'stale' if stale else 'up to date'}")
        return 1 if stale else 0
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
