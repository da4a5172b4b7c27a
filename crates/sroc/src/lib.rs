//! # sroc — singularity-robust operational-space control
//!
//! Core library: robot [`model`]s, [`kinematics`], [`dynamics`], [`singularity`]
//! identification and the [`control`]lers. No I/O.
//!
//! Conventions (used throughout): SI units and radians; 6-vectors ordered `[linear; angular]`
//! (see [`spatial`]); joints numbered from 1 in user-facing text, as the paper counts, and from 0
//! in code indices. Joint-space vectors are fixed-capacity [`spatial::JVec`]s validated once by
//! [`model::Model::joint_vector`].
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

pub mod control;
pub mod discover;
pub mod dynamics;
pub mod inverse_kinematics;
pub mod kinematics;
pub mod linalg;
pub mod model;
pub mod singularity;
pub mod spatial;

pub use model::{Model, ModelError};
pub use spatial::{JVec, MAX_DOF};
