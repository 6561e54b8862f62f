"""The time-step study of docs/performance.md: the default walk and the three Figs. 7-9 studies
at several simulator time steps and both servos, each compared with a 0.125 ms explicit-servo
reference (issue 14, item 2).

usage: python3 bench/dt_study.py [--bin target/release/gaitlab] [--out target/dt-study]

A configuration "holds" a run when, against the reference run of the same case, the outcome is
the same (walked / fell), the left and right knee RMS torque and 10 ms-window peak torque are
within 5 %, and the ZMP rms error is within 2 mm. Prints one Markdown table per case set and a
summary line per configuration. Only the standard library; the runs are the product binary's.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDIES = ["fig7_foot_clearance", "fig8_hip_height", "fig9_foot_angle"]
# The reference: 0.125 ms, explicit servo. (0.1 ms agrees with it to 0.1 mm of ZMP rms error
# and 1 % of knee torque on the default walk; 0.25 ms does not, see docs/performance.md.)
REFERENCE = (0.000125, "explicit")
# 1 ms is above the default sole's largest stable contact step (0.570 ms, docs/contact.md):
# `gaitlab run` refuses it, so the study stops at 0.5 ms.
CONFIGS = [(0.000125, "explicit"), (0.00025, "explicit"), (0.0005, "explicit"),
           (0.000125, "implicit"), (0.00025, "implicit"), (0.0005, "implicit")]
KNEES = ["l_knee", "r_knee"]


def figures(summary):
    j = summary["joints"]
    return {
        "walked": not summary["fell"],
        "steps": summary["steps_completed"],
        "zmp": summary["zmp_rms_error_m"],
        "rms": {k: j[k]["rms_torque_nm"] for k in KNEES},
        "win": {k: j[k]["peak_torque_window_nm"] for k in KNEES},
    }


def run_default(bin_, out, dt, servo):
    d = out / f"walk_{dt}_{servo}"
    d.mkdir(parents=True, exist_ok=True)
    subprocess.run([bin_, "run", "--set", f"sim.dt={dt}", "--set", f"sim.servo={servo}",
                    "-o", str(d / "run.mcap"), "--summary", str(d / "summary.json")],
                   check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return {"default walk": figures(json.loads((d / "summary.json").read_text()))}


def run_study(bin_, out, name, dt, servo):
    text = (ROOT / "scenarios" / "sweeps" / f"{name}.toml").read_text()
    text = text.replace('base = "../level_ground.toml"',
                        f'base = "{ROOT / "scenarios" / "level_ground.toml"}"')
    assert "[set.sim]" in text, name
    # The study's own time step (if it sets one) gives way to the one under test.
    text = "\n".join(l for l in text.splitlines() if not l.startswith("dt = "))
    text = text.replace("[set.sim]", f'[set.sim]\ndt = {dt}\nservo = "{servo}"', 1)
    d = out / f"{name}_{dt}_{servo}"
    d.mkdir(parents=True, exist_ok=True)
    (d / "study.toml").write_text(text)
    subprocess.run([bin_, "sweep", str(d / "study.toml"), "-o", str(d / "out")], check=True,
                   stdout=subprocess.DEVNULL)
    manifest = json.loads((d / "out" / "sweep.json").read_text())
    res = {}
    for case in manifest["cases"]:
        label = f"{name} " + " ".join(f"{k.split('.')[-1]}={v}" for k, v in case.items()
                                       if k != "id")
        sj = d / "out" / "cases" / case["id"] / "summary.json"
        res[label] = figures(json.loads(sj.read_text())) if sj.exists() else None
    return res


def holds(r, ref):
    if r is None or ref is None:
        return r is None and ref is None, "no plan"
    if r["walked"] != ref["walked"]:
        return False, "walks" if r["walked"] else f"falls ({r['steps']} steps)"
    if not r["walked"]:
        return True, "falls as the reference"
    worst = max(abs(r[f][k] / ref[f][k] - 1.0) for f in ("rms", "win") for k in KNEES)
    dz = abs(r["zmp"] - ref["zmp"])
    return worst <= 0.05 and dz <= 0.002, f"knee {100 * worst:.1f} %, ZMP {1e3 * dz:.1f} mm"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "gaitlab"))
    ap.add_argument("--out", default=str(ROOT / "target" / "dt-study"))
    a = ap.parse_args()
    out = Path(a.out)
    results = {}
    for dt, servo in CONFIGS:
        r = run_default(a.bin, out, dt, servo)
        for s in STUDIES:
            r.update(run_study(a.bin, out, s, dt, servo))
        results[(dt, servo)] = r
        print(f"ran dt {dt * 1e3:g} ms {servo}", file=sys.stderr)
    ref = results[REFERENCE]
    print("| case | " + " | ".join(f"{dt * 1e3:g} ms {s}" for dt, s in CONFIGS) + " |")
    print("|---|" + "---|" * len(CONFIGS))
    for case in ref:
        cells = []
        for c in CONFIGS:
            r = results[c][case]
            if r is None:
                cells.append("no plan")
                continue
            ok, why = holds(r, ref[case])
            fig = (f"{'walks' if r['walked'] else 'falls'}, knee RMS {r['rms']['l_knee']:.1f}, "
                   f"10 ms peak {r['win']['l_knee']:.1f} N m, ZMP {1e3 * r['zmp']:.1f} mm")
            cells.append(fig if c == REFERENCE else f"{fig} ({'holds' if ok else 'differs'}: {why})")
        print(f"| {case} | " + " | ".join(cells) + " |")
    print()
    for c in CONFIGS:
        if c == REFERENCE:
            continue
        n = sum(holds(results[c][k], ref[k])[0] for k in ref)
        print(f"- {c[0] * 1e3:g} ms, {c[1]} servo: holds {n} of {len(ref)} runs")


if __name__ == "__main__":
    main()
