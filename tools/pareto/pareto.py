#!/usr/bin/env python3
"""The best any velocity-limited controller can do on a singular pass: the Pareto front of peak
position error against peak orientation error.

Near a singularity part of the reference's motion is out of reach at joint speeds within the
limits, so a controller must accept some error; where it puts it (position, orientation) is a
choice. This script computes, for a reference recorded by `sroc simulate`, the least peak
orientation error a joint trajectory can have when its peak position error is capped at `P`
and every joint speed stays within its URDF limit:

    minimise   max_k |log(R(q_k) R_d,kᵀ)|
    subject to |p(q_k) − p_d,k| ≤ P,   |q_{k+1,i} − q_{k,i}| ≤ v_i Δt,   q at the window's ends fixed

over the knots `q_k` of a window `[t0, t1]` (the ends are taken from the starting run, which must
track exactly there). This is kinematics only: torque limits and dynamics can only make a real
controller worse, so each figure is what no controller honouring the speed limits can beat (up to
the optimiser finding the global optimum: SLSQP is local; it is started from the run given and
from every other run given, and the best is reported). Errors are evaluated at the knots.

Kinematics come from Pinocchio (an independent library), the reference from the run's
`xd, yd, zd, quat_d_*` columns. Requirements: `pip install pin scipy numpy` (and matplotlib for
`--plot`).

Example: docs/pareto.md gives the commands that made the runs (`sroc simulate`) and the front,
and the figures they gave:

    python3 tools/pareto/pareto.py --urdf robots/ur5_robot.urdf --tip tool0 \\
        --run runs/phys/timeseries.csv --t0 1.15 --t1 2.0 --caps 0.001,0.3,0.659 --json front.json
"""
import argparse
import csv
import json
import sys
import time

import numpy as np


def fail(message):
    """Bad input: the message names the file or argument; exit status 2, as the sroc CLI."""
    print(f"error: {message}", file=sys.stderr)
    sys.exit(2)


def load_run(path):
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    need = {"t", "xd", "yd", "zd", "quat_d_w", "quat_d_x", "quat_d_y", "quat_d_z", "position_error_m", "orientation_error_rad"}
    if rows and not need <= set(rows[0]):
        fail(f"{path}: not a sroc timeseries.csv (missing {', '.join(sorted(need - set(rows[0])))})")
    if not rows:
        fail(f"{path}: no rows")
    nq = sum(1 for k in rows[0] if k.startswith("q") and k[1:].isdigit())
    t = np.array([float(r["t"]) for r in rows])
    q = np.array([[float(r[f"q{i}"]) for i in range(1, nq + 1)] for r in rows])
    p = np.array([[float(r[k]) for k in ("xd", "yd", "zd")] for r in rows])
    quat = np.array([[float(r[k]) for k in ("quat_d_w", "quat_d_x", "quat_d_y", "quat_d_z")] for r in rows])
    pos = np.array([float(r["position_error_m"]) for r in rows])
    ori = np.array([float(r["orientation_error_rad"]) for r in rows])
    return t, q, p, quat, pos, ori


