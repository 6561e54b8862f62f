#!/usr/bin/env python3
"""The load each foot still carries just before it leaves the ground, from a gaitlab log alone,
and what follows: the jump of the other foot's centre of pressure that taking over that load
needs, and the largest ZMP error (|/zmp/measured - /zmp/planned|) in the next 0.2 s.
docs/control.md (*Open loop*) quotes its table; the planned counterpart is summary.json's
`planned_liftoffs` (docs/planner.md, *Unloading at lift-off*).

    root=$PWD; source tools/lib/mcap_venv.sh
    $py tools/liftoff_loads.py run.mcap [--before 0.02] [--after 0.2]

A lift-off is the last message with a foot's normal force above 1 N before at least 30 ms of
zero force. The load is read `--before` seconds earlier.
"""
import argparse
import math

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def rot(q):
    w, x, y, z = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def mul(r, v):
    return [sum(r[i][k] * v[k] for k in range(3)) for i in range(3)]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def read(path):
    tf, wrench, zmp = {}, {}, {}
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = ["/tf", "/contact/l_foot", "/contact/r_foot", "/zmp/measured", "/zmp/planned"]
        for _, ch, msg, dec in r.iter_decoded_messages(topics=topics):
            t = msg.log_time
            if ch.topic == "/tf":
                tf[t] = {tr.child_frame_id: (tr.header.frame_id,
                                             rot((tr.transform.rotation.w, tr.transform.rotation.x,
                                                  tr.transform.rotation.y, tr.transform.rotation.z)),
                                             [tr.transform.translation.x, tr.transform.translation.y,
                                              tr.transform.translation.z])
                         for tr in dec.transforms}
            elif ch.topic.startswith("/contact"):
                w = dec.wrench
                wrench[(t, ch.topic[-6])] = ([w.force.x, w.force.y, w.force.z],
                                             [w.torque.x, w.torque.y, w.torque.z])
            else:
                zmp[(t, ch.topic)] = (dec.point.x, dec.point.y)
    return tf, wrench, zmp


def world(d, frame):
    chain = []
    while frame in d:
        parent, r, p = d[frame]
        chain.append((r, p))
        frame = parent
    rw, pw = [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0.0, 0.0, 0.0]
    for r, p in reversed(chain):
        pw = [a + b for a, b in zip(pw, mul(rw, p))]
        rw = matmul(rw, r)
    return rw, pw


def foot_load(tf, wrench, t, side):
    """(normal force N, centre of pressure on z = 0) of a foot at log time t."""
    rw, pw = world(tf[t], side + "_foot")
    f, tau = wrench.get((t, side), ([0.0] * 3, [0.0] * 3))
    fw, tw = mul(rw, f), mul(rw, tau)
    if fw[2] <= 1.0:
        return 0.0, None
    dz = -pw[2]
    return fw[2], (pw[0] + (dz * fw[0] - tw[1]) / fw[2], pw[1] + (tw[0] + dz * fw[1]) / fw[2])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--before", type=float, default=0.02)
    ap.add_argument("--after", type=float, default=0.2)
    a = ap.parse_args()
    tf, wrench, zmp = read(a.log)
    times = sorted(tf)
    t0 = times[0]
    dt = (times[1] - times[0]) * 1e-9
    nb, na, gap = round(a.before / dt), round(a.after / dt), round(0.03 / dt)
    fz = {s: [wrench.get((t, s), ([0, 0, 0], 0))[0][2] for t in times] for s in "lr"}
    rows = []
    for s in "lr":
        o = "r" if s == "l" else "l"
        for i in range(nb, len(times) - gap):
            if not (fz[s][i] > 1.0 and all(v <= 1.0 for v in fz[s][i + 1:i + 1 + gap])):
                continue
            t = times[i - nb]
            f, c = foot_load(tf, wrench, t, s)
            fo, co = foot_load(tf, wrench, t, o)
            if c is None or co is None:
                continue
            tot = ((f * c[0] + fo * co[0]) / (f + fo), (f * c[1] + fo * co[1]) / (f + fo))
            jump = math.hypot(tot[0] - co[0], tot[1] - co[1])
            err = 0.0
            for tt in times[i - nb:i + na]:
                m, p = zmp.get((tt, "/zmp/measured")), zmp.get((tt, "/zmp/planned"))
                if m and p:
                    err = max(err, math.hypot(m[0] - p[0], m[1] - p[1]))
            name = {"l": "left", "r": "right"}[s]
            rows.append((times[i], f"| {(times[i] - t0) * 1e-9:.3f} | {name} | {f:.1f} | "
                                   f"{f / (f + fo):.3f} | {jump * 1000:.1f} | {err * 1000:.1f} |"))
    print("| t (s) | foot | load before (N) | share | other foot's CoP jump (mm) | max ZMP error next (mm) |")
    print("|---|---|---|---|---|---|")
    for _, row in sorted(rows):
        print(row)
    if not rows:
        raise SystemExit(f"{a.log}: no lift-off found")


if __name__ == "__main__":
    main()
