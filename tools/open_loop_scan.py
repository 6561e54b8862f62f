#!/usr/bin/env python3
"""Open-loop outcome over a grid of gaits (docs/control.md, *Open loop*).

For every (D_s, T_c, T_d, q_b) of the grid below with T_d < 0.45 T_c (64 of the 72), with
L_ao = D_s/2 and T_m = max(0.36 s, T_d + 0.12 s) (0.48 s for T_c >= 1.2 s), runs `gaitlab run
--set control.stabilizer=false` and prints one row: the gait, the outcome, the fall time, the
steps walked, the planned minimum margin and the ZMP rms error (from summary.json). A gait the
scenario checks refuse (exit 2: negative margin, out of reach, swing through the ground) prints
its refusal; any other failure stops the scan. Extra `--set KEY=VALUE` arguments apply to every
run. Standard library only.

    python3 tools/open_loop_scan.py --bin target/release/gaitlab [--set gait.pivot=fixed ...]
"""
import argparse
import concurrent.futures as cf
import itertools
import json
import os
import subprocess
import tempfile

DS = [0.2, 0.3, 0.4, 0.5]
TC = [0.9, 1.2, 1.6]
TD = [0.18, 0.3, 0.45]
QB = [-0.2, 0.0]


def grid():
    for ds, tc, td, qb in itertools.product(DS, TC, TD, QB):
        if td >= 0.45 * tc:
            continue
        tm = max(0.36, td + 0.12) if tc < 1.2 else max(0.48, td + 0.12)
        yield {"gait.ds": ds, "gait.tc": tc, "gait.td": td, "gait.tm": round(tm, 3), "gait.q_b": qb,
               "gait.l_ao": ds / 2}


def run(binary, extra, gait, tmp, i):
    summary = os.path.join(tmp, f"{i}.json")
    args = [binary, "run", "--set", "control.stabilizer=false", "-o", os.path.join(tmp, f"{i}.mcap"),
            "--summary", summary]
    for k, v in gait.items():
        args += ["--set", f"{k}={v}"]
    for s in extra:
        args += ["--set", s]
    p = subprocess.run(args, capture_output=True, text=True)
    name = " ".join(f"{k.split('.')[1]}={v:g}" for k, v in gait.items())
    err = p.stderr.strip().splitlines()
    if p.returncode == 2 and not os.path.exists(summary):
        return f"{name}: refused: {err[0][-160:] if err else ''}"
    if not os.path.exists(summary):
        raise SystemExit(f"{name}: gaitlab exited {p.returncode} without a summary: {err[-1] if err else ''}")
    d = json.load(open(summary))
    mm = lambda v: "n/a" if v is None else f"{v * 1e3:.1f} mm"
    fall = d.get("fall_time_s")
    return (f"{name}: {d['outcome']}" + (f" at {fall:.3f} s" if fall is not None else "")
            + f", {d['steps_completed']}/{d['steps_planned']} steps, planned margin "
            f"{mm(d.get('min_margin_planned_m'))}, ZMP rms {mm(d.get('zmp_rms_error_m'))}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="target/release/gaitlab")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for every run")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(lambda ig: run(a.bin, a.set, ig[1], tmp, ig[0]), enumerate(grid())))
    for r in rows:
        print(r)
    ran = [r for r in rows if ": refused" not in r]
    walked = [r for r in ran if ": walked" in r]
    print(f"{len(ran)} of {len(rows)} gaits plan; {len(walked)} walk open loop")


if __name__ == "__main__":
    main()
