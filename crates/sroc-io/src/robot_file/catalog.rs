//! The `[[singularities]]` tables: conversion into the core's [`SingularityDecl`]s.

use super::schema::{DirectionFile, MeasureFile, SingularityFile, SingularityTypeFile};
use super::Checker;
use crate::error::IoError;
use sroc::model::{LostDirection, Measure, SingularityDecl, SingularityType};
use sroc::spatial::Vec6;

/// A 1-based joint number of the file as a 0-based index. Numbers `< 1` are rejected here (they
/// have no index); numbers `> n` are left to [`sroc::model::ModelBuilder::build`], whose typed
/// error location is mapped back to `key` by [`super::keys::toml_key`].
fn joint_index(c: &Checker, key: &str, joint: i64, n: usize) -> Result<usize, IoError> {
    if joint < 1 {
        return Err(c.err(key, format!("expected a joint in 1..={n} (1-based), got {joint}")));
    }
    Ok(usize::try_from(joint - 1).unwrap_or(usize::MAX))
}

/// The core's declaration of `singularities[i]` (joint numbers converted to 0-based). Checks
/// what the file states in its own terms: unique, non-empty names (naming the other table),
/// finite numbers (spelt as TOML), joint numbers `≥ 1`; the rest (threshold `> 0`, joints and
/// frames in range, unit direction) is checked by [`sroc::model::ModelBuilder::build`].
pub(super) fn singularity_decl(c: &Checker, i: usize, all: &[SingularityFile], n: usize) -> Result<SingularityDecl, IoError> {
    let s = &all[i];
    let k = |key: &str| format!("singularities[{i}].{key}");
    if s.name.is_empty() {
        return Err(c.err(k("name"), "expected a non-empty name"));
    }
    if let Some(o) = all[..i].iter().position(|o| o.name == s.name) {
        return Err(c.err(k("name"), format!("expected a unique singularity name, got '{}' (also singularities[{o}])", s.name)));
    }
    c.finite(&k("threshold"), &[s.threshold])?;
    let measure = match s.measure {
        MeasureFile::JointSine { joint, offset, scale } => {
            c.finite(&k("measure.offset"), &[offset])?;
            c.finite(&k("measure.scale"), &[scale])?;
            Measure::JointSine { joint: joint_index(c, &k("measure.joint"), joint, n)?, offset, scale }
        }
        MeasureFile::PointCoordinate { frame, axis, scale } => {
            c.finite(&k("measure.scale"), &[scale])?;
            Measure::PointCoordinate { frame: frame.id(), axis: axis as usize, scale }
        }
        MeasureFile::LinkPointCoordinate { link, point, frame, axis, offset, scale } => {
            c.finite(&k("measure.point"), &point)?;
            c.finite(&k("measure.offset"), &[offset])?;
            c.finite(&k("measure.scale"), &[scale])?;
            Measure::LinkPointCoordinate { link: link.id(), point: point.into(), frame: frame.id(), axis: axis as usize, offset, scale }
        }
        MeasureFile::TaskDeterminant {} => Measure::TaskDeterminant,
        MeasureFile::SigmaMin {} => Measure::SigmaMin,
    };
    let direction = match s.direction {
        DirectionFile::InFrame { vector } => {
            c.finite(&k("direction.vector"), &vector)?;
            LostDirection::InFrame(Vec6::from(vector))
        }
        DirectionFile::ScrewInFrame { vector } => {
            c.finite(&k("direction.vector"), &vector)?;
            LostDirection::ScrewInFrame(Vec6::from(vector))
        }
        DirectionFile::TowardControlPoint { from } => LostDirection::TowardControlPoint { from: from.id() },
        DirectionFile::LinearBlock { joints } => LostDirection::LinearBlock { joints },
        DirectionFile::Svd {} => LostDirection::Svd,
    };
    Ok(SingularityDecl {
        name: s.name.clone(),
        measure,
        threshold: s.threshold,
        frame: s.frame.id(),
        direction,
        associated_joint: joint_index(c, &k("associated_joint"), s.associated_joint, n)?,
        kind: match s.kind {
            SingularityTypeFile::I => SingularityType::I,
            SingularityTypeFile::II => SingularityType::II,
        },
        boundary: s.boundary,
    })
}
