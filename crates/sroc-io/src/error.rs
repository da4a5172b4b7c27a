//! The error type of every reader in this crate.

use thiserror::Error;

/// Why a robot (or other input file) could not be loaded.
///
/// Every message starts with the file it concerns (the `origin` given to a `parse_*`
/// function, or the path given to a `load_*` function), then names the offending key or
/// element and says what was expected, e.g.
///
/// ```text
/// robots/arm.toml: joints[2].mass: expected a mass ≥ 0 kg, got -1
/// arm.urdf: link 'forearm': has 2 child joints ('wrist', 'camera_mount'); expected a serial chain (at most one child joint per link)
/// ```
///
/// TOML syntax and type errors keep the `toml` crate's own message, which gives the line and
/// column and quotes the offending line.
#[derive(Debug, Error)]
pub enum IoError {
    /// The file could not be read.
    #[error("{path}: cannot read the file: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not well-formed: a TOML syntax error, a value of the wrong type, a missing
    /// or unknown key (TOML), or malformed XML (URDF).
    #[error("{origin}: {message}")]
    Syntax {
        /// The file (or other origin) of the text.
        origin: String,
        /// The parser's message (for TOML it includes line, column and the offending line).
        message: String,
        /// 1-based line of the error, when the parser reports a position.
        line: Option<usize>,
        /// 1-based column (in characters) of the error, when the parser reports a position.
        column: Option<usize>,
    },
    /// A value is well-formed but invalid (negative mass, non-positive-semi-definite inertia,
    /// `nan`, a pose of the wrong length, a branched URDF tree, …).
    #[error("{origin}: {key}: {message}")]
    Invalid {
        /// The file (or other origin) of the text.
        origin: String,
        /// The offending key (TOML, e.g. `joints[2].mass`, 0-based array indices) or element
        /// (URDF, e.g. `joint 'elbow'`, `link 'forearm'`).
        key: String,
        /// What is wrong, usually `expected …, got …`.
        message: String,
    },
    /// [`crate::resolve_robot`] was given neither a robot name nor a robot file.
    #[error("unknown robot '{name}': not a robot known by name ({known}) and not an existing .toml or .urdf file")]
    UnknownRobot {
        /// The name asked for.
        name: String,
        /// Comma-separated names: the built-in robots, then the shipped robot files.
        known: String,
    },
}

impl IoError {
    /// Shorthand for [`IoError::Invalid`].
    pub(crate) fn invalid(origin: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        IoError::Invalid { origin: origin.to_string(), key: key.into(), message: message.into() }
    }
}

/// 1-based line and column (in characters) of byte offset `pos` in `text`.
pub(crate) fn line_column(text: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(text.len());
    while !text.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &text[..pos];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é\nx", 1), (1, 1));
        assert_eq!(line_column("x", 99), (1, 2));
    }
}
