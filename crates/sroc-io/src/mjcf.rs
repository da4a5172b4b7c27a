//! MJCF export: a [`Model`] as a MuJoCo model file, so that MuJoCo can be the plant of an sroc
//! controller (`sroc export mjcf`, `examples/mujoco/`).
//!
//! # What is written
//!
//! * **Bodies.** One body per joint, nested base to tip, named `link1`…`linkn`. Body `i`'s
//!   frame is sroc's joint frame `i` (z along the joint axis): placed in its parent by the
//!   joint's constant transform [`Joint::placement`] (`X_i`, base transform included for body 1)
//!   followed by the joint offset (`Rz(θ)` or `Tz(d)`), so that MuJoCo's joint motion about (or
//!   along) the body's z axis reproduces `⁰T_i = ⁰T_{i−1} X_i M_i(q_i)` exactly, with
//!   `qpos = q`.
//! * **Joints.** `hinge` or `slide` along `0 0 1`; `range` where the model has finite position
//!   limits; `armature` = the drive's `G² J_m` ([`Joint::armature`]); `damping` = the viscous
//!   friction `B` (MuJoCo's passive force `−B q̇` is sroc's friction torque).
//! * **Inertials.** Mass, centre of mass and the full inertia tensor about it
//!   ([`Joint::joint_frame_inertia`], in the body frame). MuJoCo accepts only tensors of a
//!   physical rigid body: principal moments positive and satisfying the triangle inequality
//!   `A + B ≥ C`. sroc accepts any positive semi-definite tensor (point masses, and data sets
//!   that give only the moment about the joint axis, like link 1 of the AKB PUMA: `Izz = 0.35`,
//!   `Ixx = Iyy = 0`), so such a tensor is raised to the nearest one MuJoCo takes
//!   ([`mujoco_inertia`]: moments at least [`MIN_MOMENT`], the two smaller ones raised equally
//!   until `A + B ≥ C`) and the change is stated in an XML comment. For the PUMA's link 1 it
//!   has no dynamic effect (that body only ever turns about its z axis, so only `Izz` enters);
//!   in general it changes `A(q)` by the raised moments. Likewise a massless link gets
//!   [`MIN_MASS`] at its centre of mass (MuJoCo rejects moving bodies without mass); for the
//!   PUMA's link 1 that point lies on the fixed joint axis 1 and has no effect, in general it
//!   adds terms of order `1e-12 |r|²` to `A(q)`.
//! * **Actuators.** One `motor` per joint (gear 1, so `ctrl` is the joint torque), with
//!   `ctrlrange = ±τ_max` where the model has a finite torque limit. Velocity limits have no MJCF
//!   counterpart and are not written.
//! * **Sites.** `control_point` (the model's control point) and `flange`.
//! * **Options.** Gravity; `timestep` and `integrator` from [`MjcfOptions`]; contacts disabled
//!   (sroc's plant has none); visual capsules between the joint origins (no mass, no contact).
//!
//! With these, MuJoCo's joint-space inertia (`mj_fullM`) is sroc's `A(q)` (armature included)
//! and `qfrc_bias` is `b(q, q̇) + g(q)`; `crates/sroc-py/tests/test_mjcf.py` checks both to 1e-10
//! at random states. Every number is finite (an error otherwise) and written in Rust's shortest
//! round-trip form.
//!
//! ```
//! let xml = sroc_io::mjcf::to_mjcf(&sroc::model::robots::puma560(), &Default::default()).unwrap();
//! assert!(xml.contains(r#"<joint name="joint1" type="hinge" axis="0 0 1""#));
//! assert!(xml.contains(r#"<motor name="joint1" joint="joint1" gear="1" ctrlrange="-97.6 97.6"/>"#));
//! ```

use sroc::model::{FrameId, Joint, JointKind, Model};
use sroc::spatial::{Iso3, Mat3, Vec3};
use std::fmt::Write;
use thiserror::Error;

