//! Trajectories of the control point: Cartesian segments (straight line plus rotation about a
//! fixed axis, i.e. slerp), joint-space segments and holds, each with quintic time scaling
//! `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = t/T` (zero velocity and acceleration at both ends).

use sroc::control::{Preview, TaskReference};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{FrameId, Model};
use sroc::spatial::{JVec, Mat3, Vec3, Vec6};

/// In which frame a relative Cartesian move is expressed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MoveFrame {
    /// The base frame.
    Base,
    /// A model frame, taken at the start of the segment and then fixed in the base frame (the
    /// paper's "along −x4").
    AtStart(FrameId),
}

/// One segment.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// Relative Cartesian move: translate by `translation` and rotate by `angle` about `axis`
    /// (both in `frame`), with quintic timing over `duration` seconds.
    Cartesian {
        /// Duration (s).
        duration: f64,
        /// Translation (m), in `frame`.
        translation: Vec3,
        /// Unit rotation axis, in `frame`.
        axis: Vec3,
        /// Rotation angle (rad).
        angle: f64,
        /// Frame of the move.
        frame: MoveFrame,
    },
    /// Joint-space move to `q` (absolute), quintic timing.
    Joint {
        /// Duration (s).
        duration: f64,
        /// Target joint positions.
        q: JVec,
    },
    /// Stand still.
    Hold {
        /// Duration (s).
        duration: f64,
    },
}

impl Segment {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            Segment::Cartesian { duration, .. } | Segment::Joint { duration, .. } | Segment::Hold { duration } => *duration,
        }
    }
}

/// Quintic time scaling: `(s, ṡ, s̈)` at `t` of a segment of length `T`.
pub fn quintic(t: f64, duration: f64) -> (f64, f64, f64) {
    if duration <= 0.0 {
        return (1.0, 0.0, 0.0);
    }
    let x = (t / duration).clamp(0.0, 1.0);
    let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let sd = 30.0 * x * x * (1.0 - x) * (1.0 - x) / duration;
    let sdd = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (duration * duration);
    (s, sd, sdd)
}

fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    if angle == 0.0 || axis.norm() == 0.0 {
        return Mat3::identity();
    }
    *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle).matrix()
}

/// A resolved segment: start pose and base-frame quantities.
#[derive(Debug, Clone, Copy)]
enum Resolved {
    Cartesian { t0: f64, duration: f64, p0: Vec3, r0: Mat3, dp: Vec3, axis: Vec3, angle: f64 },
    Joint { t0: f64, duration: f64, q0: JVec, q1: JVec },
    Hold { t0: f64, p: Vec3, r: Mat3 },
}

/// A sequence of segments resolved from an initial configuration.
#[derive(Debug, Clone)]
pub struct Trajectory {
    segments: Vec<Resolved>,
    holds: Vec<(f64, f64)>,
    total: f64,
}

impl Trajectory {
    /// Resolves `segments` starting at configuration `q0`: each segment starts at the pose where
    /// the previous one ended. A joint segment starts at the previous joint segment's target (or
    /// `q0`), so joint segments must precede Cartesian ones ([`crate::scenario`] checks this).
    pub fn new(model: &Model, q0: &JVec, segments: &[Segment]) -> Trajectory {
        let cp = Point::control_point(model);
        let kin = forward_kinematics(model, q0);
        let (mut r, mut p) = kin.point_frame(model, &cp);
        let mut q = *q0;
        let mut t = 0.0;
        let mut out = Vec::new();
        let mut holds = Vec::new();
        for s in segments {
            match s {
                Segment::Cartesian { duration, translation, axis, angle, frame } => {
                    let rf = match frame {
                        MoveFrame::Base => Mat3::identity(),
                        MoveFrame::AtStart(f) => forward_kinematics(model, &q).frame(model, *f).0,
                    };
                    let dp = rf * translation;
                    let ax = rf * axis;
                    out.push(Resolved::Cartesian { t0: t, duration: *duration, p0: p, r0: r, dp, axis: ax, angle: *angle });
                    p += dp;
                    r = axis_angle(&ax, *angle) * r;
                }
                Segment::Joint { duration, q: q1 } => {
                    out.push(Resolved::Joint { t0: t, duration: *duration, q0: q, q1: *q1 });
                    q = *q1;
                    let (rr, pp) = forward_kinematics(model, &q).point_frame(model, &cp);
                    r = rr;
                    p = pp;
                }
                Segment::Hold { duration } => {
                    out.push(Resolved::Hold { t0: t, p, r });
                    holds.push((t, t + duration));
                }
            }
            t += s.duration();
        }
        Trajectory { segments: out, holds, total: t }
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.total
    }

    /// Time intervals of hold segments.
    pub fn holds(&self) -> &[(f64, f64)] {
        &self.holds
    }

