"""Write a synthetic joint plan CSV (columns t + the 12 JOINT_NAMES) for the benchmark.

Until `gaitlab plan -o plan.csv` exists, the walking case follows this stepping-in-place
pattern instead of the paper's walk: from the standing crouch (hip pitch -0.3, knee 0.6,
ankle pitch -0.3) the trunk sways sideways with the hip rolls (ankle rolls opposite, feet stay
flat) and, near each extreme of the sway, the unloaded leg folds (hip -a, knee +2a, ankle -a)
and lifts its foot a few cm. It makes contacts switch on and off like walking does, without
claiming to be the paper's gait. The defaults (1 s per left-right cycle, 0.05 rad of sway,
a = 0.1 rad, about 2 cm of foot clearance) were chosen because they keep the robot upright
open-loop in MuJoCo with both contact models at dt 1 ms and 0.5 ms; a slower, wider sway
(hip roll 0.2-0.25 rad, 3-4 s period) made the robot topple sideways over the loaded foot.

    python synth_plan.py -o plan.csv [--kind step|stand|lean] [--duration 10] [--rate 200]

`--kind lean` holds both hip rolls at --sway (ankle rolls opposite) from t = 0: the lateral
balance test of docs/performance.md.
"""

from __future__ import annotations

import argparse
import math

JOINT_NAMES = [
    f"{side}_{j}"
    for side in ("l", "r")
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
]
CROUCH = {"hip_pitch": -0.3, "knee": 0.6, "ankle_pitch": -0.3}


def smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def pose(t: float, kind: str, period: float, sway: float, lift: float, t_ramp: float) -> list[float]:
    q = {f"{s}_{j}": CROUCH.get(j, 0.0) for s in ("l", "r") for j in
         ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")}
    if kind == "lean":
        for side in ("l", "r"):
            q[f"{side}_hip_roll"] = sway
            q[f"{side}_ankle_roll"] = -sway
    if kind == "step":
        ramp = smoothstep((t - 1.0) / t_ramp)  # stand still for 1 s, then fade the motion in
        ph = 2.0 * math.pi * (t - 1.0) / period if t > 1.0 else 0.0
        s = math.sin(ph)
        roll = ramp * sway * s  # > 0: both hips roll +x, the trunk moves to -y, over the right foot
        for side in ("l", "r"):
            q[f"{side}_hip_roll"] = roll
            q[f"{side}_ankle_roll"] = -roll
        # lift the unloaded foot near the extremes of the sway: window on |s| > 0.6
        for side, sign in (("l", 1.0), ("r", -1.0)):
            w = smoothstep((sign * s - 0.6) / 0.3) * ramp
            a = lift * w
            q[f"{side}_hip_pitch"] += -a
            q[f"{side}_knee"] += 2.0 * a
            q[f"{side}_ankle_pitch"] += -a
    return [q[n] for n in JOINT_NAMES]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--kind", choices=("step", "stand", "lean"), default="step")
    ap.add_argument("--duration", type=float, default=10.0, help="s")
    ap.add_argument("--rate", type=float, default=200.0, help="rows per second")
    ap.add_argument("--period", type=float, default=1.0, help="left-right sway period, s")
    ap.add_argument("--sway", type=float, default=0.05, help="hip roll amplitude, rad")
    ap.add_argument("--lift", type=float, default=0.1, help="leg fold a (hip -a, knee +2a, ankle -a), rad")
    ap.add_argument("--ramp", type=float, default=1.0, help="fade-in time, s")
    a = ap.parse_args()
    n = int(round(a.duration * a.rate))
    with open(a.output, "w") as f:
        f.write("t," + ",".join(JOINT_NAMES) + "\n")
        for i in range(n + 1):
            t = i / a.rate
            row = pose(t, a.kind, a.period, a.sway, a.lift, a.ramp)
            f.write(f"{t:.6f}," + ",".join(f"{v:.9f}" for v in row) + "\n")


if __name__ == "__main__":
    main()
