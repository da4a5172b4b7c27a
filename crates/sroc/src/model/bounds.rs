//! The physically meaningful magnitudes every model and every joint-space input is checked
//! against, once, at the boundary. A value beyond them cannot describe a robot arm (and could
//! overflow the algorithms to infinity), so [`super::ModelBuilder::build`] refuses it with the
//! offending field named and the accepted range stated; the simulator and the command-line tool
//! use the same bounds for their inputs (initial configurations, `--q`, `--qd`, map ranges,
//! scenario moves).
//!
//! | quantity | bound | applies to |
//! |---|---|---|
//! | length | `|x| ≤` [`MAX_LENGTH`] = 10³ m | DH `a`, `d`; centre of mass; the translation of every transform (base, tool, control point, URDF placements) |
//! | angle | `|x| ≤` [`MAX_ANGLE`] = 4π rad | DH `α`, `θ` (a larger one is likely given in degrees) |
//! | mass | `0 ≤ m ≤` [`MAX_MASS`] = 10⁶ kg | link masses |
//! | inertia | `|Iᵢⱼ| ≤` [`MAX_INERTIA`] = 10¹² kg·m² (`MAX_MASS · MAX_LENGTH²`) | inertia tensors, rotor inertia |
//! | gear ratio | `|G| ≤` [`MAX_GEAR_RATIO`] = 10⁴ | drives |
//! | viscous friction | `0 ≤ B ≤` [`MAX_VISCOUS`] = 10⁹ N·m·s/rad | joints |
//! | gravity | `|gᵢ| ≤` [`MAX_GRAVITY`] = 10³ m/s² | the gravity vector |
//! | joint position | `|qᵢ| ≤` [`MAX_JOINT_POSITION`] = 10³ rad or m | named poses; inputs `q` |
//! | joint speed | `|q̇ᵢ| ≤` [`MAX_JOINT_SPEED`] = 10³ rad/s or m/s | inputs `q̇` |
//! | velocity limit | `≥` [`MIN_VELOCITY_LIMIT`] = 10⁻⁶ rad/s or m/s (or none) | joint limits |
//!
//! Within these bounds the kinematic and dynamic quantities of an 8-joint chain stay far from
//! `f64` overflow (the largest, a Coriolis torque, is below `m l² q̇² ≈ 10²⁰`).

/// Largest length (m).
pub const MAX_LENGTH: f64 = 1e3;
/// Largest DH angle (rad): two turns.
pub const MAX_ANGLE: f64 = 4.0 * std::f64::consts::PI;
/// Largest link mass (kg).
pub const MAX_MASS: f64 = 1e6;
/// Largest inertia entry (kg·m²).
pub const MAX_INERTIA: f64 = 1e12;
/// Largest gear ratio magnitude.
pub const MAX_GEAR_RATIO: f64 = 1e4;
/// Largest viscous friction coefficient (N·m·s/rad or N·s/m).
pub const MAX_VISCOUS: f64 = 1e9;
/// Largest gravity component (m/s²).
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest joint position magnitude (rad or m).
pub const MAX_JOINT_POSITION: f64 = 1e3;
/// Largest joint speed magnitude (rad/s or m/s).
pub const MAX_JOINT_SPEED: f64 = 1e3;

/// Smallest velocity limit (rad/s or m/s): `|q̇| / q̇_max` stays finite.
pub const MIN_VELOCITY_LIMIT: f64 = 1e-6;

/// Checks `|x| ≤ bound` for every entry (all finite), returning the first offending entry's
/// index and value.
pub fn first_beyond(v: &[f64], bound: f64) -> Option<(usize, f64)> {
    v.iter().copied().enumerate().find(|(_, x)| !(x.abs() <= bound))
}
