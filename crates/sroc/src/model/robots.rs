//! Built-in robots, selected by name with [`by_name`].
//!
//! | name | what |
//! |---|---|
//! | `puma560` | PUMA 560, Armstrong–Khatib–Burdick (1986) modified-DH kinematic and inertial parameters, as transcribed by Corke (`mdl_puma560akb.m`), with rotor inertia; the paper's Table 3. Control point at the wrist centre, oriented as frame 6. |
//! | `puma560-std` | roboticstoolbox-python's standard-DH `Puma560` (pedestal 0.67183 m, viscous friction), so that its documented test vectors can be checked. |
//! | `planar2` | planar two-link arm moving in the base x–y plane under gravity `−y`: the type I (elbow) example of the paper's Fig. 1; `s = a1 a2 sin q2 = det J`. |

use super::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Names of the built-in robots.
pub const NAMES: [&str; 3] = ["puma560", "puma560-std", "planar2"];

/// A built-in robot by name.
///
/// ```
/// assert_eq!(sroc::model::robots::by_name("planar2").unwrap().dof(), 2);
/// assert!(sroc::model::robots::by_name("puma").unwrap_err().to_string().contains("puma560"));
/// ```
pub fn by_name(name: &str) -> Result<Model, ModelError> {
    match name {
        "puma560" => Ok(puma560()),
        "puma560-std" => Ok(puma560_std()),
        "planar2" => Ok(planar2()),
        _ => Err(ModelError::Unknown { kind: "robot", name: name.into(), known: NAMES.join(", ") }),
    }
}

/// Peak joint torques of the PUMA 560 (N·m, link side) as commonly quoted in the literature on
/// minimum-time and torque-limited control of this arm: `[97.6, 186.4, 89.4, 24.2, 20.1, 21.3]`.
/// The primary source (the manufacturer's data as reproduced in that literature) could not be
/// checked from this workplace; treat them as representative, not authoritative. Joint torques
/// are referred to the same physical axes in both PUMA models here.
pub const PUMA560_TORQUE_LIMITS: [f64; 6] = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3];

/// The AKB PUMA 560 (modified DH, Craig convention; Corke's `mdl_puma560akb`):
///
/// | i | α_{i−1} | a_{i−1} (m) | d_i (m) | m (kg) | r (m) | I_xx, I_yy, I_zz (kg·m²) | J_m (kg·m²) | G |
/// |---|---|---|---|---|---|---|---|---|
/// | 1 | 0 | 0 | 0 | 0 | 0 | 0, 0, 0.35 | 291e-6 | −62.6111 |
/// | 2 | −π/2 | 0 | 0.2435 | 17.4 | 0.068, 0.006, −0.016 | 0.13, 0.524, 0.539 | 409e-6 | 107.815 |
/// | 3 | 0 | 0.4318 | −0.0934 | 4.8 | 0, −0.070, 0.014 | 0.066, 0.0125, 0.066 | 299e-6 | −53.7063 |
/// | 4 | π/2 | −0.0203 | 0.4331 | 0.82 | 0, 0, −0.019 | 1.8e-3, 1.8e-3, 1.3e-3 | 35e-6 | 76.0364 |
/// | 5 | −π/2 | 0 | 0 | 0.34 | 0 | 0.3e-3, 0.3e-3, 0.4e-3 | 35e-6 | 71.923 |
/// | 6 | π/2 | 0 | 0 | 0.09 | 0, 0, 0.032 | 0.15e-3, 0.15e-3, 0.04e-3 | 35e-6 | 76.686 |
///
/// No friction (unknown in the source). Torque limits [`PUMA560_TORQUE_LIMITS`]; no position
/// limits (the source gives none in this convention). Poses `qz = 0` (in wrist lock: `q5 = 0`),
/// `qr = [0, −π/2, π/2, 0, 0, 0]`, `qstretch = [0, 0, π/2, 0, 0, 0]` and
/// `qn = [0, −3π/4, 0, 0, π/4, π]` (roboticstoolbox's nominal pose mapped into this convention).
///
/// ```
/// let p = sroc::model::robots::puma560();
/// let arm: Vec<f64> = p.joints().iter().map(|j| j.armature()).collect();
/// assert!((arm[1] - 107.815f64.powi(2) * 409e-6).abs() < 1e-12);
/// ```
pub fn puma560() -> Model {
    let alpha = [0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2];
    let a = [0.0, 0.0, 0.4318, -0.0203, 0.0, 0.0];
    let d = [0.0, 0.2435, -0.0934, 0.4331, 0.0, 0.0];
    let m = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09];
    let r = [[0.0, 0.0, 0.0], [0.068, 0.006, -0.016], [0.0, -0.070, 0.014], [0.0, 0.0, -0.019], [0.0; 3], [0.0, 0.0, 0.032]];
    let inertia = [
        [0.0, 0.0, 0.35],
        [0.13, 0.524, 0.539],
        [0.066, 0.0125, 0.066],
        [1.8e-3, 1.8e-3, 1.3e-3],
        [0.3e-3, 0.3e-3, 0.4e-3],
        [0.15e-3, 0.15e-3, 0.04e-3],
    ];
    let jm = [291e-6, 409e-6, 299e-6, 35e-6, 35e-6, 35e-6];
    let g = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686];
    let mut b = ModelBuilder::new("puma560");
    for i in 0..6 {
        let [xx, yy, zz] = inertia[i];
        b = b.joint(
            JointSpec::revolute(DhConvention::Modified, Dh { a: a[i], alpha: alpha[i], d: d[i], theta: 0.0 })
                .named(format!("joint{}", i + 1))
                .with_inertial(Inertial::from_components(m[i], r[i], [xx, yy, zz, 0.0, 0.0, 0.0]))
                .with_drive(Drive { rotor_inertia: jm[i], gear_ratio: g[i] })
                .with_limits(Limits { torque: PUMA560_TORQUE_LIMITS[i], ..Limits::default() }),
        );
    }
    for s in puma560_singularities(a[3], d[3]) {
        b = b.singularity(s);
    }
    b.control_point("wrist_centre", FrameId::Link(6), Iso3::identity())
        .pose("qz", &[0.0; 6])
        .pose("qr", &[0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0])
        .pose("qstretch", &[0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0])
        .pose("qn", &[0.0, -3.0 * FRAC_PI_4, 0.0, 0.0, FRAC_PI_4, PI])
        .build()
        .expect("built-in puma560 is valid")
}

