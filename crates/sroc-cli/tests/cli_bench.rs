//! `sroc bench`: the items (`fk`, …, `step_euler`, `tick:<controller>:<state>`) and the states
//! it reports, min ≤ median ≤ max, the anchor protocol (with a fake anchor), the `--only` mode
//! callgrind uses, and bad input.

use std::path::PathBuf;
use std::process::Command;

fn sroc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = sroc(args);
    assert!(out.status.success(), "sroc {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn names(v: &serde_json::Value) -> Vec<String> {
    v["results"].as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap().to_string()).collect()
}

fn bad_input(args: &[&str], needle: &str) {
    let out = sroc(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: expected '{needle}' in: {err}");
}

#[test]
fn bench_json_lists_kernels_and_every_controller_tick_at_every_state() {
    let v = json(&["bench", "--robot", "puma560", "--seconds", "0.01", "--no-anchors", "--json"]);
    assert_eq!(v["robot"], "puma560");
    assert_eq!(v["dof"], 6);
    let names = names(&v);
    for k in ["fk", "fk+jacobian", "jacobian", "rnea", "crba", "nonlinear_effects", "forward_dynamics", "step_rk4", "step_euler"] {
        assert!(names.iter().any(|n| n == k), "missing {k} in {names:?}");
    }
    // One state outside, one inside each region of the PUMA's catalog, a double singularity and
    // a blend band (the seeded search finds all of them for the PUMA).
    let states: Vec<&str> = v["states"].as_array().unwrap().iter().map(|s| s["label"].as_str().unwrap()).collect();
    for s in ["outside", "inside:wrist", "inside:elbow", "inside:head"] {
        assert!(states.contains(&s), "missing state {s} in {states:?}");
    }
    assert!(states.iter().any(|s| s.starts_with("double:")), "{states:?}");
    assert!(states.iter().any(|s| s.starts_with("blend:")), "{states:?}");
    for s in v["states"].as_array().unwrap() {
        let label = s["label"].as_str().unwrap();
        let active: Vec<&str> = s["active"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
        let blend = s["blend"].as_f64().unwrap();
        match label.split_once(':') {
            None => assert!(active.is_empty() && blend == 1.0, "{s}"),
            Some(("inside", r)) => assert!(active == [r] && blend == 0.0, "{s}"),
            Some(("double", rs)) => assert!(active.len() >= 2 && rs == active.join("+"), "{s}"),
            Some(("blend", r)) => assert!(active == [r] && blend > 0.05 && blend < 0.95, "{s}"),
            _ => panic!("unexpected state {s}"),
        }
        for c in sroc::control::names() {
            let n = format!("tick:{c}:{label}");
            assert!(names.contains(&n), "missing {n}");
        }
    }
    for r in v["results"].as_array().unwrap() {
        let (lo, med, hi) = (r["ns_min"].as_f64().unwrap(), r["ns_median"].as_f64().unwrap(), r["ns_max"].as_f64().unwrap());
        assert!(lo > 0.0 && lo <= med && med <= hi && hi.is_finite(), "{r}");
        assert!(med < 1e6, "{r}");
        assert!(r["batches"].as_u64().unwrap() >= 5 && r["calls_per_batch"].as_u64().unwrap() >= 1, "{r}");
        assert!(r["compare"].as_array().unwrap().is_empty(), "{r}");
    }
    // The Python bindings' bench reads these two.
    assert_eq!(v["inside"]["active"].as_array().unwrap().len(), 1);
    assert_eq!(v["outside"]["label"], "outside");
}

#[test]
fn bench_per_joint_count_and_filters() {
    for (robot, dof) in [("planar2", 2), ("puma560", 6)] {
        let v = json(&["bench", "--robot", robot, "--seconds", "0.003", "--no-anchors", "--kernels-only", "--json"]);
        assert_eq!(v["dof"], dof);
        assert_eq!(names(&v).len(), 10, "{robot}");
    }
    let v = json(&["bench", "--seconds", "0.003", "--no-anchors", "--filter", "tick:sr-osc:", "--json"]);
    assert!(names(&v).iter().all(|n| n.starts_with("tick:sr-osc:")), "{:?}", names(&v));
    let out = sroc(&["bench", "--robot", "planar2", "--list"]);
    let list = String::from_utf8_lossy(&out.stdout);
    assert!(list.lines().any(|l| l == "tick:sr-osc:inside:elbow"), "{list}");
}

/// A fake anchor (a shell script speaking the protocol) for robot `robot`.
fn fake_anchor(robot: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fake_anchor_{robot}"));
    let script = format!(
        "#!/bin/sh\necho '# sroc-anchor 1'\necho '# anchor pinocchio-fake'\necho '# robot {robot}'\n[ \"$1\" = --info ] && exit 0\n\
         echo 'rnea 100 200 300 ns'\necho 'osc_tick 1000 2000 30000 ns'\necho 'extra 1 1 1 ns'\n"
    );
    std::fs::write(&p, script).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    p
}

#[cfg(unix)]
#[test]
fn bench_runs_anchors_around_rounds_and_reports_ratios() {
    let a = fake_anchor("puma560");
    let a = a.to_str().unwrap();
    let v = json(&[
        "bench",
        "--seconds",
        "0.004",
        "--rounds",
        "2",
        "--anchor",
        a,
        "--filter",
        "rnea",
        "--filter",
        "tick:osc:outside",
        "--json",
    ]);
    assert_eq!(v["anchors"][0]["runs"], 3, "before each of 2 rounds and after the last");
    assert_eq!(v["anchors"][0]["items"].as_array().unwrap().len(), 3);
    for r in v["results"].as_array().unwrap() {
        let c = &r["compare"][0];
        let want = if r["name"] == "rnea" { "rnea" } else { "osc_tick" };
        assert_eq!(c["item"], want, "{r}");
        let ratio = c["ratio_median"].as_f64().unwrap();
        assert!((ratio - r["ns_median"].as_f64().unwrap() / c["ns_median"].as_f64().unwrap()).abs() < 1e-12, "{r}");
        assert!(c["ratio_min"].as_f64().unwrap() > 0.0, "{r}");
    }
    bad_input(&["bench", "--robot", "planar2", "--anchor", a, "--seconds", "0.001"], "it times robot 'puma560', not 'planar2'");
}

#[test]
fn only_mode_runs_one_item_quietly() {
    let out = sroc(&["bench", "--only", "step_rk4", "--calls", "10"]);
    assert!(out.status.success() && out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = sroc(&["bench", "--only", "tick:sr-osc:inside:wrist", "--calls", "10", "--q", "0.3,-0.5,0.4,0.7,0.03,-0.4"]);
    assert!(out.status.success() && out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    bad_input(&["bench", "--only", "nope", "--calls", "1"], "no item 'nope'");
    bad_input(&["bench", "--only", "tick:sr-osc:x", "--calls", "1"], "needs --q");
    bad_input(&["bench", "--only", "tick:nope:x", "--calls", "1", "--q", "0,0,0,0,0,0"], "no controller 'nope'");
}

#[test]
fn callgrind_counts_instructions_per_call_when_valgrind_is_installed() {
    if Command::new("valgrind").arg("--version").output().is_err() {
        eprintln!("valgrind not installed: skipped");
        return;
    }
    let v = json(&[
        "bench",
        "--seconds",
        "0.002",
        "--no-anchors",
        "--filter",
        "jacobian",
        "--kernels-only",
        "--callgrind",
        "--callgrind-calls",
        "200",
        "--json",
    ]);
    for r in v["results"].as_array().unwrap() {
        let ir = r["ir_per_call"].as_f64().unwrap();
        assert!(ir > 100.0 && ir < 20_000.0, "{r}");
    }
}

#[test]
fn bench_rejects_bad_input_with_exit_code_2() {
    for (args, needle) in [
        (&["bench", "--seconds", "-1"][..], "--seconds"),
        (&["bench", "--robot", "nosuch"][..], "nosuch"),
        (&["bench", "--seconds", "nan"][..], "--seconds"),
        (&["bench", "--rounds", "0"][..], "--rounds"),
        (&["bench", "--anchor", "no/such/anchor"][..], "no such file"),
        (&["bench", "--filter", "no-such-item", "--no-anchors"][..], "no item matches"),
        (&["bench", "--calls", "3"][..], "--only"),
    ] {
        bad_input(args, needle);
    }
}
