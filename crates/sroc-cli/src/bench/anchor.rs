//! Anchor binaries (`tools/anchors/`): other libraries timed on the same robot, run by
//! `sroc bench` beside its own items.
//!
//! # Protocol (version 1)
//!
//! An anchor is an executable that accepts:
//!
//! * `--info`: prints its header and exits;
//! * `--seconds S`: times every item for about `S` seconds of batches (each batch ≥ 20 µs) and
//!   prints the header then one row per item;
//! * `--only NAME --calls N`: runs exactly `N` calls of item `NAME` after the same set-up and
//!   prints nothing timed (for callgrind: the difference between `N` and `0` calls is the cost
//!   of `N` calls).
//!
//! Its standard output is lines of text. The header is comment lines: `# sroc-anchor 1` first,
//! then `# anchor <name>` (e.g. `pinocchio-4.1.0`) and `# robot <sroc robot name>` (the name
//! `sroc bench --robot` reports, e.g. `puma560`, `panda`). Every other comment line (`#`) is
//! ignored. A row is five whitespace-separated fields, `<item> <min> <median> <max> ns`: the
//! item's name (no spaces) and the minimum, median and maximum nanoseconds per call over the
//! batches.

use crate::CliError;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One row of an anchor's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Item name.
    pub name: String,
    /// Minimum, median and maximum ns per call.
    pub min: f64,
    /// Median ns per call.
    pub median: f64,
    /// Maximum ns per call.
    pub max: f64,
}

/// The parsed output of one anchor run.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// `# anchor` name.
    pub anchor: String,
    /// `# robot` name.
    pub robot: String,
    /// The rows, in output order.
    pub rows: Vec<Row>,
}

/// Parses an anchor's output (see the module documentation).
pub fn parse(text: &str) -> Result<Report, String> {
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    match lines.next() {
        Some("# sroc-anchor 1") => {}
        other => return Err(format!("expected the first line '# sroc-anchor 1', got {:?}", other.unwrap_or(""))),
    }
    let (mut anchor, mut robot, mut rows) = (None, None, Vec::new());
    for l in lines {
        if let Some(c) = l.strip_prefix('#') {
            let mut f = c.split_whitespace();
            match (f.next(), f.next()) {
                (Some("anchor"), Some(v)) => anchor = Some(v.to_string()),
                (Some("robot"), Some(v)) => robot = Some(v.to_string()),
                _ => {}
            }
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        let num = |s: &str| s.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
        match f.as_slice() {
            [name, a, b, c, "ns"] => match (num(a), num(b), num(c)) {
                (Some(min), Some(median), Some(max)) if min <= median && median <= max => {
                    rows.push(Row { name: name.to_string(), min, median, max })
                }
                _ => return Err(format!("row '{l}': expected finite min ≤ median ≤ max ≥ 0")),
            },
            _ => return Err(format!("row '{l}': expected '<item> <min> <median> <max> ns'")),
        }
    }
    Ok(Report { anchor: anchor.ok_or("no '# anchor <name>' line")?, robot: robot.ok_or("no '# robot <name>' line")?, rows })
}

/// Runs `path` with `args` and parses its output; an error names the anchor.
pub fn run(path: &Path, args: &[String]) -> Result<Report, CliError> {
    let out =
        Command::new(path).args(args).output().map_err(|e| CliError::Input(format!("--anchor {}: cannot run it: {e}", path.display())))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(CliError::Other(format!("anchor {} failed ({}): {}", path.display(), out.status, err.trim())));
    }
    parse(&String::from_utf8_lossy(&out.stdout)).map_err(|e| CliError::Other(format!("anchor {}: {e}", path.display())))
}

/// Executables in the anchor directories (`target/anchors/` beside the running binary's
/// `target/<profile>/`, and under the current directory) that answer `--info` with the
/// protocol's header for `robot`. Files with a `.` in their name (sources, models, logs) are
/// skipped.
pub fn discover(robot: &str) -> Vec<PathBuf> {
    let mut dirs = vec![PathBuf::from("target/anchors")];
    if let Some(d) = std::env::current_exe().ok().and_then(|e| e.parent().and_then(Path::parent).map(|t| t.join("anchors"))) {
        dirs.push(d);
    }
    let mut seen = Vec::new();
    let mut found = Vec::new();
    for d in dirs {
        let Ok(canon) = d.canonicalize() else { continue };
        if seen.contains(&canon) {
            continue;
        }
        seen.push(canon);
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.contains('.') || !is_executable(&p) {
                continue;
            }
            if let Ok(r) = run(&p, &["--info".into()]) {
                if r.robot == robot {
                    found.push(p);
                }
            }
        }
    }
    found
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}

/// The anchor item a sroc item is compared with, for an anchor named `anchor`: Pinocchio's
/// `rnea`, `crba`, `nle`, `aba` (against `forward_dynamics`), `jacobian` (against
/// `fk+jacobian`) and its plain OSC tick `osc_tick` (against every tick); MuJoCo's `step_rk4`,
/// `step_euler` and `forward` (`mj_forward`, against `forward_dynamics`).
pub fn counterpart(anchor: &str, item: &str) -> Option<&'static str> {
    if anchor.starts_with("pinocchio") {
        return match item {
            "rnea" => Some("rnea"),
            "crba" => Some("crba"),
            "nonlinear_effects" => Some("nle"),
            "forward_dynamics" => Some("aba"),
            "fk+jacobian" => Some("jacobian"),
            t if t.starts_with("tick:") => Some("osc_tick"),
            _ => None,
        };
    }
    if anchor.starts_with("mujoco") {
        return match item {
            "step_rk4" => Some("step_rk4"),
            "step_euler" => Some("step_euler"),
            "forward_dynamics" => Some("forward"),
            _ => None,
        };
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_rows_and_header() {
        let r = parse("# sroc-anchor 1\n# anchor pinocchio-4.1.0\n# robot puma560\n# note x\nrnea 1.5 2 3 ns\n").unwrap();
        assert_eq!((r.anchor.as_str(), r.robot.as_str()), ("pinocchio-4.1.0", "puma560"));
        assert_eq!(r.rows, vec![Row { name: "rnea".into(), min: 1.5, median: 2.0, max: 3.0 }]);
    }

    #[test]
    fn rejects_bad_output() {
        assert!(parse("rnea 1 2 3 ns").is_err());
        assert!(parse("# sroc-anchor 1\n# anchor a\n# robot r\nrnea 3 2 1 ns").is_err());
        assert!(parse("# sroc-anchor 1\n# anchor a\n# robot r\nrnea nan 2 3 ns").is_err());
        assert!(parse("# sroc-anchor 1\n# anchor a\n# robot r\nrnea 812.0 ns").is_err());
        assert!(parse("# sroc-anchor 1\n# robot r\n").is_err());
    }
}