/// Smallest mass written (kg): MuJoCo rejects moving bodies without mass.
pub const MIN_MASS: f64 = 1e-12;

/// Smallest principal moment of inertia written (kg·m²): MuJoCo rejects moments that are not
/// positive.
pub const MIN_MOMENT: f64 = 1e-12;

/// The inertia tensor MuJoCo will take for `t` (symmetric, positive semi-definite): `t` itself
/// when its principal moments are at least [`MIN_MOMENT`] and satisfy the triangle inequality
/// (to a relative `1e-9`); otherwise the moments are raised to [`MIN_MOMENT`], the two smaller
/// ones then raised equally until `A + B ≥ C`, and the tensor rebuilt on the same principal
/// axes (a diagonal tensor stays diagonal, exactly). Returns the tensor and whether it changed.
///
/// ```
/// use sroc::spatial::{Mat3, Vec3};
/// let (t, changed) = sroc_io::mjcf::mujoco_inertia(&Mat3::from_diagonal(&Vec3::new(0.0, 0.0, 0.35)));
/// assert!(changed && (t - Mat3::from_diagonal(&Vec3::new(0.175, 0.175, 0.35))).amax() < 1e-16);
/// let ok = Mat3::from_diagonal(&Vec3::new(0.13, 0.524, 0.539));
/// assert_eq!(sroc_io::mjcf::mujoco_inertia(&ok), (ok, false));
/// ```
pub fn mujoco_inertia(t: &Mat3) -> (Mat3, bool) {
    let diagonal = t[(0, 1)] == 0.0 && t[(0, 2)] == 0.0 && t[(1, 2)] == 0.0;
    let (moments, axes) = if diagonal {
        (Vec3::new(t[(0, 0)], t[(1, 1)], t[(2, 2)]), Mat3::identity())
    } else {
        let e = t.symmetric_eigen();
        (e.eigenvalues, e.eigenvectors)
    };
    let fits = |m: &Vec3| {
        let slack = 1e-9 * m.amax();
        m.iter().all(|x| *x >= MIN_MOMENT) && (0..3).all(|c| m[(c + 1) % 3] + m[(c + 2) % 3] + slack >= m[c])
    };
    if fits(&moments) {
        return (*t, false);
    }
    let mut m = moments.map(|x| x.max(MIN_MOMENT));
    let c = m.imax();
    let (a, b) = ((c + 1) % 3, (c + 2) % 3);
    let short = m[c] - m[a] - m[b];
    if short > 0.0 {
        // Raise the smaller two by the same amount, at least to half of the largest each.
        let lift = short / 2.0;
        m[a] += lift;
        m[b] += lift;
    }
    if diagonal {
        (Mat3::from_diagonal(&m), true)
    } else {
        (axes * Mat3::from_diagonal(&m) * axes.transpose(), true)
    }
}

/// How to write the model.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfOptions {
    /// `option/@timestep` (s), default 0.0002 (the scenarios' plant step).
    pub timestep: f64,
    /// `option/@integrator`: `RK4` (default, as sroc's plant), `Euler`, `implicit` or
    /// `implicitfast`.
    pub integrator: String,
    /// Visual capsules between the joint origins (for rendering; no mass, no contact).
    pub visual: bool,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        MjcfOptions { timestep: 2e-4, integrator: "RK4".into(), visual: true }
    }
}

/// Why a model could not be written.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MjcfError {
    /// An option is out of range (`timestep`, `integrator`).
    #[error("{key}: {message}")]
    Option {
        /// The option.
        key: &'static str,
        /// What was expected.
        message: String,
    },
    /// A number to be written is not finite.
    #[error("{what}: not a finite number ({value})")]
    NonFinite {
        /// Where it would go.
        what: String,
        /// The value.
        value: f64,
    },
}

/// Integrators MuJoCo knows.
pub const INTEGRATORS: [&str; 4] = ["RK4", "Euler", "implicit", "implicitfast"];

