//! Instruction counts per call under callgrind: a program run with `--calls N` and with
//! `--calls 0` (same set-up, same item), the difference divided by `N`. Exact for code whose
//! path does not depend on the call (every item here: fixed states, or a pool cycled through
//! in the same order), and independent of the machine's load.

use crate::CliError;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Total instructions executed (`Ir`) by `program args…` under `valgrind --tool=callgrind`.
fn total_ir(program: &Path, args: &[String], out: &Path) -> Result<u64, CliError> {
    let _ = std::fs::remove_file(out);
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(program)
        .args(args)
        .output()
        .map_err(|e| CliError::Other(format!("--callgrind: cannot run valgrind (is it installed?): {e}")))?;
    if !status.status.success() {
        return Err(CliError::Other(format!(
            "--callgrind: {} {} failed under valgrind: {}",
            program.display(),
            args.join(" "),
            String::from_utf8_lossy(&status.stderr).lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        )));
    }
    let text = std::fs::read_to_string(out).map_err(|e| CliError::Other(format!("--callgrind: cannot read {}: {e}", out.display())))?;
    let _ = std::fs::remove_file(out);
    text.lines()
        .find_map(|l| l.strip_prefix("summary:").or_else(|| l.strip_prefix("totals:")))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .ok_or_else(|| CliError::Other(format!("--callgrind: no 'summary:' line in {}", out.display())))
}

/// Instructions per call of one item: `program base… --only item --calls N` minus the same
/// with `--calls 0`, divided by `N`.
pub fn per_call(program: &Path, base: &[String], item: &str, calls: u64) -> Result<f64, CliError> {
    let out = scratch();
    let with = |n: u64| {
        let mut a = base.to_vec();
        a.extend(["--only".into(), item.into(), "--calls".into(), n.to_string()]);
        a
    };
    let full = total_ir(program, &with(calls), &out)?;
    let empty = total_ir(program, &with(0), &out)?;
    Ok(full.saturating_sub(empty) as f64 / calls as f64)
}

/// A per-process scratch file for callgrind's output.
fn scratch() -> PathBuf {
    std::env::temp_dir().join(format!("sroc-bench-callgrind.{}.out", std::process::id()))
}