    /// The reference at time `t` with the pose `horizon` seconds ahead as its preview (none for
    /// `None`; times past the end give the final pose).
    pub fn reference_with_preview(&self, model: &Model, t: f64, horizon: Option<f64>) -> TaskReference {
        let mut r = self.reference(model, t);
        if let Some(h) = horizon {
            let ahead = self.reference(model, t + h);
            r.preview = Some(Preview { horizon: h, position: ahead.position, rotation: ahead.rotation });
        }
        r
    }

    /// The reference at time `t` (clamped to the trajectory's span), without a preview.
    pub fn reference(&self, model: &Model, t: f64) -> TaskReference {
        // The last segment starting at or before `t` (the first one before the start): a binary
        // search, the start times being increasing, so long trajectories cost O(log n) a tick.
        let started = self.segments.partition_point(|s| {
            let t0 = match s {
                Resolved::Cartesian { t0, .. } | Resolved::Joint { t0, .. } | Resolved::Hold { t0, .. } => *t0,
            };
            t >= t0
        });
        let seg = self.segments.get(started.saturating_sub(1));
        let Some(seg) = seg else {
            return TaskReference::at(Vec3::zeros(), Mat3::identity());
        };
        match *seg {
            Resolved::Cartesian { t0, duration, p0, r0, dp, axis, angle } => {
                let (s, sd, sdd) = quintic(t - t0, duration);
                let k = if axis.norm() > 0.0 { axis.normalize() } else { Vec3::zeros() };
                let v = dp * sd;
                let w = k * (angle * sd);
                let a = dp * sdd;
                let al = k * (angle * sdd);
                TaskReference {
                    position: p0 + dp * s,
                    rotation: axis_angle(&k, angle * s) * r0,
                    twist: Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z),
                    accel: Vec6::new(a.x, a.y, a.z, al.x, al.y, al.z),
                    preview: None,
                }
            }
            Resolved::Joint { t0, duration, q0, q1 } => {
                let (s, sd, sdd) = quintic(t - t0, duration);
                let dq = q1 - q0;
                let q = q0 + dq * s;
                let qd = dq * sd;
                let qdd = dq * sdd;
                let cp = Point::control_point(model);
                let kin = forward_kinematics(model, &q);
                let (r, p) = kin.point_frame(model, &cp);
                let j = jacobian(model, &kin, &cp, Expressed::Base);
                TaskReference {
                    position: p,
                    rotation: r,
                    twist: j * qd,
                    accel: j * qdd + bias_acceleration(model, &kin, &qd, &cp),
                    preview: None,
                }
            }
            Resolved::Hold { p, r, .. } => TaskReference::at(p, r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sroc::model::robots;

    #[test]
    fn quintic_boundary_conditions_and_derivatives() {
        let (s0, v0, a0) = quintic(0.0, 2.0);
        let (s1, v1, a1) = quintic(2.0, 2.0);
        assert_eq!((s0, v0, a0), (0.0, 0.0, 0.0));
        assert!((s1 - 1.0).abs() < 1e-15 && v1.abs() < 1e-15 && a1.abs() < 1e-15);
        let h = 1e-6;
        for t in [0.3, 1.0, 1.7] {
            let (sp, vp, _) = quintic(t + h, 2.0);
            let (sm, vm, _) = quintic(t - h, 2.0);
            let (_, v, a) = quintic(t, 2.0);
            assert!(((sp - sm) / (2.0 * h) - v).abs() < 1e-8);
            assert!(((vp - vm) / (2.0 * h) - a).abs() < 1e-6);
        }
    }

    #[test]
    fn relative_move_in_frame_4_at_start() {
        let p = robots::puma560();
        let q0 = p.pose("qz").unwrap();
        let seg = Segment::Cartesian {
            duration: 2.0,
            translation: Vec3::new(-0.15, 0.0, 0.0),
            axis: Vec3::x(),
            angle: 15f64.to_radians(),
            frame: MoveFrame::AtStart(FrameId::Link(4)),
        };
        let tr = Trajectory::new(&p, &q0, &[seg, Segment::Hold { duration: 1.0 }]);
        let start = tr.reference(&p, 0.0);
        let end = tr.reference(&p, 2.5);
        // x4 at q = 0 is the base x axis.
        assert!((end.position - start.position - Vec3::new(-0.15, 0.0, 0.0)).norm() < 1e-12);
        let rel = start.rotation.transpose() * end.rotation;
        assert!((sroc::spatial::rotation_angle(&Mat3::identity(), &rel) - 15f64.to_radians()).abs() < 1e-12);
        let mid = tr.reference(&p, 1.0);
        assert!((mid.twist[0] + 0.15 * 30.0 * 0.25 * 0.25 / 2.0).abs() < 1e-12);
        assert_eq!(tr.holds(), &[(2.0, 3.0)]);
    }
}