/// The PUMA 560's three singularities with the control point at the wrist centre (paper eq.
/// 18–19 and §7; `det J = det J11 · det J22`):
///
/// | name | factor `s_k(q)` | `s0_k` | singular frame, lost direction | joint | type |
/// |---|---|---|---|---|---|
/// | `elbow` | `d4 c3 − a3 s3` (zero at `θ3 ≈ 92.68°`, `−87.32°`) | 0.02 m | frame 2; the translation joints 1–3 reach least (≈ shoulder → wrist centre) | 3 | I, boundary |
/// | `head` | `d4 s23 + a2 c2 + a3 c23` = wrist-centre `x` in frame 1 | 0.03 m | frame 1, translation along `y1` | 1 | I, boundary (see below) |
/// | `wrist` | `−s5` | 0.1 (≈ 5.7°) | frame 4, rotation about `x4` | 4 | II |
///
/// The paper draws the elbow's lost direction along the line from the origin of frame 1 to
/// the wrist centre; with the shoulder offset `d2 + d3 = 0.15 m` that line is only near the
/// exactly lost translation, so the catalog uses the latter ([`LostDirection::LinearBlock`]),
/// which is what the SVD finds at elbow lock.
///
/// **Head lock is type I here, not type II as the paper says.** The paper's reasoning (null
/// motion is a rotation about axis 1 that keeps the wrist centre on the axis and only turns the
/// lost direction) holds for a PUMA without shoulder offset, and [`crate::singularity::classify`]
/// confirms type II for such a variant (`d2 + d3 = 0`; see the tests). With the real offset
/// `d2 + d3 = 0.1501 m` along `y1` the wrist centre can never come closer than 0.1501 m to axis
/// 1: head lock (`x` in frame 1 `= 0`) is the inner boundary of the workspace, the lost direction
/// `y1` is the radial one, and the null motion (joint 1 with joints 2–3 compensating) changes
/// `s_head` at first order (escape rate 0.126 of the gradient), so the arm leaves the region by
/// null motion: type I, on the (inner) workspace boundary.
pub fn puma560_singularities(a3: f64, d4: f64) -> [SingularityDecl; 3] {
    let r = (d4 * d4 + a3 * a3).sqrt();
    let delta = a3.atan2(d4);
    [
        SingularityDecl {
            name: "elbow".into(),
            measure: Measure::JointSine { joint: 2, offset: delta + FRAC_PI_2, scale: r },
            threshold: 0.02,
            frame: FrameId::Link(2),
            direction: LostDirection::LinearBlock { joints: 3 },
            associated_joint: 2,
            kind: SingularityType::I,
            boundary: true,
        },
        SingularityDecl {
            name: "head".into(),
            measure: Measure::PointCoordinate { frame: FrameId::Link(1), axis: 0, scale: 1.0 },
            threshold: 0.03,
            frame: FrameId::Link(1),
            direction: LostDirection::InFrame(crate::spatial::Vec6::new(0.0, 1.0, 0.0, 0.0, 0.0, 0.0)),
            associated_joint: 0,
            kind: SingularityType::I,
            boundary: true,
        },
        SingularityDecl {
            name: "wrist".into(),
            measure: Measure::JointSine { joint: 4, offset: 0.0, scale: -1.0 },
            threshold: 0.1,
            frame: FrameId::Link(4),
            direction: LostDirection::InFrame(crate::spatial::Vec6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0)),
            associated_joint: 3,
            kind: SingularityType::II,
            boundary: false,
        },
    ]
}

