//! Poses as robot files and URDFs write them (`xyz` translation, `rpy` roll–pitch–yaw angles)
//! and numbers as TOML spells them; shared by [`crate::robot_file`] and [`crate::urdf`].

use sroc::spatial::{iso, rot_x, rot_y, rot_z, Iso3, Mat3, Vec3};

/// Formats a number as TOML spells it (`nan`, `inf`, `-inf`; otherwise Rust's shortest
/// round-trip form).
pub(crate) fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        x.to_string()
    }
}

/// Rotation `Rz(yaw) · Ry(pitch) · Rx(roll)` of `rpy = [roll, pitch, yaw]` (URDF roll–pitch–yaw).
pub(crate) fn rpy_matrix(rpy: [f64; 3]) -> Mat3 {
    let [r, p, y] = rpy;
    rot_z(y) * rot_y(p) * rot_x(r)
}

/// The rigid transform `(xyz, rpy)`: translation `xyz`, rotation [`rpy_matrix`]`(rpy)`.
pub(crate) fn xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Iso3 {
    iso(&rpy_matrix(rpy), &Vec3::from(xyz))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_urdf_convention() {
        let r = rpy_matrix([0.1, 0.2, 0.3]);
        let expect = nalgebra::Rotation3::from_euler_angles(0.1, 0.2, 0.3);
        assert!((r - expect.matrix()).norm() < 1e-15);
        // yaw alone rotates x onto y
        assert!((rpy_matrix([0.0, 0.0, std::f64::consts::FRAC_PI_2]) * Vec3::x() - Vec3::y()).norm() < 1e-15);
    }

    #[test]
    fn numbers_are_spelt_as_toml() {
        assert_eq!([fmt_num(f64::NAN), fmt_num(f64::INFINITY), fmt_num(f64::NEG_INFINITY), fmt_num(-1.5)], ["nan", "inf", "-inf", "-1.5"]);
    }
}
