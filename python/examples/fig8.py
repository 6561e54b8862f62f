"""The paper's Fig. 8 from Python: the knee needs more torque at the low hip.

    python python/examples/fig8.py [OUT]

Runs scenarios/sweeps/fig8_hip_height.toml (H_hmax / H_hmin 0.83 / 0.82 m against 0.80 /
0.79 m, dt 0.25 ms) into OUT (default: a temporary folder) and prints, per case, the knees'
10 ms-window peak over the steady steps and their RMS there, as `gaitlab sweep` tabulates them.
"""

import sys
import tempfile
from pathlib import Path

import gaitlab

ROOT = Path(__file__).resolve().parents[2]


def fig8(out):
    study = gaitlab.sweep(ROOT / "scenarios/sweeps/fig8_hip_height.toml", out)
    rows = {}
    for case, s in study.cases.items():
        rows[case] = {
            "knee_peak_steady_nm": max(s["joints"][j]["peak_torque_window_steady_nm"] for j in ("l_knee", "r_knee")),
            "knee_rms_steady_nm": max(s["sizing"]["joints"][j]["demand"]["rms_torque"]["steady_nm"] for j in ("l_knee", "r_knee")),
        }
    return study, rows


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "fig8"
    study, rows = fig8(out)
    for case, r in rows.items():
        print(f"{case}: knee steady 10 ms peak {r['knee_peak_steady_nm']:.1f} N m, steady RMS {r['knee_rms_steady_nm']:.1f} N m")
    hi, lo = rows["c0000"], rows["c0001"]
    print(f"low hip / high hip, knee peak: {lo['knee_peak_steady_nm'] / hi['knee_peak_steady_nm']:.3f}")
    print(f"written to {out}")
