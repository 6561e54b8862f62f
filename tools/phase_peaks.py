#!/usr/bin/env python3
"""Per-phase torque peaks of gaitlab logs: the 10 ms moving average of each joint's logged
torque (`/joint_states` effort, 1 kHz), its largest magnitude in the start, steady and end
phases. The table "Which phase sets the peak" of docs/actuator-sizing.md comes from it.

    bash tools/mcap_check_venv.sh            # makes target/mcap-venv (mcap, mcap-ros2-support)
    target/mcap-venv/bin/python tools/phase_peaks.py LOG.mcap [LOG.mcap ...] \
        [--steady 1.8 9.0] [--window 0.01] [--joints l_knee r_knee]

`--steady T0 T1`: the steady phase, s (default 1.8 and 9.0 s, those of the 10-step walks of
the shipped scenarios and studies: stand 0.9 s, a half step, then the periodic steps).
"""
import argparse

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def peaks(path, joints, window, t0, t1):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        ts, eff = [], {}
        for _, _, msg, dec in reader.iter_decoded_messages(topics=["/joint_states"]):
            ts.append(msg.log_time / 1e9)
            for n, e in zip(dec.name, dec.effort):
                eff.setdefault(n, []).append(e)
    if len(ts) < 2:
        raise SystemExit(f"{path}: fewer than two /joint_states messages")
    w = max(1, round(window / (ts[1] - ts[0])))
    out = {}
    for j in joints:
        if j not in eff:
            raise SystemExit(f"{path}: no joint {j!r} in /joint_states")
        e, s, best = eff[j], 0.0, [0.0, 0.0, 0.0]
        for i, x in enumerate(e):
            s += x - (e[i - w] if i >= w else 0.0)
            m = abs(s / min(i + 1, w))
            k = 0 if ts[i] < t0 else (1 if ts[i] < t1 else 2)
            best[k] = max(best[k], m)
        out[j] = best
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("logs", nargs="+")
    ap.add_argument("--steady", nargs=2, type=float, default=[1.8, 9.0])
    ap.add_argument("--window", type=float, default=0.01)
    ap.add_argument("--joints", nargs="+", default=["l_knee", "r_knee", "l_hip_pitch", "r_hip_pitch"])
    a = ap.parse_args()
    print("log | " + " | ".join(f"{j} start / steady / end N m" for j in a.joints))
    for path in a.logs:
        p = peaks(path, a.joints, a.window, *a.steady)
        print(path + " | " + " | ".join("%.0f / %.0f / %.0f" % tuple(p[j]) for j in a.joints))


if __name__ == "__main__":
    main()