/// roboticstoolbox-python's standard-DH `Puma560` (`roboticstoolbox.models.DH.Puma560`, values
/// identical in v1.0.2–v1.3.0): pedestal `d1 = 26.45 in = 0.67183 m`, `d3 = 0.15005`,
/// `d4 = 0.4318`, `a2 = 0.4318`, `a3 = 0.0203`, `α = [π/2, 0, −π/2, π/2, −π/2, 0]`, its inertial
/// parameters, `J_m`, `G`, and viscous friction referred to the link side (`G² B`; its Coulomb
/// friction is not modelled). Position limits as in roboticstoolbox
/// (±160°, ±110°, ±135°, ±266°, ±100°, ±266°). Poses `qz`, `qr`, `qs`, `qn` as there.
pub fn puma560_std() -> Model {
    let deg = PI / 180.0;
    let d = [0.67183, 0.0, 0.15005, 0.4318, 0.0, 0.0];
    let a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let m = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09];
    let r = [[0.0; 3], [-0.3638, 0.006, 0.2275], [-0.0203, -0.0141, 0.070], [0.0, 0.019, 0.0], [0.0; 3], [0.0, 0.0, 0.032]];
    let inertia = [
        [0.0, 0.35, 0.0],
        [0.13, 0.524, 0.539],
        [0.066, 0.086, 0.0125],
        [1.8e-3, 1.3e-3, 1.8e-3],
        [0.3e-3, 0.4e-3, 0.3e-3],
        [0.15e-3, 0.15e-3, 0.04e-3],
    ];
    let jm = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6];
    let g = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686];
    let bm = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6];
    let qlim = [160.0, 110.0, 135.0, 266.0, 100.0, 266.0];
    // Link 3's published tensor violates the triangle inequality (0.086 > 0.066 + 0.0125); kept
    // as published, for the comparison with roboticstoolbox and Pinocchio.
    let mut b = ModelBuilder::new("puma560-std").allow_non_physical_inertia();
    for i in 0..6 {
        let [xx, yy, zz] = inertia[i];
        b = b.joint(
            JointSpec::revolute(DhConvention::Standard, Dh { a: a[i], alpha: alpha[i], d: d[i], theta: 0.0 })
                .named(format!("joint{}", i + 1))
                .with_inertial(Inertial::from_components(m[i], r[i], [xx, yy, zz, 0.0, 0.0, 0.0]))
                .with_drive(Drive { rotor_inertia: jm[i], gear_ratio: g[i] })
                .with_viscous(g[i] * g[i] * bm[i])
                .with_limits(Limits { lower: -qlim[i] * deg, upper: qlim[i] * deg, torque: PUMA560_TORQUE_LIMITS[i], ..Limits::default() }),
        );
    }
    b.control_point("wrist_centre", FrameId::Link(6), Iso3::identity())
        .pose("qz", &[0.0; 6])
        .pose("qr", &[0.0, FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0])
        .pose("qs", &[0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0])
        .pose("qn", &[0.0, FRAC_PI_4, PI, 0.0, FRAC_PI_4, 0.0])
        .build()
        .expect("built-in puma560-std is valid")
}

/// Planar two-link arm (standard DH, both axes along the base z): `a1 = 0.5 m`, `a2 = 0.4 m`,
/// masses 2.0 and 1.5 kg at mid-link, slender-rod inertias (`m a²/12` about the link's y and z
/// axes, `1e-3` about its x axis). Gravity `[0, −9.81, 0]` (in the plane of motion). Control
/// point at the tip (frame 2); task `[x, y]`. Elbow singularity at `q2 = 0` or `π` (type I, on
/// the workspace boundary at `q2 = 0`). Poses `zero` (stretched, singular) and `bent`.
pub fn planar2() -> Model {
    let link = |a: f64, m: f64| {
        let i = m * a * a / 12.0;
        JointSpec::revolute(DhConvention::Standard, Dh { a, ..Dh::default() })
            .with_inertial(Inertial::from_components(m, [-a / 2.0, 0.0, 0.0], [1e-3, i, i, 0.0, 0.0, 0.0]))
            .with_limits(Limits { torque: 50.0, ..Limits::default() })
    };
    ModelBuilder::new("planar2")
        .joint(link(0.5, 2.0).named("shoulder"))
        .joint(link(0.4, 1.5).named("elbow"))
        .gravity([0.0, -9.81, 0.0])
        .singularity(SingularityDecl {
            name: "elbow".into(),
            measure: Measure::JointSine { joint: 1, offset: 0.0, scale: 0.5 * 0.4 },
            threshold: 0.02,
            frame: FrameId::Base,
            direction: LostDirection::TowardControlPoint { from: FrameId::Base },
            associated_joint: 1,
            kind: SingularityType::I,
            boundary: true,
        })
        .control_point("tip", FrameId::Link(2), Iso3::identity())
        .task_axes(TaskAxes::PLANAR_XY)
        .pose("zero", &[0.0, 0.0])
        .pose("bent", &[0.3, 1.2])
        .build()
        .expect("built-in planar2 is valid")
}
