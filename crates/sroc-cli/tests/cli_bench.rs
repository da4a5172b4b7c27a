//! `sroc bench --json`: the result names (`fk`, …, `tick:<controller>:<inside|outside>`) and fields it reports, and bad input.

use std::process::Command;

fn sroc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sroc")).args(args).output().expect("run sroc")
}

#[test]
fn bench_json_lists_kernels_and_every_controller_tick() {
    let out = sroc(&["bench", "--robot", "puma560", "--seconds", "0.005", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["robot"], "puma560");
    let names: Vec<String> = v["results"].as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap().to_string()).collect();
    for k in ["fk", "jacobian", "rnea", "crba", "forward_dynamics"] {
        assert!(names.iter().any(|n| n == k), "missing {k} in {names:?}");
    }
    for c in sroc::control::names() {
        for region in ["inside", "outside"] {
            let n = format!("tick:{c}:{region}");
            assert!(names.contains(&n), "missing {n}");
        }
    }
    for r in v["results"].as_array().unwrap() {
        let ns = r["ns_median"].as_f64().unwrap();
        assert!(ns > 0.0 && ns < 1e6, "{r}");
    }
    // The inside state really is inside one region.
    assert_eq!(v["inside"]["active"].as_array().unwrap().len(), 1);
}

#[test]
fn bench_rejects_bad_input_with_exit_code_2() {
    for args in [&["bench", "--seconds", "-1"][..], &["bench", "--robot", "nosuch"][..], &["bench", "--seconds", "nan"][..]] {
        let out = sroc(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(!out.stderr.is_empty());
    }
}
