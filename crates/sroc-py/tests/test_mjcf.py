"""MJCF export against MuJoCo: the file `sroc export mjcf` writes loads in MuJoCo, and MuJoCo's
joint-space inertia (`mj_fullM`) and bias force (`qfrc_bias`) are sroc's A(q) and b + g to 1e-10 at
random states; with damping and torque limits, MuJoCo's forward dynamics are sroc's."""
import subprocess

import mujoco
import numpy as np
import pytest

import sroc
from conftest import ROOT, UR5, close, states

EXACT = ["puma560", "planar2", str(UR5)]


def mj(xml):
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


@pytest.mark.parametrize("name", EXACT)
def test_cli_export_is_the_bindings_export(name, sroc_bin, tmp_path):
    out = tmp_path / "robot.xml"
    subprocess.run([str(sroc_bin), "export", "mjcf", "--robot", name, "--out", str(out)], check=True)
    assert out.read_text() == sroc.Robot.load(name).to_mjcf()


@pytest.mark.parametrize("name", EXACT)
def test_mass_matrix_and_bias_equal_mujoco(name, sroc_bin, tmp_path):
    r = sroc.Robot.load(name)
    out = tmp_path / "robot.xml"
    subprocess.run([str(sroc_bin), "export", "mjcf", "--robot", name, "--out", str(out)], check=True)
    m = mujoco.MjModel.from_xml_path(str(out))
    d = mujoco.MjData(m)
    assert (m.nq, m.nv, m.nu) == (r.dof,) * 3
    assert m.opt.timestep == 2e-4 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    close(m.opt.gravity, r.gravity_vector, 0)
    close(m.dof_armature, r.armature, 1e-15)
    M = np.zeros((m.nv, m.nv))
    worst = [0.0, 0.0, 0.0]
    for q, qd, _, _ in states(r.dof, 50, 11):
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        worst[0] = max(worst[0], close(M, r.mass_matrix(q), 1e-10))
        worst[1] = max(worst[1], close(d.qfrc_bias, r.nonlinear_effects(q, qd), 1e-10))
        T = r.fk(q)
        site = d.site("control_point")
        worst[2] = max(worst[2], close(site.xpos, T[:3, 3], 1e-12), close(site.xmat.reshape(3, 3), T[:3, :3], 1e-12))
    print(name, "max |A - M|, |b + g - qfrc_bias|, |pose|:", [f"{w:.1e}" for w in worst])


def test_damping_range_and_motors(tmp_path):
    """UR5 with viscous friction (URDF damping): MuJoCo's qacc under ctrl = tau is sroc's forward
    dynamics q̈ = A⁻¹(τ − b − g − B q̇); ranges and ctrlrange are the URDF's limits."""
    urdf = tmp_path / "ur5_damped.urdf"
    urdf.write_text(UR5.read_text().replace('damping="0.0"', 'damping="0.8"'))
    r = sroc.Robot.load(urdf)
    assert np.all(r.viscous == 0.8)
    m, d = mj(r.to_mjcf())
    close(m.dof_damping, r.viscous, 0)
    close(m.jnt_range[:, 0], r.limits.lower, 0)
    close(m.jnt_range[:, 1], r.limits.upper, 0)
    close(m.actuator_ctrlrange[:, 1], r.limits.torque, 0)
    for q, qd, _, tau in states(r.dof, 30, 12):
        q = np.clip(q, np.array(r.limits.lower) + 0.1, np.array(r.limits.upper) - 0.1)  # no limit constraint active
        tau = np.clip(tau, -np.array(r.limits.torque), np.array(r.limits.torque))
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, tau
        mujoco.mj_forward(m, d)
        close(d.qfrc_passive, -r.viscous * qd, 1e-14)
        close(d.qacc, r.forward_dynamics(q, qd, tau), 1e-9)


def test_raised_inertias_are_stated():
    """MuJoCo takes only a rigid body's inertia: the AKB PUMA's link 1 (Izz only) and rtb's PUMA
    link 3 (moments 0.066, 0.0125, 0.086 break A + B ≥ C) are raised, with a comment. For the AKB
    PUMA that has no effect (test above); for puma560-std it changes A(q), which is why that robot
    is not among the exact ones."""
    xml = sroc.Robot.load("puma560").to_mjcf()
    assert xml.count("raised to a rigid body's for MuJoCo") == 1 and "mass raised to 1e-12 kg" in xml
    std = sroc.Robot.load("puma560-std")
    xml = std.to_mjcf()
    assert xml.count("raised to a rigid body's for MuJoCo") == 2
    m, d = mj(xml)
    q = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4])
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, M)
    assert 1e-4 < np.max(np.abs(M - std.mass_matrix(q))) < 1e-2


def test_export_options_are_checked():
    r = sroc.Robot.load("planar2")
    with pytest.raises(sroc.SrocError, match="timestep"):
        r.to_mjcf(timestep=-1)
    with pytest.raises(sroc.SrocError, match="integrator"):
        r.to_mjcf(integrator="rk4")
    m, _ = mj(r.to_mjcf(timestep=1e-3, integrator="implicitfast", visual=False))
    assert m.opt.timestep == 1e-3 and m.ngeom == 0
