#!/usr/bin/env python3
"""The figures README.md and docs/*.md quote from softmanip's own runs, kept true by running them.

Each entry of FIGURES below is one `softmanip` command and the sentences or table rows of the docs
that quote its result, written as templates: the literal text of the doc with every quoted number
replaced by a `{name:format}` field computed from the command's result JSON (`--output`).

    scripts/doc_figures.py --check   [--cli build/apps/cli/softmanip]   # exit 1 naming each drift
    scripts/doc_figures.py --update  [--cli …]                          # rewrite the quoted numbers

--check fails when a quoted number differs from what the command gives now, and also when a
template no longer finds its text in the doc (the sentence was edited: edit the template with it),
so a figure cannot drift silently. The ctest `doc_figures` runs --check on the Release build (the
figures are the Release build's; CI's Debug and sanitizer builds skip it). Only deterministic
results are quoted this way (iterations, objective values, controls); timings are not, they carry
their protocol beside them instead (docs/performance.md).
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# ---- values computed from an `ik --output` result --------------------------------------------


def first_below(r, tol):
    """The first iteration whose objective is below tol (the iteration count of a table)."""
    for k, o in enumerate(r["history"]):
        if o < tol:
            return k
    return None


def solves_through(r, k):
    """Statics solves and Newton iterations of iterations 0..k."""
    d = r["history_detail"][: k + 1]
    return sum(i["statics_solves"] for i in d), sum(i["newton_iterations"] for i in d)


def table_row(r, tol=1e-12):
    """The columns of the optimizer comparison: iterations to O < tol, final O, solves, Newton."""
    k = first_below(r, tol)
    solves, newton = solves_through(r, k)
    return {"iterations": k, "O": r["objective"], "solves": solves, "newton": newton}


def ik_summary(r):
    """iterations, final O, the controls and the handle angles in degrees."""
    return {
        "iterations": r["iterations"],
        "O": r["objective"],
        "u": r["control"],
        "deg": r["handle_angles_degrees"],
        "rms": r["rigid_fit"]["rms"],
    }


def with_angles(r):
    """ik_summary with the two handle angles as the docs print them (a, b)."""
    a, b = (signed(d, ".1f") for d in r["handle_angles_degrees"][:2])
    return {**ik_summary(r), "a": a, "b": b}


def joined(values, fmt):
    return ", ".join(format(v, fmt) for v in values)


def signed(v, fmt):
    """A number as the docs print it: a real minus sign (−) for negative values."""
    s = format(v, fmt)
    return s.replace("-", "−", 1) if s.startswith("-") else s


# ---- the quoted figures ----------------------------------------------------------------------

REACH = ["default", "--targets", "0.2,0.55,0.8,0.5"]
VERTICAL = ["default", "--targets", "0.5,0.75,0.5,0.25"]

FIGURES = [
    # Gauss–Newton against gradient descent on the default scene (README and docs/manipulation.md §3).
    {
        "run": ["ik", *REACH],
        "expect": {"reachable": True},
        "values": table_row,
        "quotes": {
            ("README.md", "docs/manipulation.md"): [
                "| `gauss-newton` (default) | {iterations} | {O:.1e} | {solves} | {newton} |"
            ]
        },
    },
    {
        "run": ["ik", *REACH, "--method", "lbfgs"],
        "values": table_row,
        "quotes": {("README.md", "docs/manipulation.md"): ["| `lbfgs` | {iterations} | {O:.1e} | {solves} | {newton} |"]},
    },
    {
        "run": ["ik", *REACH, "--method", "gradient-descent", "--max-iterations", "2000"],
        "values": table_row,
        "quotes": {
            ("README.md", "docs/manipulation.md"): [
                "| `gradient-descent` (the course's) | {iterations} | {O:.1e} | {solves} | {newton} |"
            ]
        },
    },
    # The actuator examples (README "Actuators" and docs/manipulation.md §6).
    {
        "run": ["ik", "scenes/cable-finger.json"],
        "expect": {"reachable": True},
        "values": lambda r: {**ik_summary(r), "T": r["control"][0]},
        "quotes": {
            "README.md": ["Gauss–Newton finds T = {T:.0f} in {iterations} iterations (O = {O:.1e})."],
            "docs/manipulation.md": [
                "| `cable-finger.json` (its target) | `gauss-newton` | {iterations} | {O:.1e} | reached, T = {T:.0f}, no active bound |"
            ],
        },
    },
    {
        "run": ["ik", "scenes/cable-finger.json", "--method", "lbfgs"],
        "expect": {"reachable": True},
        "values": lambda r: {**ik_summary(r), "T": r["control"][0]},
        "quotes": {"docs/manipulation.md": ["| `cable-finger.json` | `lbfgs` | {iterations} | {O:.1e} | reached, T = {T:.0f} |"]},
    },
    {
        "run": ["ik", "scenes/cable-finger.json", "--method", "gradient-descent"],
        "expect": {"converged": False},
        "values": lambda r: {**ik_summary(r), "T": r["control"][0]},
        "quotes": {
            "docs/manipulation.md": [
                "| `cable-finger.json` | `gradient-descent` | {iterations} (limit) | {O:.1e} | not converged, T = {T:.2f} |"
            ]
        },
    },
    {
        "run": ["ik", "scenes/cable-finger.json", "--targets", "0.3,-0.7"],
        "expect": {"reachable": False},
        "values": lambda r: {**ik_summary(r), "T": r["control"][0]},
        "quotes": {
            "docs/manipulation.md": [
                "| `cable-finger.json --targets 0.3,-0.7` (beyond reach) | `gauss-newton` | {iterations} | {O:.1e} | T = {T:.0f} at its upper bound, best fit, not reachable |"
            ]
        },
    },
    {
        "run": ["ik", "scenes/pneumatic-actuator.json"],
        "expect": {"reachable": True, "active_bounds": []},
        "values": lambda r: {**ik_summary(r), "p": joined(r["control"], ".1f")},
        "quotes": {
            "README.md": ["Gauss–Newton picks their pressures within [0, 400] ({iterations} iterations, O = {O:.1e})."],
            "docs/manipulation.md": [
                "| `pneumatic-actuator.json` (6 pressures in [0, 400]) | `gauss-newton` | {iterations} | {O:.1e} | reached, p = {p}; none at a bound |"
            ],
        },
    },
    {
        "run": ["ik", "scenes/pneumatic-actuator.json", "--method", "lbfgs"],
        "expect": {"reachable": True},
        "values": lambda r: {**ik_summary(r), "p": joined(r["control"], ".1f")},
        "quotes": {
            "docs/manipulation.md": ["| `pneumatic-actuator.json` | `lbfgs` | {iterations} | {O:.1e} | reached, p = {p} |"]
        },
    },
    # The vertical targets, every optimizer with and without the regularizer (docs/manipulation.md §5).
    {
        "run": ["ik", *VERTICAL, "--method", "gradient-descent", "--max-iterations", "1000"],
        "expect": {"reachable": True},
        "values": with_angles,
        "quotes": {
            "docs/manipulation.md": [
                "| gradient descent | — | {iterations} | yes, O = {O:.1e} | {a}, {b} | {rms:.3f} | crumpled (the course's figure) |"
            ]
        },
    },
    {
        "run": ["ik", *VERTICAL],
        "expect": {"reachable": True},
        "values": with_angles,
        "quotes": {
            "docs/manipulation.md": [
                "| Gauss–Newton | — | {iterations} | yes, O = {O:.1e} | {a}, {b} | {rms:.3f} | crumpled the other way |"
            ]
        },
    },
    {
        "run": ["ik", *VERTICAL, "--method", "lbfgs"],
        "expect": {"reachable": True},
        "values": with_angles,
        "quotes": {
            "docs/manipulation.md": ["| L-BFGS | — | {iterations} | yes, O = {O:.1e} | {a}, {b} | {rms:.3f} | crumpled |"]
        },
    },
    {
        "run": ["ik", *VERTICAL, "--regularize"],
        "expect": {"reachable": True},
        "values": with_angles,
        "quotes": {
            "docs/manipulation.md": [
                "| **Gauss–Newton** | w = 1 | **{iterations}** | yes, O = {O:.1e} | **{a}, {b}** | **{rms:.4f}** | quarter turn |"
            ]
        },
    },
    {
        "run": ["ik", *VERTICAL, "--regularize", "--method", "lbfgs"],
        "expect": {"reachable": True},
        "values": with_angles,
        "quotes": {
            "docs/manipulation.md": [
                "| L-BFGS | w = 1 | {iterations} | yes, O = {O:.1e} | {a}, {b} | {rms:.4f} | quarter turn |"
            ]
        },
    },
]

# A quoted number: digits with an optional sign (ASCII or −), point and exponent; lists of them
# ("206.8, 239.1, …") for fields whose value is already text.
NUMBER = r"[-−+]?(?:\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?"
NUMBER_LIST = NUMBER + r"(?:, " + NUMBER + r")*"
FIELD = re.compile(r"\{(\w+)(?::[^}]*)?\}")


def pattern_of(template, values):
    """A regex that finds the template's text in a doc, whatever numbers it quotes now."""
    out, pos = [], 0
    for m in FIELD.finditer(template):
        out.append(re.escape(template[pos : m.start()]))
        out.append(NUMBER_LIST if isinstance(values.get(m.group(1)), str) else NUMBER)
        pos = m.end()
    out.append(re.escape(template[pos:]))
    return re.compile("".join(out))


