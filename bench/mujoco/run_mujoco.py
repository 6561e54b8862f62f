"""MuJoCo side of gaitlab's side-by-side step benchmark (run by hand through bench/run.sh).

Builds and checks the MuJoCo model of the shipped URDF, compiles the C driver
(hertz_bench.c, linked against the libmujoco of the `mujoco` wheel), runs every case and
prints a table of µs per step (median of the runs, thread CPU time) with sanity checks.
Results go to <out>/mujoco_results.json for bench/compare.py.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys

import mujoco

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import model as mjmodel  # noqa: E402
import synth_plan  # noqa: E402

JOINT_TYPES = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
DEFAULT_GAINS = "hip_yaw=300/5,hip_roll=800/20,hip_pitch=800/20,knee=800/20,ankle_pitch=600/8,ankle_roll=600/8"
G = 9.81
CHATTER_RAD_S = 1e-2  # RMS foot angular velocity over the last 0.5 s above this = chatter


# crates/sim ServoGains::nominal() (servo.rs, the default gains of every gaitlab run); at its
# default dt = 0.5 ms the step-size limits (Kd <= I/dt, Kp <= 0.5 I/dt^2, I = distal inertia
# about the axis) leave them unchanged; at 1 ms they cap ankle_pitch Kp to about 13450, and the
# explicit servo chatters there in gaitlab (docs/contact.md).
GAITLAB_GAINS = "hip_yaw=3000/10,hip_roll=20000/100,hip_pitch=20000/150,knee=20000/150,ankle_pitch=15000/20,ankle_roll=10000/20"


def parse_gains(text: str) -> tuple[list[float], list[float]]:
    if text == "gaitlab":
        text = GAITLAB_GAINS
    gains = {}
    for item in text.split(","):
        name, val = item.split("=")
        kp, kd = val.split("/")
        if name.strip() not in JOINT_TYPES:
            raise SystemExit(f"unknown joint type in --gains: {name}")
        gains[name.strip()] = (float(kp), float(kd))
    missing = [j for j in JOINT_TYPES if j not in gains]
    if missing:
        raise SystemExit(f"--gains lacks {missing}")
    kp = [gains[j][0] for _ in ("l", "r") for j in JOINT_TYPES]
    kd = [gains[j][1] for _ in ("l", "r") for j in JOINT_TYPES]
    return kp, kd


def compile_driver(out_dir: str) -> str:
    mjdir = os.path.dirname(mujoco.__file__)
    libs = sorted(f for f in os.listdir(mjdir) if f.startswith("libmujoco.so"))
    if not libs:
        raise SystemExit(f"no libmujoco.so* in {mjdir}")
    src = os.path.join(HERE, "hertz_bench.c")
    exe = os.path.join(out_dir, "hertz_bench")
    cmd = [
        os.environ.get("CC", "gcc"), "-O2", "-std=c11", "-Wall", "-Wextra",
        "-o", exe, src, f"-I{mjdir}/include", f"-L{mjdir}", f"-l:{libs[-1]}",
        f"-Wl,-rpath,{mjdir}", "-lm",
    ]
    subprocess.run(cmd, check=True)
    return exe


def write_stand_plan(path: str, duration: float) -> None:
    row = synth_plan.pose(0.0, "stand", 1.0, 0.0, 0.0, 1.0)
    with open(path, "w") as f:
        f.write("t," + ",".join(synth_plan.JOINT_NAMES) + "\n")
        for t in (0.0, duration):
            f.write(f"{t:.6f}," + ",".join(f"{v:.9f}" for v in row) + "\n")


# Contact-law presets. Command-line values override a preset's entry when given.
#   tanh:    the law: regularised Coulomb friction, every force explicit.
#   bristle: the law crates/sim/src/contact.rs implements (bristle friction with stiction,
#            damping of the normal bracket and of the bristle solved semi-implicitly in
#            contact space by Newton, world.rs); values = its ContactParams::default() when
#            this was written. --implicit linear: one linearised solve instead of Newton.
#            Newton is warm-started from the previous step's damping forces, as crates/sim
#            does since issue 8 (--cold-start: from the explicit force g(v), as before).
LAWS = {
    "tanh": dict(friction="tanh", implicit="off", E=1e7, R=0.02, Cr=0.5, vt=0.5, mu=0.8, vf=0.1, kb=5e4, cb=300.0),
    "bristle": dict(friction="bristle", implicit="newton", E=1e7, R=0.02, Cr=0.5, vt=0.1, mu=0.8, vf=0.1, kb=5e4,
                    cb=300.0, warm=True),
}


def law_of(name: str, a) -> dict:
    if name not in LAWS:
        raise SystemExit(f"unknown law {name!r}; known: {', '.join(LAWS)}")
    law = dict(LAWS[name])
    for k in ("E", "R", "Cr", "vt", "mu", "vf", "kb", "cb"):
        v = getattr(a, k)
        if v is not None:
            law[k] = v
    if a.implicit:
        law["implicit"] = a.implicit
    if a.cold_start:
        law["warm"] = False
    law["name"] = name
    return law


def law_text(law: dict) -> str:
    fr = (f"tanh friction v_f {law['vf']:g} m/s" if law["friction"] == "tanh"
          else f"bristle friction k_b {law['kb']:g} N/m c_b {law['cb']:g} N s/m")
    return (f"{law['name']}: E {law['E']:g} Pa, R {law['R']:g} m, Cr {law['Cr']:g}, v_t {law['vt']:g} m/s, "
            f"mu {law['mu']:g}, {fr}, damping "
            f"{ {'off': 'explicit', 'linear': 'semi-implicit (one linear solve)', 'newton': 'semi-implicit (Newton)'}[law['implicit']] }"
            f"{', warm-started' if law.get('warm') and law['implicit'] == 'newton' else ''}")


def hertz_static_check(res: dict, law: dict, mass: float) -> dict:
    """Per-sphere static penetration predicted from statics + Hertz vs the simulated one.

    Statics: the ground forces carry the weight and their centre of pressure lies under the
    mass centre; by the left-right symmetry of the standing case each foot carries W/2, split
    between its toe pair and heel pair by the lever rule about the mass centre's x. Hertz:
    delta = (F / (0.733 E sqrt R))^(2/3) for one sphere."""
    w = mass * G
    kn = 0.733 * law["E"] * law["R"] ** 0.5
    xs = [c[0] for c in res["end_sphere_center"]]
    x_toe, x_heel = max(xs), min(xs)
    xc = res["end_com"][0]
    f_toe = 0.5 * w * (xc - x_heel) / (x_toe - x_heel) / 2.0
    f_heel = 0.5 * w / 2.0 - f_toe
    errs = []
    for c, dlt in zip(res["end_sphere_center"], res["end_sphere_penetration"]):
        f = f_toe if abs(c[0] - x_toe) < abs(c[0] - x_heel) else f_heel
        pred = (f / kn) ** (2.0 / 3.0)
        errs.append((dlt - pred) / pred)
    return dict(
        weight=w,
        force_sum=res["end_normal_force_sum"],
        delta_pred_toe=(f_toe / kn) ** (2 / 3),
        delta_pred_heel=(f_heel / kn) ** (2 / 3),
        delta_equal_share=(w / 8 / kn) ** (2 / 3),
        delta_rel_err_max=max(abs(e) for e in errs),
    )


def run_case(exe: str, model_xml: str, contact: str, plan: str, runs: int, law: dict, kp, kd, dt: float,
             duration: float | None, trace: str | None, start: str = "static") -> dict:
    cmd = [
        exe, "--model", model_xml, "--contact", contact, "--plan", plan, "--dt", repr(dt), "--runs", str(runs),
        "--E", repr(law["E"]), "--R", repr(law["R"]), "--Cr", repr(law["Cr"]), "--vt", repr(law["vt"]),
        "--mu", repr(law["mu"]), "--vf", repr(law["vf"]), "--friction", law["friction"], "--kb", repr(law["kb"]),
        "--cb", repr(law["cb"]), "--kp", ",".join(map(repr, kp)), "--kd", ",".join(map(repr, kd)),
    ]
    cmd += ["--implicit", law["implicit"], "--start", start]
    if law.get("warm") and law["implicit"] == "newton":
        cmd += ["--warm-start"]
    if duration:
        cmd += ["--duration", repr(duration)]
    if trace:
        cmd += ["--trace", trace]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    res = json.loads(out)
    res["us_per_step"] = statistics.median(res["cpu_us_per_step"])
    res["rtf"] = dt / (res["us_per_step"] * 1e-6)
    res["command"] = " ".join(cmd)
    return res


def callgrind_per_step(cmd: list[str], dt: float, d1: float, d2: float, out_dir: str, tag: str) -> dict | None:
    """Instructions per step (valgrind --tool=callgrind), independent of machine load.

    Runs the driver with --runs 1 for durations d1 and d2 (each run = one timed pass + one
    diagnostic pass) and divides the difference by the step difference, so loading and setup
    cancel out. Also returns the inclusive share of the contact callback (hertz_passive)."""
    if not shutil.which("valgrind") or not shutil.which("callgrind_annotate"):
        return None
    base = [x for x in cmd]
    i = base.index("--runs")
    base[i + 1] = "1"
    if "--trace" in base:
        j = base.index("--trace")
        del base[j:j + 2]
    if "--duration" in base:
        j = base.index("--duration")
        del base[j:j + 2]
    tot, cb = [], []
    for dur in (d1, d2):
        f = os.path.join(out_dir, f"callgrind_{tag}_{dur:g}s.out")
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={f}"] + base + ["--duration", repr(dur)],
                       check=True, capture_output=True)
        ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", f], check=True, capture_output=True,
                             text=True).stdout
        m = re.search(r"([\d,]+)\s+(?:\([^)]*\)\s+)?PROGRAM TOTALS", ann)
        tot.append(int(m.group(1).replace(",", "")))
        m = re.search(r"^\s*([\d,]+)\s+(?:\([^)]*\)\s+)?\S*:hertz_passive\b", ann, re.M)
        cb.append(int(m.group(1).replace(",", "")) if m else 0)
    steps = 2 * (round(d2 / dt) - round(d1 / dt))
    return dict(ir_per_step=(tot[1] - tot[0]) / steps, contact_ir_per_step=(cb[1] - cb[0]) / steps,
                window=[d1, d2])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--urdf", default="assets/huang2001_biped.urdf")
    ap.add_argument("--out", default="target/bench")
    ap.add_argument("--plan", help="walking plan CSV (t + 12 joint columns); default: a synthetic one")
    ap.add_argument("--dt", type=float, default=0.001, help="time step of the cases, s")
    ap.add_argument("--stable-dt", type=float, default=0.0005,
                    help="extra cases of every law at this dt (0 = skip), s")
    ap.add_argument("--stand-duration", type=float, default=10.0, help="s")
    ap.add_argument("--walk-duration", type=float, default=0.0, help="s (0 = the plan's length)")
    ap.add_argument("--runs", type=int, default=3, help="timed runs per case (the median is reported)")
    ap.add_argument("--laws", default="tanh,bristle", help=f"comma-separated presets among {', '.join(LAWS)}")
    ap.add_argument("--E", type=float, help="Young's modulus of the Hertz law, Pa (preset: 1e7)")
    ap.add_argument("--R", type=float, help="sphere radius in the Hertz constant, m (preset: 0.02)")
    ap.add_argument("--Cr", type=float, help="coefficient of restitution (preset: 0.5)")
    ap.add_argument("--vt", type=float, help="damping velocity scale v_t, m/s (presets: tanh 0.5, bristle 0.1)")
    ap.add_argument("--mu", type=float, help="friction coefficient (preset: 0.8)")
    ap.add_argument("--vf", type=float, help="tanh friction regularisation velocity v_f, m/s (preset: 0.1)")
    ap.add_argument("--kb", type=float, help="bristle stiffness per sphere, N/m (preset: 5e4)")
    ap.add_argument("--cb", type=float, help="bristle damping per sphere, N s/m (preset: 300)")
    ap.add_argument("--implicit", choices=("off", "linear", "newton"),
                    help="damping treatment for every law (presets: tanh off, bristle newton)")
    ap.add_argument("--gains", default=DEFAULT_GAINS,
                    help="joint=kp/kd,... (N m/rad, N m s/rad), or 'gaitlab' for crates/sim's defaults "
                         f"({GAITLAB_GAINS})")
    ap.add_argument("--start", choices=("static", "touch"), default="static",
                    help="Hertz cases start with the lowest spheres at their static penetration (like "
                         "crates/sim) or just touching")
    ap.add_argument("--cold-start", action="store_true",
                    help="Newton from the explicit force g(v), not from the previous step's forces")
    ap.add_argument("--no-mjcontact", action="store_true", help="skip the MuJoCo-own-contact context rows")
    ap.add_argument("--no-callgrind", action="store_true", help="skip the instruction counts (valgrind)")
    a = ap.parse_args()

    os.makedirs(a.out, exist_ok=True)
    kp, kd = parse_gains(a.gains)
    laws = [law_of(n.strip(), a) for n in a.laws.split(",") if n.strip()]
    print(f"MuJoCo {mujoco.__version__} (libmujoco {mujoco.mj_versionString()}), out dir {a.out}")

    models = mjmodel.write_models(a.urdf, a.out, a.dt, laws[0]["mu"])
    summ = models["hertz"][1]
    print(f"model check vs {a.urdf}: OK: total mass {summ['total_mass']:.6f} kg, {summ['nbody']} bodies, "
          f"nq {summ['nq']} nv {summ['nv']}, {summ['spheres']} sole spheres; masses, COMs, inertia tensors, "
          f"joint axes/limits/efforts equal to the URDF; sphere centres at q = 0, trunk at z = 0.7:")
    for line in summ["fk"]:
        print("    " + line)

    exe = compile_driver(a.out)
    stand_csv = os.path.join(a.out, "plan_stand.csv")
    write_stand_plan(stand_csv, a.stand_duration)
    if a.plan:
        walk_csv, walk_src = a.plan, a.plan
    else:
        walk_csv = os.path.join(a.out, "plan_synthetic.csv")
        subprocess.run([sys.executable, os.path.join(HERE, "synth_plan.py"), "-o", walk_csv], check=True)
        walk_src = "synthetic stepping in place (bench/mujoco/synth_plan.py)"

    hx, mx = models["hertz"][0], models["mjcontact"][0]
    cases = []  # (case, contact, xml, plan, dt, law)
    for i, law in enumerate(laws):
        cases += [("standing", "hertz", hx, stand_csv, a.dt, law), ("walking", "hertz", hx, walk_csv, a.dt, law)]
        if a.stable_dt > 0 and a.stable_dt != a.dt:
            cases += [("standing", "hertz", hx, stand_csv, a.stable_dt, law),
                      ("walking", "hertz", hx, walk_csv, a.stable_dt, law)]
    if not a.no_mjcontact:
        cases += [("standing", "mujoco", mx, stand_csv, a.dt, laws[0]), ("walking", "mujoco", mx, walk_csv, a.dt, laws[0])]
    # cost split: the same step without any ground (the robot falls; only the timing is used)
    cases.append(("nofloor", "none", hx, stand_csv, a.dt, laws[0]))

    load_start = os.getloadavg()
    results = []
    for name, contact, xml, plan, dt, law in cases:
        dur = a.walk_duration if name == "walking" and a.walk_duration > 0 else None
        lname = law["name"] if contact == "hertz" else contact
        tag = f"{name}_{lname}_dt{dt * 1e3:g}ms"
        r = run_case(exe, xml, contact, plan, a.runs, law, kp, kd, dt, dur, os.path.join(a.out, f"trace_{tag}.csv"),
                     a.start)
        r.update(case=name, tag=tag, law_name=lname)
        if not a.no_callgrind:
            total = r["duration"]
            d1, d2 = (0.2 * total, total) if name == "walking" else (0.2 * total, 0.6 * total)
            r["callgrind"] = callgrind_per_step(r["command"].split(" "), dt, d1, d2, a.out, tag)
        if name == "standing" and contact == "hertz":
            r["static"] = hertz_static_check(r, law, summ["total_mass"])
        r["chatter"] = r["foot_angvel_rms_last_0_5s"] > CHATTER_RAD_S and name == "standing"
        r["fell"] = (r["trunk_z_min"] < 0.5 or r["tilt_max_rad"] > 0.5) and contact != "none"
        results.append(r)

    print("\nlaws:")
    for law in laws:
        print("  " + law_text(law))
    print(f"  mujoco: MuJoCo's own soft contacts (default solref/solimp, pyramidal cone, condim 3, friction "
          f"{laws[0]['mu']:g}) between the 8 spheres and a floor plane")
    print(f"gains {a.gains}; walking plan: {walk_src}")
    load_end = os.getloadavg()
    print(f"machine: {os.cpu_count()} CPUs, load average (1 min) {load_start[0]:.2f} at the start, "
          f"{load_end[0]:.2f} at the end (thread CPU times grow when other jobs share the cores; "
          f"instruction counts do not)")
    print(f"timing: thread CPU time of the step loop (servo + mj_step), median of {a.runs} runs; kIr/step: "
          f"thousands of instructions per step (callgrind, load-independent), contact = share in the callback\n")
    hdr = (f"{'case':9} {'contact':22} {'dt ms':>6} {'us/step':>8} {'runs (us)':>20} {'RTF':>6} "
           f"{'kIr/step':>8} {'contact':>7}  sanity")
    print(hdr)
    print("-" * len(hdr))
    for r in results:
        cname = {"hertz": f"Hertz ({r['law_name']})", "mujoco": "MuJoCo soft contacts",
                 "none": "none (no ground)"}[r["contact"]]
        runs = "/".join(f"{x:.2f}" for x in r["cpu_us_per_step"])
        cg = r.get("callgrind")
        share = (f"{100 * cg['contact_ir_per_step'] / cg['ir_per_step']:6.0f}%" if cg and r["contact"] == "hertz"
                 else f"{'-':>7}")
        cgs = f"{cg['ir_per_step'] / 1e3:8.1f} {share}" if cg else f"{'-':>8} {'-':>7}"
        head = (f"{r['case']:9} {cname:22} {r['dt'] * 1e3:6.2f} {r['us_per_step']:8.2f} {runs:>20} "
                f"{r['rtf']:5.0f}x {cgs}")
        if r["contact"] == "none":
            print(f"{head}  servo + mj_step without any contact: the cost of everything but the ground")
            continue
        te = r["trunk_end"]
        san = (f"trunk z end {te[2]:.4f} m (min {r['trunk_z_min']:.4f}), drift ({te[0]:+.3f}, {te[1]:+.3f}) m, "
               f"tilt max {r['tilt_max_rad']:.3f} rad, foot w_rms {r['foot_angvel_rms_last_0_5s']:.2g} rad/s")
        if r["case"] == "walking":
            san += f", single support {r['steps_single_support']}/{r['steps']} steps"
        if r["contact"] == "hertz" and r["implicit_solves"]:
            san += f", {r['newton_iterations'] / r['implicit_solves']:.2f} Newton its/solve"
        flags = (" FELL" if r["fell"] else "") + (" CHATTER" if r["chatter"] else "")
        print(f"{head}  {san}{flags}")
    print()
    for r in results:
        if "static" in r:
            s = r["static"]
            print(f"static check ({r['tag']}): sum F_n {s['force_sum']:.3f} N vs weight {s['weight']:.3f} N; "
                  f"penetration mean {r['end_penetration_mean'] * 1e3:.4f} mm (min {r['end_penetration_min'] * 1e3:.4f}, "
                  f"max {r['end_penetration_max'] * 1e3:.4f}); Hertz prediction from statics: toe "
                  f"{s['delta_pred_toe'] * 1e3:.4f} mm, heel {s['delta_pred_heel'] * 1e3:.4f} mm "
                  f"(equal share W/8: {s['delta_equal_share'] * 1e3:.4f} mm); worst sphere error "
                  f"{s['delta_rel_err_max'] * 100:.2f} %" + ("  [feet chatter: not static]" if r["chatter"] else ""))
    with open(os.path.join(a.out, "mujoco_results.json"), "w") as f:
        json.dump(dict(mujoco=mujoco.__version__, laws=laws, gains=a.gains, kp=kp, kd=kd, walking_plan=walk_src,
                       plans=dict(standing=os.path.abspath(stand_csv), walking=os.path.abspath(walk_csv)),
                       loadavg=[load_start, load_end], cases=results), f, indent=1)
    print(f"\nwrote {os.path.join(a.out, 'mujoco_results.json')} and trace_*.csv (joint angles every 10 steps)")


if __name__ == "__main__":
    main()
