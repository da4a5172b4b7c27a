"""The bindings against the Rust results (`sroc inspect/singularities/simulate --json`), the
batch forms against the single ones, the error mapping, and the controller options and help."""
import json
import subprocess

import numpy as np
import pytest

import sroc
from conftest import ROOT, UR5, close, states

ROBOTS = ["puma560", "puma560-std", "planar2", str(UR5)]


@pytest.mark.parametrize("name", ROBOTS)
def test_inspect_values_equal_the_cli(name, cli):
    r = sroc.Robot.load(name)
    for q, qd, _, _ in states(r.dof, 4, 1):
        j = cli("inspect", "--robot", name, "--q", ",".join(repr(float(x)) for x in q), "--qd", ",".join(repr(float(x)) for x in qd))
        T = r.fk(q)
        close(T[:3, 3], j["position"], 1e-14)
        close(T[:3, :3], j["rotation"], 1e-14)
        close(r.jacobian(q), j["jacobian"], 1e-14)
        close(r.mass_matrix(q), j["mass_matrix"], 1e-14)
        close(r.gravity(q), j["gravity"], 1e-14)
        close(r.coriolis(q, qd), j["coriolis"], 1e-14)
        assert r.dof == j["dof"] and r.control_point == j["control_point"]


@pytest.mark.parametrize("q", ["qz", "0.3,-0.5,0.4,0.7,1.1,-0.4", "0,-0.7,1.5707963,0,0.5,0"])
def test_singularities_equal_the_cli(q, cli):
    r = sroc.Robot.load("puma560")
    qv = r.pose(q) if q == "qz" else np.array([float(x) for x in q.split(",")])
    j = cli("singularities", "--robot", "puma560", "--q", q)
    s = r.singularities(qv)
    assert s.measure_kind == j["measure_kind"] and s.rank_loss == j["rank_loss"] and s.catalog == j["catalog"]
    close(s.measure, j["measure"], 1e-14)
    close(s.singular_values, j["singular_values"], 1e-14)
    close(s.lost_directions, np.reshape(j["svd_directions"], (-1, 6)), 1e-14)
    close(s.null_motions, np.reshape(j["null_motions"], (-1, 6)), 1e-14)
    assert [e.name for e in s.entries] == [e["name"] for e in j["singularities"]]
    for e, je in zip(s.entries, j["singularities"]):
        assert (e.type, e.active, e.associated_joint, e.classified_type) == (je["type"], je["active"], je["associated_joint"], je["classified_type"])
        close(e.measure, je["measure"], 1e-14)
        close(e.direction, je["direction_base"], 1e-14)
    assert s.active == [e["name"] for e in j["singularities"] if e["active"]]


def test_measures_are_consistent_with_the_svd():
    r = sroc.Robot.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    m = r.measures(q)
    close(m.u @ np.diag(m.singular_values) @ m.v.T, m.task_jacobian, 1e-12)
    close(m.task_jacobian, r.jacobian(q), 1e-15)
    close(m.s, np.linalg.det(r.jacobian(q)), 1e-12)
    close(m.sigma_min, m.singular_values[-1], 0)
    assert m.task_rows == ["vx", "vy", "vz", "wx", "wy", "wz"]