struct Writer {
    out: String,
}

impl Writer {
    fn num(&self, what: &str, x: f64) -> Result<String, MjcfError> {
        if x.is_finite() {
            // Shortest round-trip form; exponent notation for very small or large magnitudes
            // (`-0` would be read fine, but `0` reads better).
            Ok(if x == 0.0 {
                "0".into()
            } else if x.abs() < 1e-5 || x.abs() >= 1e16 {
                format!("{x:e}")
            } else {
                x.to_string()
            })
        } else {
            Err(MjcfError::NonFinite { what: what.into(), value: x })
        }
    }
    fn nums(&self, what: &str, xs: &[f64]) -> Result<String, MjcfError> {
        Ok(xs.iter().map(|x| self.num(what, *x)).collect::<Result<Vec<_>, _>>()?.join(" "))
    }
    /// `pos="…" quat="…"` of a transform (the quaternion as `w x y z`).
    fn frame(&self, what: &str, t: &Iso3) -> Result<String, MjcfError> {
        let p = t.translation.vector;
        let q = t.rotation.quaternion();
        Ok(format!(r#"pos="{}" quat="{}""#, self.nums(what, p.as_slice())?, self.nums(what, &[q.w, q.i, q.j, q.k])?))
    }
    fn line(&mut self, depth: usize, s: &str) {
        let _ = writeln!(self.out, "{}{}", "  ".repeat(depth), s);
    }
}

/// XML attribute text.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// The frame of body `i`: the joint's placement followed by its offset.
fn body_frame(j: &Joint) -> Iso3 {
    let x = j.placement();
    match j.kind {
        JointKind::Revolute => x * Iso3::rotation(Vec3::z() * j.offset()),
        JointKind::Prismatic => x * Iso3::translation(0.0, 0.0, j.offset()),
    }
}

/// Writes `model` as an MJCF document (see the [module documentation](self)).
pub fn to_mjcf(model: &Model, options: &MjcfOptions) -> Result<String, MjcfError> {
    if !(options.timestep.is_finite() && options.timestep > 0.0) {
        return Err(MjcfError::Option { key: "timestep", message: format!("expected a step > 0 s, got {}", options.timestep) });
    }
    if !INTEGRATORS.contains(&options.integrator.as_str()) {
        return Err(MjcfError::Option {
            key: "integrator",
            message: format!("expected one of {}, got \"{}\"", INTEGRATORS.join(", "), options.integrator),
        });
    }
    let n = model.dof();
    let joints = model.joints();
    let mut w = Writer { out: String::new() };
    w.line(0, &format!(r#"<mujoco model="{}">"#, escape(model.name())));
    w.line(1, "<!-- Written by `sroc export mjcf` from the sroc model: body i is sroc's joint frame i, qpos = q, ctrl = joint torque. -->");
    w.line(1, r#"<compiler angle="radian" autolimits="true" inertiafromgeom="false"/>"#);
    let g = model.gravity();
    w.line(
        1,
        &format!(
            r#"<option timestep="{}" integrator="{}" gravity="{}">"#,
            w.num("timestep", options.timestep)?,
            options.integrator,
            w.nums("gravity", g.as_slice())?
        ),
    );
    w.line(2, r#"<flag contact="disable"/>"#);
    w.line(1, "</option>");
    if options.visual {
        w.line(1, r#"<visual><headlight ambient="0.35 0.35 0.35" diffuse="0.7 0.7 0.7"/></visual>"#);
    }
    w.line(1, "<worldbody>");
    // The control point (or flange) of a frame: (body index or None for the world, pose there).
    let site_of = |frame: FrameId, offset: &Iso3| -> (Option<usize>, Iso3) {
        match frame {
            FrameId::Base => (None, model.base() * offset),
            FrameId::Link(k) => (Some(k - 1), joints[k - 1].joint_to_link() * offset),
            FrameId::Flange => (Some(n - 1), joints[n - 1].joint_to_link() * model.tool() * offset),
        }
    };
    let cp = model.control_point();
    let sites = [("control_point", site_of(cp.frame, &cp.offset)), ("flange", site_of(FrameId::Flange, &Iso3::identity()))];
    for (name, (body, t)) in &sites {
        if body.is_none() {
            let f = w.frame(name, t)?;
            w.line(2, &format!(r#"<site name="{name}" {f} size="0.01"/>"#));
        }
    }
    for (i, j) in joints.iter().enumerate() {
        let d = i + 2;
        let frame = w.frame(&format!("joint {} placement", i + 1), &body_frame(j))?;
        w.line(d, &format!(r#"<body name="link{}" {frame}>"#, i + 1));
        let what = |k: &str| format!("joint {} {k}", i + 1);
        let kind = match j.kind {
            JointKind::Revolute => "hinge",
            JointKind::Prismatic => "slide",
        };
        let mut attrs = format!(r#"name="{}" type="{kind}" axis="0 0 1""#, escape(&j.name));
        let l = &j.limits;
        if l.lower.is_finite() && l.upper.is_finite() {
            let _ = write!(attrs, r#" range="{}""#, w.nums(&what("position limits"), &[l.lower, l.upper])?);
        }
        let _ =
            write!(attrs, r#" armature="{}" damping="{}""#, w.num(&what("armature"), j.armature())?, w.num(&what("viscous"), j.viscous)?);
        w.line(d + 1, &format!("<joint {attrs}/>"));
        let inl = j.joint_frame_inertia();
        let (t, changed) = mujoco_inertia(&inl.inertia);
        if changed {
            let m = |x: &Mat3| format!("{:?}", [x[(0, 0)], x[(1, 1)], x[(2, 2)], x[(0, 1)], x[(0, 2)], x[(1, 2)]]);
            w.line(
                d + 1,
                &format!("<!-- inertia {} raised to a rigid body's for MuJoCo (mujoco_inertia): was {} -->", m(&t), m(&inl.inertia)),
            );
        }
        if inl.mass < MIN_MASS {
            w.line(d + 1, &format!("<!-- mass raised to {MIN_MASS:e} kg for MuJoCo (MIN_MASS): was {} -->", inl.mass));
        }
        let (mass, com) = (inl.mass.max(MIN_MASS), inl.com);
        w.line(
            d + 1,
            &format!(
                r#"<inertial pos="{}" mass="{}" fullinertia="{}"/>"#,
                w.nums(&what("centre of mass"), com.as_slice())?,
                w.num(&what("mass"), mass)?,
                w.nums(&what("inertia"), &[t[(0, 0)], t[(1, 1)], t[(2, 2)], t[(0, 1)], t[(0, 2)], t[(1, 2)]])?
            ),
        );
        if options.visual {
            // A capsule from this joint's origin to the next one's (or to the flange).
            let end = match joints.get(i + 1) {
                Some(next) => body_frame(next).translation.vector,
                None => (j.joint_to_link() * model.tool()).translation.vector,
            };
            w.line(d + 1, r#"<geom type="sphere" size="0.045" rgba="0.9 0.5 0.1 1" contype="0" conaffinity="0"/>"#);
            if end.norm() > 1e-6 {
                w.line(
                    d + 1,
                    &format!(
                        r#"<geom type="capsule" fromto="0 0 0 {}" size="0.03" rgba="0.7 0.7 0.75 1" contype="0" conaffinity="0"/>"#,
                        w.nums(&what("visual"), end.as_slice())?
                    ),
                );
            }
        }
        if options.visual && i + 1 == n {
            // The flange's axes (x red, y green, z blue), to see the tool turn.
            let f = j.joint_to_link() * model.tool();
            for (k, rgba) in ["1 0.2 0.2 1", "0.2 0.9 0.2 1", "0.3 0.4 1 1"].iter().enumerate() {
                let mut tip = Vec3::zeros();
                tip[k] = 0.08;
                let (a, b) = (f.translation.vector, f * nalgebra::Point3::from(tip));
                w.line(
                    d + 1,
                    &format!(
                        r#"<geom type="capsule" fromto="{} {}" size="0.008" rgba="{rgba}" contype="0" conaffinity="0"/>"#,
                        w.nums(&what("visual"), a.as_slice())?,
                        w.nums(&what("visual"), &[b.x, b.y, b.z])?
                    ),
                );
            }
        }
        for (name, (body, t)) in &sites {
            if *body == Some(i) {
                let f = w.frame(name, t)?;
                w.line(d + 1, &format!(r#"<site name="{name}" {f} size="0.01"/>"#));
            }
        }
    }
    for i in (0..n).rev() {
        w.line(i + 2, "</body>");
    }
    w.line(1, "</worldbody>");
    w.line(1, "<actuator>");
    for j in joints {
        let mut attrs = format!(r#"name="{0}" joint="{0}" gear="1""#, escape(&j.name));
        if j.limits.torque.is_finite() {
            let t = j.limits.torque;
            let _ = write!(attrs, r#" ctrlrange="{}""#, w.nums(&format!("joint {} torque limit", j.name), &[-t, t])?);
        }
        w.line(2, &format!("<motor {attrs}/>"));
    }
    w.line(1, "</actuator>");
    w.line(0, "</mujoco>");
    Ok(w.out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sroc::model::robots;

    #[test]
    fn every_joint_body_and_motor_is_written_once() {
        let p = robots::puma560();
        let xml = to_mjcf(&p, &MjcfOptions::default()).unwrap();
        for i in 1..=6 {
            assert_eq!(xml.matches(&format!(r#"<body name="link{i}""#)).count(), 1);
            assert_eq!(xml.matches(&format!(r#"<joint name="joint{i}""#)).count(), 1);
            assert_eq!(xml.matches(&format!(r#"<motor name="joint{i}""#)).count(), 1);
        }
        assert_eq!(xml.matches("</body>").count(), 6);
        assert!(!xml.contains("inf") && !xml.contains("NaN"));
        // Link 1 of the AKB PUMA: massless, only Izz given; Ixx = Iyy raised for MuJoCo.
        assert!(xml.contains(r#"mass="1e-12" fullinertia="0.17500000000000002 0.17500000000000002 0.35 0 0 0""#), "{xml}");
        assert!(xml.contains("was [0.0, 0.0, 0.35, 0.0, 0.0, 0.0] -->"), "{xml}");
        assert!(xml.contains(r#"<body name="link2" pos="0 0.2435 2.7755575615628914e-17""#), "{xml}");
    }

    #[test]
    fn options_are_checked() {
        let p = robots::planar2();
        let bad = MjcfOptions { timestep: 0.0, ..Default::default() };
        assert_eq!(to_mjcf(&p, &bad).unwrap_err().to_string(), "timestep: expected a step > 0 s, got 0");
        let bad = MjcfOptions { integrator: "rk4".into(), ..Default::default() };
        assert!(to_mjcf(&p, &bad).unwrap_err().to_string().starts_with("integrator: expected one of RK4"));
    }

    #[test]
    fn body_frames_reproduce_forward_kinematics() {
        // Composing the written body frames with Rz(q) reproduces sroc's joint frames.
        let p = robots::puma560_std();
        let q = [0.3, -0.7, 1.1, 0.4, -0.9, 2.0];
        let kin = sroc::kinematics::forward_kinematics(&p, &p.joint_vector("q", &q).unwrap());
        let mut t = Iso3::identity();
        for (i, j) in p.joints().iter().enumerate() {
            t = t * body_frame(j) * Iso3::rotation(Vec3::z() * q[i]);
            let (r, o) = kin.joint_frame(i);
            assert!((t.rotation.to_rotation_matrix().matrix() - r).amax() < 1e-14);
            assert!((t.translation.vector - o).amax() < 1e-14);
        }
    }
}
