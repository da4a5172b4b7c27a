"""The closed loop on MuJoCo (examples/mujoco/closed_loop.py) against sroc's own: the PUMA wrist
escape and the UR5 wrist crossing, sr-osc and osc-dls, RK4 in both plants. MuJoCo's q(t) must
match `sroc simulate`'s within 1e-6 rad over the whole run, and the summaries must agree."""
import subprocess
import sys

import numpy as np
import pytest

import sroc
from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import closed_loop  # noqa: E402

CASES = [
    (ROOT / "scenarios" / "wrist-escape.toml", "sr-osc"),
    (ROOT / "scenarios" / "wrist-escape.toml", "osc-dls"),
    (ROOT / "examples" / "mujoco" / "ur5-wrist-crossing.toml", "sr-osc"),
    (ROOT / "examples" / "mujoco" / "ur5-wrist-crossing.toml", "osc-dls"),
]


@pytest.mark.parametrize("path, controller", CASES, ids=[f"{p.stem}-{c}" for p, c in CASES])
def test_mujoco_plant_reproduces_sroc_simulate(path, controller, sroc_bin, tmp_path):
    mjcf = None
    if "ur5" in path.name:  # the UR5 through the command-line export, as the README shows
        mjcf = tmp_path / "ur5.xml"
        subprocess.run([str(sroc_bin), "export", "mjcf", "--robot", str(ROOT / "robots/ur5_robot.urdf"), "--out", str(mjcf)], check=True)
    summary, ts, _ = closed_loop.run(path, controller, mjcf)
    ref, ts_ref = sroc.simulate(path, controller)
    assert len(ts["t"]) == len(ts_ref["t"]) == sroc.Scenario.load(path).ticks + 1
    worst, _ = closed_loop.compare(ts, ts_ref)
    print(f"{path.stem} {controller}: max |q_mujoco - q_sroc| = {worst:.2e} rad")
    assert worst < 1e-6
    assert summary["plant"] == "mujoco" and not summary["diverged"]
    assert set(ref) <= set(summary)
    for k in ["max_position_error_m", "max_orientation_error_rad", "rms_position_error_m", "exit_error_m", "final_position_error_m"]:
        if ref[k] is None:
            assert summary[k] is None
        else:
            assert summary[k] == pytest.approx(ref[k], rel=1e-4, abs=1e-9), k
    for k in ["region_exits", "unhealthy_ticks", "time_in_region_s", "saturated_fraction", "controller", "scenario", "robot"]:
        assert summary[k] == ref[k], k
    # The q(t) is a real motion, not a standing arm.
    assert np.ptp(ts["q"], axis=0).max() > 0.25


def test_the_example_script_writes_its_outputs(tmp_path):
    out = tmp_path / "out"
    assert closed_loop.main([str(ROOT / "scenarios" / "wrist-escape.toml"), "--out", str(out)]) == 0
    import json

    s = json.loads((out / "summary.json").read_text())
    assert s["max_abs_dq_vs_sroc_rad"] < 1e-6 and s["region_exits"] == 1
    assert (out / "comparison.png").stat().st_size > 10_000