def render(template, values):
    def one(m):
        v = values[m.group(1)]
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            raise ValueError(f"{template!r}: {m.group(1)} is {v}")
        text = ("{" + m.group(0)[1:-1].replace(m.group(1), "0", 1) + "}").format(v)
        # Exponents as softmanip prints them: 6.1e-2, not Python's 6.1e-02.
        return re.sub(r"e([-+])0*(\d)", lambda e: "e" + ("-" if e.group(1) == "-" else "") + e.group(2), text)

    return FIELD.sub(one, template)


def run(cli, args):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "r.json")
        p = subprocess.run([cli, *args, "--quiet", "--output", out], cwd=ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"softmanip {' '.join(args)} exited {p.returncode}: {p.stderr.strip()}")
        with open(out) as f:
            return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="exit 1 when a quoted figure drifted")
    mode.add_argument("--update", action="store_true", help="rewrite the quoted figures in place")
    ap.add_argument("--cli", default=os.path.join(ROOT, "build", "apps", "cli", "softmanip"))
    a = ap.parse_args()

    docs = {}  # path -> text
    problems, checked = [], 0
    for fig in FIGURES:
        result = run(a.cli, fig["run"])
        values = fig["values"](result)
        command = "softmanip " + " ".join(fig["run"])
        for key, want in fig.get("expect", {}).items():
            if result.get(key) != want:  # what the quoting text says in words ("yes", "reached")
                problems.append(f"`{command}`: {key} is {result.get(key)}, the docs say {want}")
        for files, templates in fig["quotes"].items():
            for path in (files,) if isinstance(files, str) else files:
                if path not in docs:
                    with open(os.path.join(ROOT, path), encoding="utf-8") as f:
                        docs[path] = f.read()
                for template in templates:
                    want = render(template, values)
                    pat = pattern_of(template, values)
                    found = pat.findall(docs[path])
                    checked += 1
                    if not found:
                        problems.append(f"{path}: no text matches the quote of `{command}`: {template!r} "
                                        "(edit the template in scripts/doc_figures.py with the doc)")
                    elif a.update:
                        docs[path] = pat.sub(lambda _m: want, docs[path])
                    else:
                        for got in found:
                            if got != want:
                                problems.append(f"{path}: `{command}` now gives\n    {want}\n  the doc says\n    {got}")
    if a.update:
        for path, text in docs.items():
            with open(os.path.join(ROOT, path), encoding="utf-8") as f:
                old = f.read()
            if old != text:
                with open(os.path.join(ROOT, path), "w", encoding="utf-8") as f:
                    f.write(text)
                print(f"updated {path}")
    for p in problems:
        print(p, file=sys.stderr)
    print(f"doc figures: {checked} quotes of {len(FIGURES)} runs, {len(problems)} drifted or missing")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