class Problem:
    def __init__(self, urdf, tip, t, p, quat, t0, t1, dt):
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        if not self.model.existFrame(tip):
            fail(f"{urdf}: no frame '{tip}'")
        self.fid = self.model.getFrameId(tip)
        self.vlim = np.array(self.model.velocityLimit)
        if not np.all(np.isfinite(self.vlim)) or np.any(self.vlim <= 0):
            fail(f"{urdf}: every joint needs a positive velocity limit")
        tick = t[1] - t[0]
        self.idx = [int(round((x - t[0]) / tick)) for x in np.arange(t0, t1 + 1e-9, dt)]
        if self.idx[-1] >= len(t):
            fail(f"--t1 {t1} is past the run's end {t[-1]}")
        self.n = len(self.idx) - 1
        self.dt = dt
        self.pd = [p[k] for k in self.idx]
        self.rd = [pin.Quaternion(*quat[k]).normalized().matrix() for k in self.idx]

    def errors(self, q, k):
        """Position error, its Jacobian, orientation error (world rotation vector), its Jacobian."""
        pin, m, d = self.pin, self.model, self.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        pose = d.oMf[self.fid]
        jac = pin.getFrameJacobian(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED)
        ep = pose.translation - self.pd[k]
        me = pose.rotation @ self.rd[k].T
        eo = pin.log3(me)
        # exp(ω) M: d log / dω = Jlog3(M) Mᵀ
        return ep, jac[:3], eo, pin.Jlog3(me) @ me.T @ jac[3:]

    def solve(self, q_start, cap):
        from scipy.optimize import minimize

        nq, n = self.model.nq, self.n
        qa, qb = q_start[0], q_start[-1]
        nv = nq * (n - 1)
        cache = {}

        def unpack(x):
            return np.vstack([qa, x[:nv].reshape(n - 1, nq), qb])

        def ev(x):
            key = x.tobytes()
            if key not in cache:
                qs = unpack(x)
                cache.clear()
                cache[key] = [self.errors(qs[k], k) for k in range(1, n)]
            return cache[key]

        def rows(x, which):
            g = np.zeros((n - 1, nv + 1))
            for k, (ep, jp, eo, jo) in enumerate(ev(x)):
                e, j = (eo, jo) if which == "o" else (ep, jp)
                g[k, nq * k:nq * k + nq] = -2 * e @ j
                if which == "o":
                    g[k, -1] = 2 * x[-1]
            return g

        speed = np.zeros((nq * n, nv + 1))
        c0 = np.zeros(nq * n)
        for k in range(n):
            for i in range(nq):
                r = nq * k + i
                if k + 1 <= n - 1:
                    speed[r, nq * k + i] += 1
                else:
                    c0[r] += qb[i]
                if k >= 1:
                    speed[r, nq * (k - 1) + i] -= 1
                else:
                    c0[r] -= qa[i]
        lim = np.tile(self.vlim, n) * self.dt
        cons = [
            {"type": "ineq", "fun": lambda x: lim - (speed @ x + c0), "jac": lambda x: -speed},
            {"type": "ineq", "fun": lambda x: lim + (speed @ x + c0), "jac": lambda x: speed},
            {"type": "ineq", "fun": lambda x: np.array([x[-1] ** 2 - eo @ eo for (_, _, eo, _) in ev(x)]),
             "jac": lambda x: rows(x, "o")},
            {"type": "ineq", "fun": lambda x: np.array([cap ** 2 - ep @ ep for (ep, _, _, _) in ev(x)]),
             "jac": lambda x: rows(x, "p")},
        ]
        x0 = np.concatenate([q_start[1:-1].ravel(), [0.0]])
        x0[-1] = max(np.linalg.norm(eo) for (_, _, eo, _) in ev(x0)) * 1.01 + 1e-6
        res = minimize(lambda x: x[-1], x0, jac=lambda x: np.eye(1, nv + 1, nv).ravel(), constraints=cons,
                       method="SLSQP", options={"maxiter": 400, "ftol": 1e-12})
        qs = unpack(res.x)
        e = ev(res.x)
        return {
            "converged": bool(res.success),
            "message": str(res.message),
            "iterations": int(res.nit),
            "peak_orientation_mrad": 1e3 * max(np.linalg.norm(eo) for (_, _, eo, _) in e),
            "peak_position_mm": 1e3 * max(np.linalg.norm(ep) for (ep, _, _, _) in e),
            "max_speed_ratio": float((np.abs(np.diff(qs, axis=0)) / self.dt / self.vlim).max()),
        }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--tip", required=True, help="the control point's frame in the URDF")
    ap.add_argument("--run", required=True, action="append",
                    help="timeseries.csv of a sroc simulate run (repeat: every run is a start; the first gives the window's ends)")
    ap.add_argument("--t0", type=float, required=True, help="window start [s]")
    ap.add_argument("--t1", type=float, required=True, help="window end [s]")
    ap.add_argument("--dt", type=float, default=0.005, help="knot spacing [s] (default 0.005)")
    ap.add_argument("--caps", required=True, help="comma-separated position-error caps [mm]")
    ap.add_argument("--label", action="append", default=[],
                    help="NAME=TIMESERIES: a controller's run to place beside the front (peak errors in the window)")
    ap.add_argument("--json", help="write the front here")
    ap.add_argument("--plot", help="write a PNG of the front here")
    a = ap.parse_args()
    if not (a.dt > 0 and a.t1 > a.t0):
        fail("--dt must be > 0 and --t1 > --t0")
    try:
        caps = [float(c) for c in a.caps.split(",")]
    except ValueError:
        fail(f"--caps: comma-separated millimetres expected, got '{a.caps}'")
    if not all(np.isfinite(c) and c > 0 for c in caps):
        fail("--caps: positive millimetres expected")
    t, q, p, quat, _, _ = load_run(a.run[0])
    prob = Problem(a.urdf, a.tip, t, p, quat, a.t0, a.t1, a.dt)
    starts = [load_run(r)[1][prob.idx] for r in a.run]
    front = []
    for cap in caps:
        best = None
        for path, qs in zip(a.run, starts):
            qs = qs.copy()
            qs[0], qs[-1] = starts[0][0], starts[0][-1]
            t1 = time.time()
            r = prob.solve(qs, cap * 1e-3)
            r.update(start=path, seconds=round(time.time() - t1, 1))
            print(json.dumps({"cap_mm": cap, **r}), file=sys.stderr, flush=True)
            feasible = r["converged"] and r["peak_position_mm"] <= cap * 1.01 and r["max_speed_ratio"] <= 1.01
            if feasible and (best is None or r["peak_orientation_mrad"] < best["peak_orientation_mrad"]):
                best = r
        front.append({"cap_mm": cap, "best": best})
    points = {}
    for lab in a.label:
        name, _, path = lab.rpartition("=")
        tt, _, _, _, pos, ori = load_run(path)
        w = (tt >= a.t0 - 1e-9) & (tt <= a.t1 + 1e-9)
        points[name] = {"peak_position_mm": 1e3 * pos[w].max(), "peak_orientation_mrad": 1e3 * ori[w].max()}
    out = {"urdf": a.urdf, "tip": a.tip, "window_s": [a.t0, a.t1], "dt_s": a.dt, "front": front, "controllers": points}
    text = json.dumps(out, indent=2)
    if a.json:
        open(a.json, "w").write(text + "\n")
    print(text)
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        fx = [f["best"]["peak_position_mm"] for f in front if f["best"]]
        fy = [f["best"]["peak_orientation_mrad"] for f in front if f["best"]]
        ax.plot(fx, fy, "k-o", label="best within the speed limits (optimised)")
        for name, pt in points.items():
            ax.plot(pt["peak_position_mm"], pt["peak_orientation_mrad"], "s", label=name)
        ax.set_xscale("symlog", linthresh=0.01)
        ax.set_xlabel("peak position error [mm]")
        ax.set_ylabel("peak orientation error [mrad]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)


if __name__ == "__main__":
    main()
