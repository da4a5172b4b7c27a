#!/usr/bin/env python3
"""sroc as the controller of a MuJoCo simulation.

Runs a scenario file (``scenarios/*.toml``, ``examples/mujoco/*.toml``) with MuJoCo as the plant:
the scenario's robot exported to MJCF (``sroc export mjcf`` / ``Robot.to_mjcf``), ``mj_step`` at the
scenario's plant step (0.2 ms, RK4), the sroc controller at the control rate (1 kHz) with a
zero-order hold of its torque, the scenario's reference trajectory (with the preview the controller
asks for) and torque saturation. Writes to ``--out``:

* ``summary.json``: the fields of ``sroc simulate``'s, computed by the same code
  (``sroc.Recorder``), plus ``plant`` = ``"mujoco"``, ``mujoco_version`` and the agreement with
  ``sroc simulate`` (``max_abs_dq_vs_sroc_rad``: the largest |q_mujoco(t) − q_sroc(t)| over the run);
* ``comparison.png``: q(t) of both plants, |Δq|(t), and the task errors of both;
* with ``--render``: ``strip.png``, frames of the motion rendered offscreen (EGL or OSMesa).

    python examples/mujoco/closed_loop.py scenarios/wrist-escape.toml --out out/mujoco/wrist-escape
    python examples/mujoco/closed_loop.py examples/mujoco/ur5-wrist-crossing.toml --controller osc-dls \\
        --mjcf out/mujoco/ur5.xml --out out/mujoco/ur5-osc-dls
"""
import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

import sroc

MAX_SPEED = 50.0  # rad/s: the divergence rule of sroc's own loop (crates/sroc-sim/src/run.rs)
INTEGRATORS = {"rk4": "RK4", "semi-implicit-euler": "Euler"}


def load_mujoco(scenario, mjcf=None):
    """The MuJoCo model of the scenario's plant, with its plant step and integrator."""
    import mujoco

    if mjcf is None:
        xml = scenario.plant_robot.to_mjcf(timestep=scenario.plant_dt, integrator=INTEGRATORS[scenario.integrator])
        model = mujoco.MjModel.from_xml_string(xml)
    else:
        model = mujoco.MjModel.from_xml_path(str(mjcf))
        model.opt.timestep = scenario.plant_dt
        model.opt.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + INTEGRATORS[scenario.integrator].upper())
    if model.nq != scenario.robot.dof or model.nu != scenario.robot.dof:
        raise ValueError(f"{mjcf}: {model.nq} joints and {model.nu} motors, expected {scenario.robot.dof} of each")
    return model


def run(scenario_path, controller=None, mjcf=None, frames=None):
    """Closes the loop of ``scenario_path`` on MuJoCo; returns ``(summary, timeseries, frames)``.

    ``controller``: a registered name overriding the scenario's (its options kept). ``frames``:
    times (s) at which to keep a copy of ``qpos`` (for rendering).
    """
    import mujoco

    sc = sroc.Scenario.load(scenario_path)
    if sc.noise != (0.0, 0.0) or sc.delay_ticks or np.any(sc.coulomb):
        raise NotImplementedError("this example closes the loop without measurement noise, delay or Coulomb friction")
    ctl = sc.controller(controller)
    if ctl.kind != "torque":
        raise NotImplementedError(f"{ctl.name} commands joint velocities; this example drives MuJoCo's motors with torques")
    model = load_mujoco(sc, mjcf)
    data = mujoco.MjData(model)
    data.qpos[:] = sc.q0
    data.qvel[:] = 0.0
    tau_max = np.asarray(sc.robot.limits.torque) if sc.saturation == "limits" else np.full(sc.robot.dof, np.inf)
    rec = sc.recorder(ctl)
    dt, substeps, ticks = sc.control_dt, sc.substeps, sc.ticks
    want = sorted(frames or [])
    kept = []
    diagnosis = None
    for k in range(ticks + 1):
        t = k * dt
        q, qd = data.qpos.copy(), data.qvel.copy()
        while want and want[0] <= t + 1e-12:
            kept.append((want.pop(0), q.copy()))
        reference = sc.reference(t, ctl.preview_horizon)
        tau, diag = ctl.tick(q, qd, reference)
        applied = np.clip(tau, -tau_max, tau_max)  # zero-order hold of the saturated torque
        data.ctrl[:] = applied
        qdd = None
        if k < ticks:
            mujoco.mj_forward(model, data)
            qdd = data.qacc.copy()
            for _ in range(substeps):
                mujoco.mj_step(model, data)
        rec.add(t, q, qd, applied, reference, diag, qdd=qdd, saturated=bool(np.any(applied != tau)))
        speed = np.max(np.abs(data.qvel))
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            diagnosis = f"state became non-finite at t = {t:.4f} s"
        elif speed > MAX_SPEED:
            diagnosis = f"joint speed {speed:.1f} rad/s exceeded {MAX_SPEED:.0f} rad/s at t = {t:.4f} s"
        if diagnosis:
            break
    summary = rec.summary(diagnosis)
    summary["plant"] = "mujoco"
    summary["mujoco_version"] = mujoco.__version__
    return summary, rec.timeseries(), kept


