//! Helpers shared by the integration tests.
#![allow(dead_code)]

use sroc::kinematics::{forward_kinematics, Point};
use sroc::model::{FrameId, Model};
use sroc::spatial::{rotation, JMat, JVec};
use std::path::PathBuf;

/// `robots/<name>` at the repository root.
pub fn robots_dir(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(name)
}

/// Deterministic pseudo-random numbers (xorshift64*), uniform in `[lo, hi)`.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn jvec(&mut self, n: usize, scale: f64) -> JVec {
        let mut v = JVec::zeros();
        for i in 0..n {
            v[i] = self.uniform(-scale, scale);
        }
        v
    }
}

/// Largest absolute difference of the leading `n × n` blocks.
pub fn mat_diff(a: &JMat, b: &JMat, n: usize) -> f64 {
    (a - b).view((0, 0), (n, n)).abs().max()
}

/// Largest absolute difference of the leading `n` entries.
pub fn vec_diff(a: &JVec, b: &JVec, n: usize) -> f64 {
    (a - b).rows(0, n).abs().max()
}

/// World pose difference (rotation and position) of a point in two models.
pub fn pose_diff(ma: &Model, pa: &Point, mb: &Model, pb: &Point, q: &JVec) -> f64 {
    let ta = forward_kinematics(ma, q).pose(ma, pa);
    let tb = forward_kinematics(mb, q).pose(mb, pb);
    let dr = (rotation(&ta) - rotation(&tb)).abs().max();
    let dp = (ta.translation.vector - tb.translation.vector).abs().max();
    dr.max(dp)
}

/// All frames of a model worth comparing: base, every link, flange, control point.
pub fn all_points(m: &Model) -> Vec<Point> {
    let mut v = vec![Point::origin(FrameId::Base), Point::origin(FrameId::Flange), Point::control_point(m)];
    for k in 1..=m.dof() {
        v.push(Point::origin(FrameId::Link(k)));
    }
    v
}
