//! `sroc export mjcf`, running the built binary: the file it writes, and exit code 2 with a
//! message naming the argument on bad input. (That MuJoCo loads the file and reproduces sroc's
//! `A(q)` and `b + g` is tested from Python: `crates/sroc-py/tests/test_mjcf.py`.)

use std::path::PathBuf;
use std::process::{Command, Output};

fn sroc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_export");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn writes_one_body_joint_and_motor_per_joint_with_finite_numbers() {
    let out = tmp("puma560.xml");
    let o = sroc(&["export", "mjcf", "--robot", "puma560", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let xml = std::fs::read_to_string(&out).unwrap();
    assert!(xml.starts_with("<mujoco model=\"puma560\">") && xml.trim_end().ends_with("</mujoco>"));
    assert_eq!(xml.matches("<body ").count(), 6);
    assert_eq!(xml.matches("<joint ").count(), 6);
    assert_eq!(xml.matches("<motor ").count(), 6);
    assert!(xml.contains(r#"timestep="0.0002" integrator="RK4" gravity="0 0 -9.81""#));
    // Every attribute value is made of finite numbers or names.
    for bad in ["inf", "NaN", "nan"] {
        assert!(!xml.contains(bad), "{bad} in the export");
    }
}

#[test]
fn bad_arguments_exit_with_code_2_naming_the_argument() {
    let out = tmp("bad.xml");
    let out = out.to_str().unwrap();
    for (args, starts) in [
        (vec!["--robot", "puma", "--out", out], "error: unknown robot 'puma'"),
        (vec!["--robot", "puma560", "--timestep", "0", "--out", out], "error: --timestep:"),
        (vec!["--robot", "puma560", "--timestep", "nan", "--out", out], "error: --timestep:"),
        (vec!["--robot", "puma560", "--integrator", "rk4", "--out", out], "error: --integrator:"),
        (vec!["--robot", "puma560", "--tip", "link6", "--out", out], "error: puma560: tip link:"),
        (vec!["--robot", "puma560", "--out", "/nonexistent-dir/x.xml"], "error: --out:"),
    ] {
        let mut a = vec!["export", "mjcf"];
        a.extend(args.iter());
        let o = sroc(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.starts_with(starts), "{a:?}: {err}");
    }
}
