"""gaitlab's side of the step benchmark: the same replay as the MuJoCo driver, through sim.

    python bench/gaitlab_side.py target/bench/mujoco_results.json target/release/gaitlab-replay-bench

Reads what the MuJoCo side ran (gains, the `bristle` law's parameters, the standing and walking
CSVs, the time steps), runs bench/gaitlab_replay (gaitlab's `sim::Simulation` following the
same CSVs with the same gains and contact parameters; thread CPU time, median of the runs) and,
if valgrind is installed, counts instructions per step the same way as the MuJoCo side
(difference of a short and a long run). Prints `bench case=... dt=... law=bristle
us_per_step=... kir_per_step=...` lines for bench/compare.py. Standard library only.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys


def main() -> None:
    mj = json.load(open(sys.argv[1]))
    exe = sys.argv[2]
    law = next((x for x in mj["laws"] if x["name"] == "bristle"), None)
    if law is None:
        print("gaitlab side: the MuJoCo run had no bristle law (gaitlab's); nothing to compare", file=sys.stderr)
        return
    dts = sorted({c["dt"] for c in mj["cases"] if c["contact"] == "hertz" and c["law_name"] == "bristle"},
                 reverse=True)
    runs = max(len(c["cpu_us_per_step"]) for c in mj["cases"])
    common = ["--kp", ",".join(map(repr, mj["kp"])), "--kd", ",".join(map(repr, mj["kd"])),
              "--E", repr(law["E"]), "--Cr", repr(law["Cr"]), "--vt", repr(law["vt"]), "--mu", repr(law["mu"]),
              "--kb", repr(law["kb"]), "--cb", repr(law["cb"])]
    if abs(law["R"] - 0.02) > 1e-12:
        print(f"gaitlab side: note: gaitlab takes R from the URDF spheres (0.02 m), MuJoCo ran R = {law['R']}",
              file=sys.stderr)
    # BENCH_ENGINE=rapier: the same replay on the second engine (the engine before issue 14's
    # round three), for a before -> after in one run of bench/run.sh.
    engine = os.environ.get("BENCH_ENGINE")
    if engine:
        common += ["--engine", engine]
    cases = [f"{name}={path}" for name, path in mj["plans"].items()]
    cmd = [exe] + sum((["--case", c] for c in cases), []) + ["--dt", ",".join(map(repr, dts)),
                                                            "--runs", str(runs)] + common
    print("# " + " ".join(cmd))
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    lines = out.splitlines()
    kir = {}
    if shutil.which("valgrind"):
        for name, path in mj["plans"].items():
            dt = dts[0]
            d1, d2 = 2.0, 6.0
            tot = []
            for d in (d1, d2):
                r = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", exe,
                                    "--case", f"{name}={path}", "--dt", repr(dt), "--runs", "1", "--duration",
                                    repr(d)] + common, check=True, capture_output=True, text=True)
                m = re.search(r"Collected\s*:\s*(\d+)", r.stderr)
                tot.append(int(m.group(1)))
            kir[(name, dt)] = (tot[1] - tot[0]) / (round(d2 / dt) - round(d1 / dt)) / 1e3
    for line in lines:
        m = re.match(r"bench case=(\S+) dt=(\S+) ", line)
        if m and (m.group(1), float(m.group(2))) in kir:
            line += f" kir_per_step={kir[(m.group(1), float(m.group(2)))]:.1f}"
        print(line)


if __name__ == "__main__":
    main()