@pytest.mark.parametrize("name", ROBOTS)
def test_batch_forms_equal_the_single_ones(name):
    r = sroc.Robot.load(name)
    st = states(r.dof, 300, 2)
    Q, QD, QDD, TAU = (np.array([s[k] for s in st]) for k in range(4))
    batch = {
        "fk": r.fk(Q), "jacobian": r.jacobian(Q), "mass_matrix": r.mass_matrix(Q), "gravity": r.gravity(Q),
        "coriolis": r.coriolis(Q, QD), "nonlinear_effects": r.nonlinear_effects(Q, QD), "rnea": r.rnea(Q, QD, QDD),
        "forward_dynamics": r.forward_dynamics(Q, QD, TAU), "fk_flange": r.fk(Q, frame="flange"),
    }
    for i in range(0, 300, 37):
        single = {
            "fk": r.fk(Q[i]), "jacobian": r.jacobian(Q[i]), "mass_matrix": r.mass_matrix(Q[i]), "gravity": r.gravity(Q[i]),
            "coriolis": r.coriolis(Q[i], QD[i]), "nonlinear_effects": r.nonlinear_effects(Q[i], QD[i]),
            "rnea": r.rnea(Q[i], QD[i], QDD[i]), "forward_dynamics": r.forward_dynamics(Q[i], QD[i], TAU[i]),
            "fk_flange": r.fk(Q[i], frame="flange"),
        }
        for k, v in single.items():
            assert np.array_equal(batch[k][i], v), k
    assert batch["fk"].shape == (300, 4, 4) and batch["jacobian"].shape == (300, 6, r.dof)
    # Identities: RNEA = A qdd + b + g, forward dynamics inverts it (no friction on these robots but puma560-std).
    close(batch["rnea"], np.einsum("kij,kj->ki", batch["mass_matrix"], QDD) + batch["nonlinear_effects"], 1e-10)
    tau_f = TAU - r.viscous * QD
    close(np.einsum("kij,kj->ki", batch["mass_matrix"], batch["forward_dynamics"]) + batch["nonlinear_effects"], tau_f, 1e-9)


