"""gaitlab's Python package against the CLI it wraps: the same scenario gives the same
summary, a dict and TOML text are the same scenario, errors carry the CLI's message, the GIL
is released while simulating, and the Fig. 8 example reproduces `gaitlab sweep`'s tables."""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import gaitlab

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("GAITLAB_BIN", ROOT / "target/release/gaitlab"))


def cli(*args, cwd=None):
    assert BIN.is_file(), f"build the CLI first (cargo build --release): {BIN}"
    return subprocess.run([str(BIN), *map(str, args)], check=True, capture_output=True, text=True, cwd=cwd)


def test_a_run_is_the_clis_run(tmp_path):
    r = gaitlab.run(set={"gait.steps": 3, "sim.settle": 0.3})
    cli("run", "--set", "gait.steps=3", "--set", "sim.settle=0.3", "-o", tmp_path / "run.mcap", "--summary", tmp_path / "s.json")
    want = json.loads((tmp_path / "s.json").read_text())
    assert r.summary == want
    # Every simulator step (0.5 ms) of the run, the 12 joints in JOINT_NAMES order.
    n = r.t.size
    assert n == round(want["duration_s"] / 5e-4)
    for a in (r.q, r.q_planned, r.qd, r.tau):
        assert a.shape == (n, 12)
    assert r.foot_wrench.shape == (n, 2, 6)
    # The summary's figures are over these samples: its raw peaks, and its RMS torque
    # recomputed here over the whole run.
    for k, j in enumerate(gaitlab.JOINT_NAMES):
        assert np.abs(r.tau[:, k]).max() == want["joints"][j]["peak_torque_nm"], j
        assert np.abs(r.qd[:, k]).max() == want["joints"][j]["peak_speed_rad_s"], j
        rms = np.sqrt(np.mean(r.tau[:, k] ** 2))
        assert abs(rms - want["sizing"]["joints"][j]["demand"]["rms_torque"]["whole_nm"]) < 1e-9 * (1 + rms), j
    # Standing at the end: the feet carry the weight (81.2 kg).
    fz = r.foot_wrench[-1, :, 2].sum()
    assert abs(fz - 81.2 * 9.80665) < 0.05 * 81.2 * 9.80665, fz
    # The measured ZMP tracks the planned one.
    d = np.hypot(*(r.zmp - r.zmp_planned).T)
    assert np.nanmax(d[r.t > 0.5]) < 0.1


def test_a_dict_toml_text_and_a_file_are_one_scenario(tmp_path):
    text = "[gait]\nsteps = 3\n"
    (tmp_path / "s.toml").write_text(text)
    a = gaitlab.plan({"gait": {"steps": 3}}, rate=200)
    b = gaitlab.plan(text, rate=200)
    c = gaitlab.plan(tmp_path / "s.toml", rate=200)
    assert np.array_equal(a.data, b.data) and np.array_equal(b.data, c.data)
    assert a.summary["steps"] == 3
    # The plan's own numbers: the CLI's plan CSV at the same rate.
    cli("plan", tmp_path / "s.toml", "-o", tmp_path / "plan.csv", "--rate", "200")
    rows = (tmp_path / "plan.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert len(rows) - 1 == a.t.size
    k = header.index("l_knee")
    knee = np.array([float(r.split(",")[k]) for r in rows[1:]])
    assert np.allclose(knee, a.q[:, gaitlab.JOINT_NAMES.index("l_knee")], atol=1e-8)


def test_bad_input_raises_the_clis_message(tmp_path):
    with pytest.raises(gaitlab.GaitlabError, match=r"gait\.h_ao = 5.*allowed"):
        gaitlab.plan(set={"gait.h_ao": 5.0})
    with pytest.raises(gaitlab.GaitlabError, match="no_such.toml"):
        gaitlab.run(tmp_path / "no_such.toml")
    with pytest.raises(gaitlab.GaitlabError, match="gait.no_such_key|no_such_key"):
        gaitlab.plan({"gait": {"no_such_key": 1}})
    with pytest.raises(TypeError):
        gaitlab.plan(42)


def test_the_gil_is_released_while_simulating():
    done = threading.Event()
    result = {}

    def work():
        result["r"] = gaitlab.run(set={"gait.steps": 3, "sim.settle": 0.3})
        done.set()

    t = threading.Thread(target=work)
    t.start()
    spins = 0
    while not done.is_set():
        spins += 1
    t.join()
    # Held for the whole run, the GIL would leave this thread a handful of turns (one per
    # switch interval at most before the call, none during it).
    assert spins > 10_000, spins
    assert result["r"].summary["outcome"] == "walked"


def test_the_fig8_example_reproduces_the_clis_study(tmp_path):
    sys.path.insert(0, str(ROOT / "python/examples"))
    import fig8

    study, rows = fig8.fig8(tmp_path / "py")
    cli("sweep", ROOT / "scenarios/sweeps/fig8_hip_height.toml", "-o", tmp_path / "cli")
    for f in ("summary.csv", "sizing.md", "summary.md"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    # The paper's effect: the low hip needs more knee torque.
    assert rows["c0001"]["knee_peak_steady_nm"] > rows["c0000"]["knee_peak_steady_nm"]
    assert len(study.table) == 2 * 12
