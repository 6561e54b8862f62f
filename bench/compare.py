"""Print gaitlab's µs per step next to MuJoCo's and their ratio.

    python bench/compare.py target/bench/mujoco_results.json [gaitlab_output.txt]

The gaitlab output may be either
  * lines with key=value tokens, one per case, e.g.
        bench case=standing dt=0.001 law=bristle us_per_step=12.3
        bench case=walking dt=0.001 law=bristle us_per_step=15.9
    (what a `gaitlab bench` command should print; law= names the MuJoCo preset with the same
    contact law, see bench/mujoco/run_mujoco.py LAWS; without it every law is compared), or
  * criterion's output (`cargo bench -p sim --bench step -- --noplot`), whose benchmark ids
    contain "stand" or "walk" and whose one iteration is one simulation step, e.g.
        step/standing           time:   [11.9 µs 12.1 µs 12.4 µs]
    The middle (estimate) value is used. dt is read from an id part like "dt1ms" or
    "dt0.5ms" when present, else taken as 1 ms, or
  * any other line that names the case ("stand"/"walk") and a number followed by "µs/step",
    like the table `gaitlab bench` prints (dt = "<T> s of sim, <N> steps" when given, else 1 ms;
    compared with every law; its time is the wall time of the whole closed-loop run, controller
    included).
Standard library only.
"""

from __future__ import annotations

import json
import os
import re
import sys

UNITS = {"ps": 1e-6, "ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3, "s": 1e6}
CRIT = re.compile(r"time:\s*\[\s*([\d.]+)\s*(\S+)\s+([\d.]+)\s*(\S+)\s+([\d.]+)\s*(\S+)\s*\]")
DT_IN_ID = re.compile(r"dt[_=]?([\d.]+)\s*ms")
FREE = re.compile(r"([\d.]+)\s*(?:µs|us)/step")
SIM_STEPS = re.compile(r"([\d.]+)\s*s of sim,\s*(\d+)\s*steps")


def case_of(text: str) -> str | None:
    t = text.lower()
    if "stand" in t:
        return "standing"
    if "walk" in t:
        return "walking"
    return None


def parse_gaitlab(path: str) -> list[dict]:
    rows: list[dict] = []
    if not path or not os.path.exists(path):
        return rows
    last_id = ""
    for line in open(path, encoding="utf-8", errors="replace"):
        kv = dict(re.findall(r"(\w+)=([^\s,]+)", line))
        if "us_per_step" in kv and "case" in kv:
            row = dict(case=case_of(kv["case"]) or kv["case"], dt=float(kv.get("dt", 0.001)),
                       us=float(kv["us_per_step"]), source=line.strip())
            if "law" in kv:
                row["law"] = kv["law"]
            if "kir_per_step" in kv:
                row["kir"] = float(kv["kir_per_step"])
            rows.append(row)
            continue
        m = FREE.search(line)
        if m and not CRIT.search(line) and case_of(line):
            # e.g. gaitlab bench's "| default walk simulated, no log (11.80 s of sim, 23600 steps) | 3 |
            # 2.673 s wall, 113.3 µs/step, real-time factor 4.4 |": dt from the sim time and steps
            ds = SIM_STEPS.search(line)
            dt = float(ds.group(1)) / float(ds.group(2)) if ds else 0.001
            rows.append(dict(case=case_of(line), dt=round(dt, 9), us=float(m.group(1)), source=line.strip()))
            continue
        m = CRIT.search(line)
        if m:
            ident = line[: m.start()].strip() or last_id
            case = case_of(ident)
            if case:
                us = float(m.group(3)) * UNITS.get(m.group(4), float("nan"))
                dtm = DT_IN_ID.search(ident)
                rows.append(dict(case=case, dt=float(dtm.group(1)) * 1e-3 if dtm else 0.001, us=us,
                                 source=f"criterion {ident}"))
        elif line.strip() and not line.startswith(" "):
            last_id = line.strip()
    return rows


def main() -> None:
    mj = json.load(open(sys.argv[1]))
    rust = parse_gaitlab(sys.argv[2] if len(sys.argv) > 2 else "")
    print("\n== side by side (thread CPU µs per step and callgrind kIr per step; ratio = gaitlab / MuJoCo,")
    print("   same contact law, dt and trajectory)")
    print(f"{'case':9} {'law':8} {'dt ms':>6} {'MuJoCo+Hertz':>13} {'MuJoCo soft':>12} {'gaitlab':>12} {'ratio':>7}"
          f" {'MuJoCo kIr':>10} {'gaitlab kIr':>11} {'Ir ratio':>8}")
    matched = set()
    for c in mj["cases"]:
        if c["contact"] != "hertz":
            continue
        soft = [x for x in mj["cases"] if x["contact"] == "mujoco" and x["case"] == c["case"]
                and abs(x["dt"] - c["dt"]) < 1e-12]
        same = [i for i, r in enumerate(rust) if r["case"] == c["case"] and abs(r["dt"] - c["dt"]) < 1e-12]
        exact = [i for i in same if rust[i].get("law") == c["law_name"]]
        lawless = [i for i in same if "law" not in rust[i]]
        g = exact or lawless
        matched.update(g)
        soft_s = f"{soft[0]['us_per_step']:.2f}" if soft else "-"
        g_s = f"{rust[g[0]]['us']:.2f}" if g else "not measured"
        ratio = f"{rust[g[0]]['us'] / c['us_per_step']:.2f}x" if g else "-"
        mk = (c.get("callgrind") or {}).get("ir_per_step")
        gk = rust[g[0]].get("kir") if g else None
        mk_s = f"{mk / 1e3:.1f}" if mk else "-"
        gk_s = f"{gk:.1f}" if gk else "-"
        ir = f"{gk / (mk / 1e3):.2f}x" if mk and gk else "-"
        flag = "" if exact or not g else "  (gaitlab line without law=: not like for like)"
        print(f"{c['case']:9} {c['law_name']:8} {c['dt'] * 1e3:6.2f} {c['us_per_step']:13.2f} {soft_s:>12} "
              f"{g_s:>12} {ratio:>7} {mk_s:>10} {gk_s:>11} {ir:>8}{flag}")
    for i, r in enumerate(rust):
        if i not in matched:
            print(f"gaitlab result without a MuJoCo case of the same case/dt/law: {r['source']} ({r['us']:.2f} µs)")
    if "synthetic" in mj.get("walking_plan", ""):
        print("note: the walking case replays the synthetic stepping plan open loop (target/bench/plan_synthetic.csv)")
    if not rust:
        print("(gaitlab side not measured: no parsable output; see bench/README.md for the expected format)")


if __name__ == "__main__":
    main()