def compare(ts_mujoco, ts_sroc):
    """The largest |q_mujoco(t) − q_sroc(t)| over the common ticks, and its time series."""
    k = min(len(ts_mujoco["t"]), len(ts_sroc["t"]))
    dq = np.max(np.abs(ts_mujoco["q"][:k] - ts_sroc["q"][:k]), axis=1)
    return float(np.max(dq)), dq


def plot(path, title, ts_m, ts_s, dq):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = len(dq)
    t = ts_m["t"][:k]
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for i in range(ts_m["q"].shape[1]):
        (line,) = ax[0].plot(t, ts_m["q"][:k, i], lw=2.2, alpha=0.55, label=f"q{i + 1} MuJoCo")
        ax[0].plot(t, ts_s["q"][:k, i], "--", lw=1.0, color=line.get_color(), label=f"q{i + 1} sroc")
    ax[0].set_ylabel("q [rad]")
    ax[0].legend(ncol=6, fontsize=7, loc="best")
    ax[0].set_title(title)
    ax[1].semilogy(t, np.maximum(dq, 1e-17), color="k")
    ax[1].set_ylabel("max |q_MuJoCo − q_sroc| [rad]")
    ax[2].semilogy(t, np.maximum(ts_m["position_error"][:k], 1e-9), label="position error, MuJoCo [m]")
    ax[2].semilogy(t, np.maximum(ts_s["position_error"][:k], 1e-9), "--", label="position error, sroc [m]")
    ax[2].semilogy(t, np.maximum(ts_m["orientation_error"][:k], 1e-9), label="orientation error, MuJoCo [rad]")
    ax[2].semilogy(t, np.maximum(ts_s["orientation_error"][:k], 1e-9), "--", label="orientation error, sroc [rad]")
    region = ts_m["in_region"][:k]
    for a in ax:
        a.fill_between(t, 0, 1, where=region, transform=a.get_xaxis_transform(), color="orange", alpha=0.15, lw=0)
        a.grid(alpha=0.3)
    ax[2].legend(fontsize=7)
    ax[2].set_xlabel("t [s]  (shaded: in a singular region)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def render_strip(path, model, frames, width=320, height=240):
    """Renders ``frames`` [(t, qpos)] offscreen side by side; returns None or why it failed."""
    import mujoco

    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as e:  # no EGL/OSMesa context on this machine
        return f"{type(e).__name__}: {e}"
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    data.qpos[:] = frames[0][1]
    mujoco.mj_forward(model, data)
    cam.lookat[:] = data.site("control_point").xpos
    cam.distance, cam.azimuth, cam.elevation = 0.9, 150.0, -25.0
    images = []
    for _, q in frames:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, cam)
        images.append(renderer.render().copy())
    renderer.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, len(images), figsize=(2.6 * len(images), 2.3))
    for a, img, (t, _) in zip(np.atleast_1d(ax), images, frames):
        a.imshow(img)
        a.set_title(f"t = {t:.2f} s", fontsize=9)
        a.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return None


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", type=Path)
    p.add_argument("--controller", help="run this registered controller instead of the scenario's (torque-level)")
    p.add_argument("--mjcf", type=Path, help="MJCF file of the robot (`sroc export mjcf`); default: exported on the fly")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--render", action="store_true", help="also write strip.png (offscreen rendering)")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    sc = sroc.Scenario.load(a.scenario)
    frames = list(np.linspace(0.0, sc.duration, 6)) if a.render else None
    summary, ts, kept = run(a.scenario, a.controller, a.mjcf, frames)
    ref_summary, ts_sroc = sroc.simulate(a.scenario, a.controller)
    worst, dq = compare(ts, ts_sroc)
    summary["max_abs_dq_vs_sroc_rad"] = worst
    summary["sroc_simulate_max_position_error_m"] = ref_summary["max_position_error_m"]
    if a.render:
        why = render_strip(a.out / "strip.png", load_mujoco(sc, a.mjcf), kept)
        summary["render"] = "strip.png" if why is None else f"offscreen rendering failed: {why}"
    (a.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    title = f"{sc.name}, {summary['controller']}: MuJoCo {summary['mujoco_version']} vs sroc simulate (max |Δq| = {worst:.2e} rad)"
    plot(a.out / "comparison.png", title, ts, ts_sroc, dq)
    print(f"{sc.name} / {summary['controller']}: diverged={summary['diverged']}, "
          f"max position error {summary['max_position_error_m']:.3e} m, "
          f"max orientation error {summary['max_orientation_error_rad']:.3e} rad, "
          f"max |q_mujoco - q_sroc| = {worst:.3e} rad -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
