#!/usr/bin/env python3
"""Re-measure the figures the docs state, and fail when one has drifted beyond its tolerance.

Each figure in tools/doc_figures.toml names:
- the doc file and the text in it that carries the number (it must be there, as written);
- the gaitlab command that measures it (`run` arguments; the run's summary.json, or the
  refusal message of a command that is expected to fail);
- the summary field (`field`, a dotted path; `zmp_rms_error_m`, `joints.l_knee.rms_torque_nm`)
  or a regular expression on the refusal (`pattern`, its first group), a `scale` applied to it
  (1000 for m -> mm), the documented `value` and the `tol` (absolute, in the doc's unit).

usage: python3 tools/doc_figures.py [--bin target/release/gaitlab] [--list]
exit 0: every figure within its tolerance; 1: one or more drifted or missing; 2: bad input.
Only the standard library: run by CI (.ci/run) after the tests.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def field_of(summary, path):
    v = summary
    for part in path.split("."):
        v = v[int(part)] if isinstance(v, list) else v[part]
    return v


def measure(binary, fig, cache):
    args = fig["run"]
    key = json.dumps(args)
    if key not in cache:
        with tempfile.TemporaryDirectory() as tmp:
            summary = os.path.join(tmp, "summary.json")
            cmd = [binary, "run", *args, "-o", os.devnull, "--summary", summary]
            p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
            data = None
            if os.path.exists(summary):
                with open(summary) as f:
                    data = json.load(f)
            cache[key] = (p.returncode, p.stderr + p.stdout, data)
    rc, text, data = cache[key]
    if "pattern" in fig:
        m = re.search(fig["pattern"], text)
        if not m:
            raise ValueError(f"pattern {fig['pattern']!r} not in the output: {text[:300]}")
        return float(m.group(1)) * fig.get("scale", 1.0)
    if data is None:
        raise ValueError(f"no summary (exit {rc}): {text[:300]}")
    v = field_of(data, fig["field"])
    if v is None:
        raise ValueError(f"{fig['field']} is null")
    return float(v) * fig.get("scale", 1.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/gaitlab"))
    ap.add_argument("--figures", default=os.path.join(ROOT, "tools/doc_figures.toml"))
    ap.add_argument("--list", action="store_true", help="list the figures and exit")
    a = ap.parse_args()
    try:
        with open(a.figures, "rb") as f:
            figures = tomllib.load(f)["figure"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as e:
        print(f"error: {a.figures}: {e}", file=sys.stderr)
        return 2
    if a.list:
        for fig in figures:
            print(f"{fig['doc']}: {fig['text']!r} <- gaitlab run {' '.join(fig['run'])}")
        return 0
    cache, bad = {}, 0
    for fig in figures:
        doc = os.path.join(ROOT, fig["doc"])
        with open(doc, encoding="utf-8") as f:
            if fig["text"] not in f.read():
                print(f"MISSING {fig['doc']}: the text {fig['text']!r} is no longer in the doc")
                bad += 1
                continue
        try:
            got = measure(a.bin, fig, cache)
        except (ValueError, KeyError, subprocess.TimeoutExpired) as e:
            print(f"FAILED  {fig['doc']}: {fig['text']!r}: {e}")
            bad += 1
            continue
        ok = abs(got - fig["value"]) <= fig["tol"]
        print(
            f"{'ok     ' if ok else 'DRIFTED'} {fig['doc']}: {fig['text']!r}: documented "
            f"{fig['value']}, measured {got:.6g} (tolerance {fig['tol']})"
        )
        bad += not ok
    print(f"{len(figures) - bad} of {len(figures)} documented figures hold")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