def test_inputs_are_borrowed_converted_and_checked():
    r = sroc.Robot.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    ref = r.fk(q)
    assert np.array_equal(r.fk(list(q)), ref)                          # any sequence
    assert np.array_equal(r.fk(q.astype(np.float32)), r.fk(q.astype(np.float32).astype(float)))
    Q = np.tile(q, (4, 2))[:, ::2]                                      # non-contiguous rows
    assert not Q.flags.c_contiguous and np.array_equal(r.fk(np.ascontiguousarray(Q)), r.fk(Q))
    assert np.array_equal(r.fk(np.asfortranarray(np.tile(q, (3, 1))))[2], ref)
    assert r.fk(np.zeros((0, 6))).shape == (0, 4, 4)
    with pytest.raises(sroc.ModelError, match=r"q has 5 entries, expected 6"):
        r.fk(q[:5])
    with pytest.raises(sroc.ModelError, match=r"q\[2\] \(joint 3\).*finite"):
        r.mass_matrix([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(sroc.ModelError, match=r"row 3: .*qd\[1\]"):
        bad = np.zeros((5, 6))
        bad[3, 1] = np.inf
        r.coriolis(np.zeros((5, 6)), bad)
    with pytest.raises(ValueError, match=r"qd: expected shape \(5, 6\)"):
        r.coriolis(np.zeros((5, 6)), np.zeros((4, 6)))
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(m, 6\)"):
        r.fk(np.zeros((2, 2, 6)))
    with pytest.raises(ValueError, match="frame"):
        r.fk(q, frame="tool")
    with pytest.raises(sroc.ModelError, match="link frame index"):
        r.fk(q, frame=9)
    assert issubclass(sroc.ModelError, sroc.SrocError) and issubclass(sroc.SrocError, ValueError)


def test_robot_properties_and_load_errors(tmp_path):
    r = sroc.Robot.load("puma560")
    assert r.name == "puma560" and r.dof == 6 and r.joint_names == [f"joint{i}" for i in range(1, 7)]
    assert r.limits.torque == [97.6, 186.4, 89.4, 24.2, 20.1, 21.3] and r.limits.lower == [-np.inf] * 6
    assert abs(r.armature[1] - 107.815**2 * 409e-6) < 1e-12
    assert [c.name for c in r.catalog] == ["elbow", "head", "wrist"] and r.catalog[2].type == "II"
    assert set(r.poses) == {"qz", "qr", "qstretch", "qn"}
    close(r.gravity_vector, [0, 0, -9.81], 0)
    with pytest.raises(sroc.ModelError, match="qz, qr"):
        r.pose("home")
    with pytest.raises(sroc.RobotFileError, match="unknown robot 'puma'"):
        sroc.Robot.load("puma")
    bad = tmp_path / "arm.toml"
    bad.write_text('name = "x"\nconvention = "modified"\n[[joints]]\ntype = "revolute"\na = 0\nalpha = 0\nd = 0\nmass = -1\ncom = [0,0,0]\ninertia = [0,0,0,0,0,0]\n')
    with pytest.raises(sroc.RobotFileError, match=r"joints\[0\]\.mass"):
        sroc.Robot.load(bad)
    ur5 = sroc.Robot.load(UR5, tip="wrist_2_link")
    assert ur5.control_point == "wrist_2_link"
    with pytest.raises(sroc.RobotFileError, match="tip"):
        sroc.Robot.load("puma560", tip="link6")


def test_controller_options_map_onto_the_core_spec():
    r = sroc.Robot.load("puma560")
    assert sorted(sroc.CONTROLLERS) == sorted(sroc.controller_names())
    for name, cls in sroc.CONTROLLERS.items():
        opts = sroc.controller_options(name)
        doc = cls.__doc__
        for key, default, _ in opts:
            assert f"{key}={default}" in doc, (name, key)
        c = cls(r)
        assert c.name == name and isinstance(c, sroc.Controller)
        # Every numeric option is range-checked by the core and named in the error.
        for key, default, _ in opts:
            if default.startswith('"'):
                with pytest.raises(sroc.OptionsError, match=key):
                    cls(r, **{key: "nonsense"})
            elif key not in ("kp", "kv"):
                with pytest.raises(sroc.OptionsError, match=key):
                    cls(r, **{key: -1.0})
    assert "null_gain=400" in sroc.SrOsc.__doc__ and "preview=0.3" in sroc.SrOsc.__doc__
    assert "lambda=0.05" in sroc.OscDls.__doc__ and "null_gain" not in sroc.OscDls.__doc__
    with pytest.raises(sroc.OptionsError, match=r"kp/kv"):
        sroc.SrOsc(r, kv=[40, 40, 40, 40, 40, 0])
    with pytest.raises(sroc.OptionsError, match="unknown option 'nul_gain'"):
        sroc.SrOsc(r, nul_gain=3)
    with pytest.raises(sroc.OptionsError, match="unknown controller 'pid'"):
        sroc.Controller(r, "pid")
    c = sroc.SrOsc(r, null_gain=40, kp=[400] * 6, escape="angle")
    assert c.options == {"null_gain": 40.0, "kp": [400.0] * 6, "escape": "angle"} and c.preview_horizon is None
    assert sroc.SrOsc(r).preview_horizon == 0.3 and sroc.OscDls(r).preview_horizon is None


def test_tick_at_wrist_lock():
    r = sroc.Robot.load("puma560")
    q = r.pose("qz")
    ref = sroc.TaskReference.hold(r, q)
    tau, d = sroc.SrOsc(r).tick(q, np.zeros(6), ref)
    assert tau.shape == (6,) and np.all(np.isfinite(tau))
    assert d.active == ["wrist"] and d.task_rank == 5 and d.removed == 1 and d.health == "ok" and d.kind == "torque"
    # Holding still at rest: the command is gravity compensation plus the null torque.
    close(tau - d.null_command, r.gravity(q), 1e-9)
    # Plain OSC cannot invert the singular task at the exact singularity.
    _, d2 = sroc.Osc(r).tick(q, np.zeros(6), ref)
    assert d2.health != "ok"
    v, dv = sroc.DlsRmrc(r).tick(q, np.zeros(6), ref)
    assert dv.kind == "velocity" and np.allclose(v, 0)


def test_beyond_fold_is_reported():
    # The planar arm stretched, at rest, under sr-osc-svd: a reference 5 cm further out along
    # the arm lies beyond the fold of the workspace; the pose held does not.
    r = sroc.Robot.load("planar2")
    q = np.array([0.2, 0.01])
    ref = sroc.TaskReference.hold(r, q)
    _, held = sroc.Controller(r, "sr-osc-svd").tick(q, np.zeros(2), ref)
    assert held.beyond_fold is False and held.removed == 1
    p = np.array(ref.position)
    out = p + 0.05 * np.array([p[0], p[1], 0.0]) / np.hypot(p[0], p[1])
    far = sroc.TaskReference(out, ref.rotation)
    _, d = sroc.Controller(r, "sr-osc-svd").tick(q, np.zeros(2), far)
    assert d.beyond_fold is True and d.removed == 1


def test_observer_keys_and_a_quiet_estimate_at_rest():
    # The momentum observer (observer="momentum") on an arm held at rest on its reference: the
    # command is b + g, the momentum stays 0 and so does the estimate; without it, the field is 0.
    r = sroc.Robot.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    ref = sroc.TaskReference.hold(r, q)
    c = sroc.SrOsc(r, observer="momentum", observer_gain=200.0, observer_period=0.001)
    assert c.options["observer"] == "momentum"
    for _ in range(3):
        tau, d = c.tick(q, np.zeros(6), ref)
    assert d.disturbance.shape == (6,) and np.all(np.isfinite(d.disturbance))
    close(d.disturbance, np.zeros(6), 1e-9)
    _, d0 = sroc.SrOsc(r).tick(q, np.zeros(6), ref)
    assert np.all(d0.disturbance == 0)
    with pytest.raises(sroc.OptionsError, match="observer_gain"):
        sroc.OscDls(r, observer="momentum", observer_gain=5000.0)


def test_friction_estimate_keys_defaults_and_errors():
    # The observer's Coulomb friction estimate (friction="coulomb"): the keys reach the core,
    # controller_options lists its defaults under the observer, and it is refused without the
    # observer or with a bad value, by key. At rest on the reference it adds nothing.
    r = sroc.Robot.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    ref = sroc.TaskReference.hold(r, q)
    c = sroc.SrOsc(r, observer="momentum", friction="coulomb", friction_rate=100.0, friction_velocity=0.02)
    assert c.options["friction"] == "coulomb" and c.options["friction_rate"] == 100.0
    plain = sroc.SrOsc(r, observer="momentum")
    for _ in range(3):
        tau, d = c.tick(q, np.zeros(6), ref)
        tau0, _ = plain.tick(q, np.zeros(6), ref)
    close(tau, tau0, 1e-9)
    close(d.disturbance, np.zeros(6), 1e-9)
    # Nothing to learn at rest: the estimate is there, and zero; without it, None.
    assert c.coulomb_estimate.shape == (6,) and np.all(c.coulomb_estimate == 0)
    assert plain.coulomb_estimate is None and sroc.SrOsc(r).coulomb_estimate is None
    with_observer = {k: v for k, v, _ in sroc.controller_options("osc")}
    assert with_observer["observer"] == '"off"'
    with pytest.raises(sroc.OptionsError, match="friction"):
        sroc.Osc(r, friction="coulomb")
    with pytest.raises(sroc.OptionsError, match="friction_velocity"):
        sroc.Osc(r, observer="momentum", friction="coulomb", friction_velocity=0.0)
    with pytest.raises(sroc.OptionsError, match="friction_max"):
        sroc.Osc(r, observer="momentum", friction="coulomb", friction_max=2.0)


def test_zoh_keys_and_a_still_command_at_rest():
    # The zero-order-hold compensation (zoh="predict") computes the command for the state half
    # a period ahead: at rest on the reference under b + g nothing moves, so the command is the
    # one without it; a bad period is refused by key.
    r = sroc.Robot.load("puma560")
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    ref = sroc.TaskReference.hold(r, q)
    c = sroc.Osc(r, zoh="predict", zoh_period=0.001)
    assert c.options["zoh"] == "predict" and float(c.options["zoh_period"]) == 0.001
    assert {k: d for k, d, _ in sroc.controller_options("osc")}["zoh"] == '"off"'
    for _ in range(3):
        tau, _ = c.tick(q, np.zeros(6), ref)
    tau0, _ = sroc.Osc(r).tick(q, np.zeros(6), ref)
    close(tau, tau0, 1e-9)
    with pytest.raises(sroc.OptionsError, match="zoh_period"):
        sroc.SrOsc(r, zoh="predict", zoh_period=-1.0)
    with pytest.raises(sroc.OptionsError, match="zoh"):
        sroc.OscDls(r, zoh="later")


def test_task_reference_and_preview():
    r = sroc.Robot.load("puma560")
    T = r.fk(r.pose("qr"))
    ref = sroc.TaskReference.from_pose(T, velocity=[0.1, 0, 0, 0, 0, 0])
    assert np.array_equal(ref.pose, T) and ref.velocity[0] == 0.1 and ref.preview is None
    p = sroc.Preview(0.3, T[:3, 3] + [0.01, 0, 0], T[:3, :3])
    ref2 = ref.with_preview(p)
    assert ref2.preview.horizon == 0.3 and np.array_equal(ref2.preview.position, T[:3, 3] + [0.01, 0, 0])
    with pytest.raises(ValueError, match="rotation matrix"):
        sroc.TaskReference(T[:3, 3], 2 * T[:3, :3])
    with pytest.raises(ValueError, match=r"velocity: expected shape \(6,\)"):
        sroc.TaskReference(T[:3, 3], T[:3, :3], velocity=[0, 0, 0])


def short_scenario(tmp_path, controller="sr-osc"):
    text = (ROOT / "scenarios" / "wrist-escape.toml").read_text()
    text = text.replace("duration = 3.0", "duration = 0.6", 1).replace("duration = 1.5", "duration = 1.0", 1)
    text = text.replace('name = "sr-osc"', f'name = "{controller}"')
    p = tmp_path / "short.toml"
    p.write_text(text)
    return p


def test_simulate_equals_the_cli(tmp_path, sroc_bin):
    p = short_scenario(tmp_path)
    summary, ts = sroc.simulate(p)
    out = subprocess.run([str(sroc_bin), "simulate", str(p), "--out", str(tmp_path / "out"), "--json"],
                         capture_output=True, text=True, check=True)
    cli_summary = json.loads(out.stdout)
    assert summary == {k: cli_summary[k] for k in summary}
    assert ts["q"].shape == (1601, 6) and ts["t"][-1] == pytest.approx(1.6)
    assert ts["singularity_names"] == ["elbow", "head", "wrist"] and ts["active"][0].tolist() == [False, False, True]
    csv = np.genfromtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", names=True)
    close(ts["q"][:, 4], csv["q5"], 1e-12)
    close(ts["tau"][:, 1], csv["tau2"], 1e-12)


@pytest.mark.parametrize("controller", ["sr-osc", "osc-dls"])
def test_a_python_loop_over_the_bindings_reproduces_simulate(tmp_path, controller):
    """The loop of `sroc simulate` written in Python on the bindings (controller tick, scenario
    reference with preview, RK4 on `forward_dynamics`, saturation, Recorder): the same q(t) and
    the same summary as the Rust loop."""
    p = short_scenario(tmp_path, controller)
    sc = sroc.Scenario.load(p)
    plant = sc.plant_robot
    ctl = sc.controller()
    rec = sc.recorder(ctl)
    tmax = np.array(sc.robot.limits.torque)
    q, qd = sc.q0, np.zeros(6)
    h = sc.plant_dt
    for k in range(sc.ticks + 1):
        t = k * sc.control_dt
        ref = sc.reference(t, ctl.preview_horizon)
        tau, d = ctl.tick(q, qd, ref)
        applied = np.clip(tau, -tmax, tmax)
        qdd0 = plant.forward_dynamics(q, qd, applied)
        rec.add(t, q, qd, applied, ref, d, qdd=qdd0 if k < sc.ticks else None, saturated=bool(np.any(applied != tau)))
        if k == sc.ticks:
            break
        for _ in range(sc.substeps):
            f = lambda x, v: plant.forward_dynamics(x, v, applied)
            a1 = f(q, qd)
            q2, v2 = q + qd * (h / 2), qd + a1 * (h / 2)
            a2 = f(q2, v2)
            q3, v3 = q + v2 * (h / 2), qd + a2 * (h / 2)
            a3 = f(q3, v3)
            q4, v4 = q + v3 * h, qd + a3 * h
            a4 = f(q4, v4)
            q, qd = q + (qd + v2 * 2 + v3 * 2 + v4) * (h / 6), qd + (a1 + a2 * 2 + a3 * 2 + a4) * (h / 6)
    summary, ts = sroc.simulate(p)
    mine = rec.summary()
    assert np.max(np.abs(rec.timeseries()["q"] - ts["q"])) < 1e-12
    assert mine.keys() == summary.keys()
    for k, v in summary.items():
        if isinstance(v, float):
            assert mine[k] == pytest.approx(v, rel=1e-6, abs=1e-12), k
        elif k != "max_abs_torque_nm":
            assert mine[k] == v, k
    close(mine["max_abs_torque_nm"], summary["max_abs_torque_nm"], 1e-9)


def test_scenario_errors_name_the_key(tmp_path):
    p = short_scenario(tmp_path)
    p.write_text(p.read_text().replace('name = "sr-osc"', 'name = "sr-osc"\nnull_gain = -2'))
    with pytest.raises(sroc.ScenarioError, match=r"controller\.null_gain"):
        sroc.Scenario.load(p)
    with pytest.raises(sroc.ScenarioError, match="cannot read"):
        sroc.simulate(tmp_path / "missing.toml")


def test_error_length_splits_the_lost_direction_inside_a_region():
    # error_length (ErrorSplit::Length) changes only the task direction removed inside a catalog
    # region: inside the PUMA's wrist region the command differs from the physical direction's,
    # outside every region it is the same; it is echoed in options and a bad value is refused.
    r = sroc.Robot.load("puma560")
    inside = np.array([0.3, -0.5, 0.4, 0.7, 0.02, -0.4])
    outside = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    for q, differs in ((inside, True), (outside, False)):
        ref = sroc.TaskReference.hold(r, q + 0.01)
        plain = sroc.SrOsc(r)
        split = sroc.SrOsc(r, error_length=0.3)
        assert float(split.options["error_length"]) == 0.3
        tau0, _ = plain.tick(q, np.zeros(6), ref)
        tau1, _ = split.tick(q, np.zeros(6), ref)
        assert np.all(np.isfinite(tau1))
        assert (np.abs(tau1 - tau0).max() > 1e-6) == differs, (q, tau0, tau1)
    with pytest.raises(sroc.OptionsError, match="error_length"):
        sroc.SrOsc(r, error_length=-0.3)


def test_error_length_splits_the_svd_direction_of_a_type_ii_loss():
    # On a robot without a catalog (robots/ur5.toml: SVD regions) error_length acts on u_min
    # where the run-time type test finds a type II loss: near the UR5's wrist locus (q5 = 0.004)
    # the command differs from u_min's; near its elbow locus (q3 = 0.004, type I) and outside
    # every region it is the same.
    r = sroc.Robot.load("ur5")
    wrist = np.array([0.3, -1.4, 1.6, -1.8, 0.004, 0.4])
    elbow = np.array([0.0, -1.2, 0.004, -1.57, -1.57, 0.0])
    outside = np.array([0.3, -1.4, 1.6, -1.8, -0.8, 0.4])
    for q, differs in ((wrist, True), (elbow, False), (outside, False)):
        ref = sroc.TaskReference.hold(r, q + 0.01)
        tau0, d0 = sroc.SrOsc(r).tick(q, np.zeros(6), ref)
        tau1, d1 = sroc.SrOsc(r, error_length=0.3).tick(q, np.zeros(6), ref)
        assert np.all(np.isfinite(tau1))
        assert (d0.task_rank < 6) == (q is not outside), (q, d0.task_rank)
        assert (np.abs(tau1 - tau0).max() > 1e-6) == differs, (q, tau0, tau1)
