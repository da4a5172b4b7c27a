//! Mutation fuzzing of every input file the tools read: the shipped robot files
//! (`robots/*.toml`), URDFs (`robots/**/*.urdf`) and scenario files (`scenarios/*.toml`), mutated
//! by byte flips, token and line swaps, number replacement with extremes, splices from other
//! files and truncation. Seeded and deterministic: input `i` of seed `s` is always the same.
//!
//! Each input goes through the library loaders in-process (under `catch_unwind`, watched by a
//! time limit), and every [`PROCESS_EVERY`]-th also through the built `sroc` binary (`inspect`,
//! `singularities` and `map` for robots, `simulate` for scenarios), killed at a time limit. The
//! contract checked: no panic, no hang, no non-finite number in any output, and either a valid
//! result or a refusal with a message (exit code 2 for the binary).
//!
//! - CI: `fuzz_inputs_short`, [`CI_INPUTS`] inputs (about 15 s in release).
//! - Long run: `SROC_FUZZ_INPUTS=1000000 cargo test --release -p sroc-cli --test fuzz_inputs --
//!   --ignored --nocapture` (also `SROC_FUZZ_SEED`, `SROC_FUZZ_PROCESS_EVERY`); see
//!   `docs/reliability.md`.
//!
//! A failing input is written to `target/tmp/fuzz_inputs/failures/` with what went wrong.

use sroc::control::SrOsc;
use sroc::dynamics::{coriolis_torque, crba, gravity_torque};
use sroc::kinematics::{forward_kinematics, jacobian, Expressed, Point};
use sroc::singularity::{measures, region_state};
use sroc::{JVec, Model};
use sroc_sim::trajectory::{Segment, Trajectory};
use sroc_sim::{simulate_streamed, Record, RecordSink, Scenario, Simulation};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

/// Inputs of the CI run.
const CI_INPUTS: u64 = 5_000;
/// Every n-th input also goes through the binary.
const PROCESS_EVERY: u64 = 25;
/// Time limit of one input in-process (generous: a debug build is ~30× slower than release).
const LIBRARY_LIMIT: Duration = Duration::from_secs(60);
/// Time limit of one run of the binary.
const PROCESS_LIMIT: Duration = Duration::from_secs(120);
/// In-process scenario runs are cut to this simulated time (s).
const LIBRARY_SIM_TIME: f64 = 0.03;
/// A scenario runs in the binary only if it takes at most this many plant steps (the shipped
/// ones take 22 505); longer ones get `simulate --check`.
const PROCESS_SIM_STEPS: usize = 25_000;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    Robot,
    Urdf,
    Scenario,
}

struct Seed {
    kind: Kind,
    name: String,
    text: Vec<u8>,
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files(dir: &Path, ext: &str, recursive: bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() && recursive {
            files(&p, ext, true, out);
        } else if p.extension().is_some_and(|e| e == ext) {
            out.push(p);
        }
    }
}

fn seeds() -> Vec<Seed> {
    let root = repo();
    let mut out = Vec::new();
    for (dir, ext, recursive, kind) in
        [("robots", "toml", false, Kind::Robot), ("robots", "urdf", true, Kind::Urdf), ("scenarios", "toml", false, Kind::Scenario)]
    {
        let mut v = Vec::new();
        files(&root.join(dir), ext, recursive, &mut v);
        for p in v {
            let name = p.strip_prefix(&root).unwrap_or(&p).display().to_string();
            out.push(Seed { kind, name, text: std::fs::read(&p).unwrap() });
        }
    }
    assert!(out.iter().any(|s| s.kind == Kind::Scenario) && out.iter().any(|s| s.kind == Kind::Robot), "no seed files found");
    out
}

/// xorshift64* (deterministic, no dependency).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        // splitmix64 of the seed, never zero.
        let mut z = seed.wrapping_add(0x9E3779B97F4A7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        Rng((z ^ (z >> 31)) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

/// Numbers a mutation puts in place of a number: extremes, boundaries of the accepted ranges
/// and their neighbours, non-finite spellings, integer overflows.
const EXTREMES: [&str; 40] = [
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "5e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1e300",
    "1e9",
    "-1e9",
    "1e6",
    "1000",
    "1000.0001",
    "-1000.0001",
    "-1",
    "1e-12",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "0.1",
    "1e5",
    "1e-7",
    "1e-5",
    "3",
    "2",
    "1",
    "8",
    "9",
    "65536",
    "1e4",
    "1e7",
    "1e20",
    "12.566370614359172",
    "12.57",
    "0.0002",
    "1e3",
];

/// Byte ranges of the numbers in `t`.
fn numbers(t: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        let start = i;
        let prev_word = i > 0 && (t[i - 1].is_ascii_alphanumeric() || t[i - 1] == b'_');
        let mut j = i;
        if j < t.len() && (t[j] == b'-' || t[j] == b'+') {
            j += 1;
        }
        let digits_from = j;
        while j < t.len() && (t[j].is_ascii_digit() || t[j] == b'.') {
            j += 1;
        }
        if j > digits_from && !prev_word && t[digits_from..j].iter().any(|c| c.is_ascii_digit()) {
            if j < t.len() && (t[j] == b'e' || t[j] == b'E') {
                let mut k = j + 1;
                if k < t.len() && (t[k] == b'-' || t[k] == b'+') {
                    k += 1;
                }
                if k < t.len() && t[k].is_ascii_digit() {
                    while k < t.len() && t[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            out.push((start, j));
            i = j;
        } else {
            i = start + 1;
        }
    }
    out
}

/// Byte ranges of the tokens (runs of characters other than white space and punctuation).
fn tokens(t: &[u8]) -> Vec<(usize, usize)> {
    let sep = |c: u8| c.is_ascii_whitespace() || b"=,[]{}<>\"'/".contains(&c);
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if sep(t[i]) {
            i += 1;
            continue;
        }
        let s = i;
        while i < t.len() && !sep(t[i]) {
            i += 1;
        }
        out.push((s, i));
    }
    out
}

fn lines(t: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut s = 0;
    for (i, c) in t.iter().enumerate() {
        if *c == b'\n' {
            out.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < t.len() {
        out.push((s, t.len()));
    }
    out
}

fn replace(t: &[u8], (a, b): (usize, usize), with: &[u8]) -> Vec<u8> {
    [&t[..a], with, &t[b..]].concat()
}

fn swap(t: &[u8], x: (usize, usize), y: (usize, usize)) -> Vec<u8> {
    let (x, y) = if x.0 <= y.0 { (x, y) } else { (y, x) };
    if x.1 > y.0 {
        return t.to_vec();
    }
    [&t[..x.0], &t[y.0..y.1], &t[x.1..y.0], &t[x.0..x.1], &t[y.1..]].concat()
}

/// One mutation of `t`; `other` is another seed of the same kind (for splices). Returns the
/// mutated text and what was done.
fn mutate_once(rng: &mut Rng, t: &[u8], other: &[u8]) -> (Vec<u8>, String) {
    let op = rng.below(100);
    match op {
        // Number replacement (the most productive: every range check is on numbers).
        0..=39 => {
            let nums = numbers(t);
            if nums.is_empty() {
                return (t.to_vec(), "no number".into());
            }
            let r = nums[rng.below(nums.len())];
            let with = if rng.below(4) == 0 {
                // A neighbour of the number: scaled by a power of ten or negated.
                let old = std::str::from_utf8(&t[r.0..r.1]).ok().and_then(|s| s.parse::<f64>().ok()).unwrap_or(1.0);
                let k = rng.below(13) as i32 - 6;
                let v = if rng.below(5) == 0 { -old } else { old * 10f64.powi(k * 3) };
                format!("{v:e}")
            } else {
                EXTREMES[rng.below(EXTREMES.len())].to_string()
            };
            let what = format!("number {:?} -> {with}", String::from_utf8_lossy(&t[r.0..r.1]));
            (replace(t, r, with.as_bytes()), what)
        }
        // Byte flips.
        40..=54 => {
            if t.is_empty() {
                return (t.to_vec(), "empty".into());
            }
            let mut v = t.to_vec();
            let k = 1 + rng.below(4);
            for _ in 0..k {
                let i = rng.below(v.len());
                v[i] = if rng.below(2) == 0 { v[i] ^ (1 << rng.below(8)) } else { rng.below(256) as u8 };
            }
            (v, format!("{k} byte flip(s)"))
        }
        // Token swap or duplication.
        55..=69 => {
            let tok = tokens(t);
            if tok.len() < 2 {
                return (t.to_vec(), "no tokens".into());
            }
            let (x, y) = (tok[rng.below(tok.len())], tok[rng.below(tok.len())]);
            if rng.below(3) == 0 {
                let what = format!("token {:?} -> {:?}", String::from_utf8_lossy(&t[x.0..x.1]), String::from_utf8_lossy(&t[y.0..y.1]));
                (replace(t, x, &t[y.0..y.1]), what)
            } else {
                (swap(t, x, y), "token swap".into())
            }
        }
        // Line deletion, duplication, swap.
        70..=84 => {
            let ls = lines(t);
            if ls.is_empty() {
                return (t.to_vec(), "no lines".into());
            }
            let l = ls[rng.below(ls.len())];
            match rng.below(3) {
                0 => (replace(t, l, b""), "line deleted".into()),
                1 => {
                    let copy = t[l.0..l.1].to_vec();
                    (replace(t, (l.1, l.1), &copy), "line duplicated".into())
                }
                _ => (swap(t, l, ls[rng.below(ls.len())]), "lines swapped".into()),
            }
        }
        // Splice a line of another file of the same kind.
        85..=92 => {
            let ls = lines(other);
            let ts = lines(t);
            if ls.is_empty() || ts.is_empty() {
                return (t.to_vec(), "no lines".into());
            }
            let l = ls[rng.below(ls.len())];
            let at = ts[rng.below(ts.len())].0;
            (replace(t, (at, at), &other[l.0..l.1]), "line spliced".into())
        }
        // Truncation.
        _ => {
            let at = rng.below(t.len() + 1);
            (t[..at].to_vec(), format!("truncated at {at}"))
        }
    }
}

struct Input {
    kind: Kind,
    seed_name: String,
    text: Vec<u8>,
    mutations: Vec<String>,
}

fn input(seeds: &[Seed], base: u64, index: u64) -> Input {
    let mut rng = Rng::new(base.wrapping_mul(0x100000001B3) ^ index);
    let s = &seeds[rng.below(seeds.len())];
    let same: Vec<&Seed> = seeds.iter().filter(|o| o.kind == s.kind).collect();
    let other = same[rng.below(same.len())];
    let mut text = s.text.clone();
    let mut mutations = Vec::new();
    for _ in 0..1 + rng.below(3) {
        let (t, what) = mutate_once(&mut rng, &text, &other.text);
        text = t;
        mutations.push(what);
    }
    Input { kind: s.kind, seed_name: s.name.clone(), text, mutations }
}

/// What happened to one input.
#[derive(Debug, Clone, PartialEq)]
enum Outcome {
    /// A valid result, every number finite.
    Valid,
    /// Refused with a message (exit 2).
    Refused,
    /// A contract violation.
    Failure(Failure, String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Failure {
    Panic,
    Hang,
    NonFinite,
    /// Exit code other than 0 or 2, a refusal without a message, or a crash.
    BadExit,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The quantities `sroc inspect` prints, at `q` with `q̇ = 0.5` rad/s on every joint.
fn inspect_finite(m: &Model, q: &JVec) -> Result<(), String> {
    let n = m.dof();
    let qd = m.joint_vector("qd", &vec![0.5; n]).map_err(|e| e.to_string())?;
    let kin = forward_kinematics(m, q);
    let pt = Point::control_point(m);
    let (r, p) = kin.point_frame(m, &pt);
    let j = jacobian(m, &kin, &pt, Expressed::Base);
    let ms = measures(m, &kin);
    let st = region_state(m, &kin);
    let checks: [(&str, bool); 7] = [
        ("pose", all_finite(p.as_slice()) && all_finite(r.as_slice())),
        ("jacobian", all_finite(j.as_slice())),
        ("measures", all_finite(&[ms.s, ms.manipulability, ms.sigma_min]) && all_finite(ms.svd.sigma.as_slice())),
        ("mass matrix", all_finite(crba(m, q).as_slice())),
        ("gravity", all_finite(gravity_torque(m, q).as_slice())),
        ("coriolis", all_finite(coriolis_torque(m, q, &qd).as_slice())),
        ("region state", st.entries().iter().all(|e| e.value.is_finite() && all_finite(e.direction_base.as_slice()))),
    ];
    match checks.iter().find(|c| !c.1) {
        Some((what, _)) => Err(format!("{what} not finite at q = {:?}", &q.as_slice()[..n])),
        None => Ok(()),
    }
}

/// A sink checking every record (the simulator promises finite records).
struct FiniteRecords(Option<String>);

impl RecordSink for FiniteRecords {
    fn record(&mut self, r: &Record) -> std::io::Result<()> {
        if self.0.is_none() {
            if let Some(what) = r.non_finite() {
                self.0 = Some(format!("record at t = {}: {what}", r.t));
            }
        }
        Ok(())
    }
}

fn run_checked(sim: &mut Simulation) -> Result<(), String> {
    let mut sink = FiniteRecords(None);
    let summary = simulate_streamed(sim, &mut sink).map_err(|e| format!("simulate refused a validated simulation: {e}"))?;
    if let Some(e) = sink.0 {
        return Err(e);
    }
    if let Some(f) = summary.non_finite() {
        return Err(format!("summary {f} not finite"));
    }
    Ok(())
}

/// A loaded model: its quantities at its poses (or zero) and a short hold under sr-osc.
fn check_model(m: Model) -> Outcome {
    let mut qs: Vec<JVec> = m.poses().iter().take(3).filter_map(|p| m.pose(&p.name).ok()).collect();
    qs.push(JVec::zeros());
    for q in &qs {
        if let Err(e) = inspect_finite(&m, q) {
            return Outcome::Failure(Failure::NonFinite, e);
        }
    }
    let q0 = qs[0];
    let inside = m.joints().iter().enumerate().all(|(i, j)| q0[i] >= j.limits.lower && q0[i] <= j.limits.upper);
    if inside {
        let traj = Trajectory::new(&m, &q0, &[Segment::Hold { duration: 1.0 }]);
        let mut sim = Simulation::new(m, q0, Box::new(SrOsc::default()), traj);
        sim.duration = 0.01;
        // A model the simulator refuses (a joint moving no mass) is still a valid model.
        if sim.validate().is_ok() {
            if let Err(e) = run_checked(&mut sim) {
                return Outcome::Failure(Failure::NonFinite, e);
            }
        }
    }
    Outcome::Valid
}

fn refused(message: &str) -> Outcome {
    if message.trim().is_empty() {
        Outcome::Failure(Failure::BadExit, "refused without a message".into())
    } else {
        Outcome::Refused
    }
}

/// The in-process check of one input written at `path`.
fn library(kind: Kind, path: &Path) -> Outcome {
    match kind {
        Kind::Robot => match sroc_io::load_robot(path) {
            Ok(m) => check_model(m),
            Err(e) => refused(&e.to_string()),
        },
        Kind::Urdf => match sroc_io::load_urdf(path, &sroc_io::UrdfOptions::default()) {
            Ok(m) => check_model(m),
            Err(e) => refused(&e.to_string()),
        },
        Kind::Scenario => {
            let s = match Scenario::load(path) {
                Ok(s) => s,
                Err(e) => return refused(&e.to_string()),
            };
            let mut sim = match s.build(None) {
                Ok(sim) => sim,
                Err(e) => return refused(&e.to_string()),
            };
            sim.duration = sim.duration.min(LIBRARY_SIM_TIME);
            match run_checked(&mut sim) {
                Ok(()) => Outcome::Valid,
                Err(e) => Outcome::Failure(Failure::NonFinite, e),
            }
        }
    }
}

/// Runs the binary with a time limit; returns the exit code (None: killed by a signal) or a
/// hang, and stdout, stderr.
fn sroc(args: &[&str], dir: &Path) -> Result<(Option<i32>, String, String), Outcome> {
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    // `SROC_BIN` runs another copy of the binary (a long run keeps its own while cargo rebuilds).
    let bin = std::env::var("SROC_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_sroc").to_string());
    let mut child = Command::new(bin)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("run sroc");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > PROCESS_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(Outcome::Failure(Failure::Hang, format!("sroc {} killed after {PROCESS_LIMIT:?}", args.join(" "))));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    Ok((status.code(), read(&out), read(&err)))
}

/// Numbers in a JSON value that are `null` outside the keys allowed to be null.
fn null_keys(v: &serde_json::Value, path: &str, allowed: &[&str], out: &mut Vec<String>) {
    match v {
        serde_json::Value::Null if !allowed.iter().any(|a| path.ends_with(a)) => out.push(path.to_string()),
        serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| null_keys(x, &format!("{path}[{i}]"), allowed, out)),
        serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| null_keys(x, &format!("{path}.{k}"), allowed, out)),
        _ => {}
    }
}

/// A non-finite spelling in text output (`NaN`, `inf`, `-inf`, `infinity`) as a word.
fn non_finite_word(text: &str) -> Option<String> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+' || c == '_'))
        .map(|w| w.trim_start_matches(['-', '+']))
        .find(|w| matches!(w.to_ascii_lowercase().as_str(), "nan" | "inf" | "infinity"))
        .map(String::from)
}

/// Checks one run of the binary: exit 0 with finite outputs, or exit 2 with a message.
fn judge(args: &[&str], dir: &Path, json_nulls_allowed: &[&str], files: &[&str]) -> Outcome {
    let (code, out, err) = match sroc(args, dir) {
        Ok(x) => x,
        Err(o) => return o,
    };
    let what = format!("sroc {}", args.join(" "));
    match code {
        Some(0) => {}
        Some(2) if err.starts_with("error: ") && err.trim().len() > 7 => return Outcome::Refused,
        Some(2) => return Outcome::Failure(Failure::BadExit, format!("{what}: exit 2 without a message: {err}")),
        other => return Outcome::Failure(Failure::BadExit, format!("{what}: exit {other:?}: {err}")),
    }
    if args.contains(&"--json") {
        match serde_json::from_str::<serde_json::Value>(&out) {
            Ok(v) => {
                let mut nulls = Vec::new();
                null_keys(&v, "", json_nulls_allowed, &mut nulls);
                if !nulls.is_empty() {
                    return Outcome::Failure(Failure::NonFinite, format!("{what}: null (non-finite) at {nulls:?}"));
                }
            }
            Err(e) => return Outcome::Failure(Failure::BadExit, format!("{what}: stdout is not JSON ({e}): {out}")),
        }
    } else if let Some(w) = non_finite_word(out.split_once('\n').map_or("", |x| x.1)) {
        // (The first line names the robot and its control point, which may be spelt "inf".)
        return Outcome::Failure(Failure::NonFinite, format!("{what}: printed '{w}'"));
    }
    for f in files {
        let p = dir.join(f);
        if let Ok(text) = std::fs::read_to_string(&p) {
            if f.ends_with(".json") {
                let v: serde_json::Value = match serde_json::from_str(&text) {
                    Ok(v) => v,
                    Err(e) => return Outcome::Failure(Failure::BadExit, format!("{what}: {f} is not JSON: {e}")),
                };
                let mut nulls = Vec::new();
                null_keys(&v, "", json_nulls_allowed, &mut nulls);
                if !nulls.is_empty() {
                    return Outcome::Failure(Failure::NonFinite, format!("{what}: {f}: null at {nulls:?}"));
                }
            } else if let Some(w) = non_finite_word(&text) {
                return Outcome::Failure(Failure::NonFinite, format!("{what}: {f} contains '{w}'"));
            }
        }
    }
    Outcome::Valid
}

/// Nullable fields of `summary.json`.
const SUMMARY_NULLS: [&str; 7] = [
    "diagnosis",
    "exit_error_m",
    "exit_error_rad",
    "exit_peak_accel_m_s2",
    "exit_peak_angular_accel_rad_s2",
    "hold_drift_rad",
    "coulomb_estimate_nm",
];
/// Nullable fields of `simulate --check --json` (no CSV).
const CHECK_NULLS: [&str; 2] = ["timeseries_rows", "timeseries_bytes_estimate"];
/// Nullable fields of `sroc singularities --json` (an infinite condition number, entries not
/// type-tested).
const SINGULARITIES_NULLS: [&str; 4] = ["condition", "classified_type", "escape_rate", "turn_rate"];

/// The binary on one input written at `path` (in `dir`).
fn process(kind: Kind, path: &Path, dir: &Path) -> Outcome {
    let p = path.to_str().unwrap();
    match kind {
        Kind::Robot | Kind::Urdf => {
            // The joint count, from the library (a refused file gets q = 0).
            let model = match kind {
                Kind::Robot => sroc_io::load_robot(path).ok(),
                _ => sroc_io::load_urdf(path, &sroc_io::UrdfOptions::default()).ok(),
            };
            let n = model.as_ref().map_or(1, |m| m.dof());
            let q = vec!["0.1"; n].join(",");
            let qd = vec!["0.5"; n].join(",");
            let mut outcomes = vec![
                judge(&["inspect", "--robot", p, "--q", &q, "--qd", &qd, "--json"], dir, &[], &[]),
                judge(&["inspect", "--robot", p, "--q", &q], dir, &[], &[]),
                judge(&["singularities", "--robot", p, "--q", &q, "--json"], dir, &SINGULARITIES_NULLS, &[]),
            ];
            if n >= 2 {
                outcomes.push(judge(
                    &[
                        "map",
                        "--robot",
                        p,
                        "--x-joint",
                        "1",
                        "--y-joint",
                        "2",
                        "--grid",
                        "6x5",
                        "--out",
                        "m.png",
                        "--csv",
                        "m.csv",
                        "--json",
                    ],
                    dir,
                    &["csv"],
                    &["m.csv"],
                ));
            }
            worst(outcomes)
        }
        Kind::Scenario => {
            let small = Scenario::load(path)
                .ok()
                .and_then(|s| s.build(None).ok())
                .and_then(|sim| sim.validate().ok())
                .is_some_and(|t| t.plant_steps() <= PROCESS_SIM_STEPS);
            if small {
                let _ = std::fs::remove_dir_all(dir.join("out"));
                judge(&["simulate", p, "--out", "out", "--json"], dir, &SUMMARY_NULLS, &["out/summary.json", "out/timeseries.csv"])
            } else {
                judge(&["simulate", p, "--check", "--json"], dir, &CHECK_NULLS, &[])
            }
        }
    }
}

fn worst(v: Vec<Outcome>) -> Outcome {
    v.iter()
        .find(|o| matches!(o, Outcome::Failure(..)))
        .or_else(|| v.iter().find(|o| **o == Outcome::Refused))
        .cloned()
        .unwrap_or(Outcome::Valid)
}

#[derive(Default, Debug)]
struct Counts {
    inputs: u64,
    process_runs: u64,
    valid: u64,
    refused: u64,
    panics: u64,
    hangs: u64,
    non_finite: u64,
    bad_exits: u64,
}

impl Counts {
    fn add(&mut self, o: &Outcome) {
        match o {
            Outcome::Valid => self.valid += 1,
            Outcome::Refused => self.refused += 1,
            Outcome::Failure(Failure::Panic, _) => self.panics += 1,
            Outcome::Failure(Failure::Hang, _) => self.hangs += 1,
            Outcome::Failure(Failure::NonFinite, _) => self.non_finite += 1,
            Outcome::Failure(Failure::BadExit, _) => self.bad_exits += 1,
        }
    }
    fn failures(&self) -> u64 {
        self.panics + self.hangs + self.non_finite + self.bad_exits
    }
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(default)
}

/// Lays out a work directory like the repository (`robots/` copied, so that relative paths in
/// the mutated files resolve) and returns it.
fn workdir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz_inputs").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["robots", "scenarios", "run"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let mut robots = Vec::new();
    for ext in ["toml", "urdf"] {
        files(&repo().join("robots"), ext, true, &mut robots);
    }
    for p in robots {
        let rel = p.strip_prefix(repo().join("robots")).unwrap();
        let to = dir.join("robots").join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(&p, &to).unwrap();
    }
    dir
}

fn fuzz(name: &str, inputs: u64, base: u64, process_every: u64) -> Counts {
    let seeds = Arc::new(seeds());
    let dir = workdir(name);
    let failures = dir.join("failures");
    std::fs::create_dir_all(&failures).unwrap();
    // The worker runs the inputs; this thread watches its progress (an input that takes longer
    // than the limit is a hang: reported, and the test fails without waiting for it).
    let current = Arc::new(AtomicU64::new(u64::MAX));
    let (tx, rx) = mpsc::channel::<(u64, Outcome, Option<Outcome>)>();
    let worker = {
        let (seeds, current, dir) = (seeds.clone(), current.clone(), dir.clone());
        // Panics are inputs' outcomes in the worker, caught and counted: keep them quiet there.
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !std::thread::current().name().is_some_and(|n| n.starts_with("fuzz-worker")) {
                default(info);
            }
        }));
        std::thread::Builder::new()
            .name(format!("fuzz-worker-{name}"))
            .spawn(move || {
                for i in 0..inputs {
                    current.store(i, Ordering::SeqCst);
                    let inp = input(&seeds, base, i);
                    let ext = if inp.kind == Kind::Urdf { "urdf" } else { "toml" };
                    let sub = if inp.kind == Kind::Scenario { "scenarios" } else { "robots" };
                    let path = dir.join(sub).join(format!("fuzz.{ext}"));
                    std::fs::write(&path, &inp.text).unwrap();
                    let lib = catch_unwind(AssertUnwindSafe(|| library(inp.kind, &path)))
                        .unwrap_or_else(|p| Outcome::Failure(Failure::Panic, panic_text(p.as_ref())));
                    let proc = (process_every > 0 && i % process_every == 0).then(|| {
                        catch_unwind(AssertUnwindSafe(|| process(inp.kind, &path, &dir.join("run"))))
                            .unwrap_or_else(|p| Outcome::Failure(Failure::BadExit, format!("fuzz harness: {}", panic_text(p.as_ref()))))
                    });
                    if tx.send((i, lib, proc)).is_err() {
                        return;
                    }
                }
                current.store(u64::MAX - 1, Ordering::SeqCst);
            })
            .unwrap()
    };
    let mut counts = Counts::default();
    let mut shown = 0;
    let start = Instant::now();
    let mut last_progress = (u64::MAX, Instant::now());
    loop {
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok((i, lib, proc)) => {
                counts.inputs += 1;
                counts.add(&lib);
                let mut bad = vec![lib];
                if let Some(p) = proc {
                    counts.process_runs += 1;
                    counts.add(&p);
                    bad.push(p);
                }
                for o in bad {
                    if let Outcome::Failure(kind, what) = o {
                        let inp = input(&seeds, base, i);
                        let ext = if inp.kind == Kind::Urdf { "urdf" } else { "toml" };
                        std::fs::write(failures.join(format!("input-{i}.{ext}")), &inp.text).unwrap();
                        let report = format!("input {i} (seed {base}) from {} by {:?}: {kind:?}: {what}\n", inp.seed_name, inp.mutations);
                        std::fs::write(failures.join(format!("input-{i}.txt")), &report).unwrap();
                        if shown < 20 {
                            eprint!("FUZZ FAILURE {report}");
                            shown += 1;
                        }
                    }
                }
                if counts.inputs == inputs {
                    break;
                }
                if counts.inputs % 20_000 == 0 {
                    println!("  {} inputs, {:.0} s, {} failures", counts.inputs, start.elapsed().as_secs_f64(), counts.failures());
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let i = current.load(Ordering::SeqCst);
                if i != last_progress.0 {
                    last_progress = (i, Instant::now());
                } else if i < inputs && last_progress.1.elapsed() > LIBRARY_LIMIT.max(PROCESS_LIMIT) + Duration::from_secs(5) {
                    let inp = input(&seeds, base, i);
                    let report = format!(
                        "input {i} (seed {base}) from {} by {:?}: Hang (> {LIBRARY_LIMIT:?} in-process)\n",
                        inp.seed_name, inp.mutations
                    );
                    std::fs::write(failures.join(format!("input-{i}.txt")), &report).unwrap();
                    eprint!("FUZZ FAILURE {report}");
                    counts.hangs += 1;
                    counts.inputs += 1;
                    break;
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    if counts.hangs == 0 {
        if let Err(p) = worker.join() {
            eprintln!("FUZZ FAILURE: the fuzz worker died: {}", panic_text(p.as_ref()));
            counts.bad_exits += 1;
        }
        if counts.inputs < inputs {
            eprintln!("FUZZ FAILURE: only {} of {inputs} inputs were run", counts.inputs);
            counts.bad_exits += 1;
        }
    }
    println!(
        "fuzz {name}: {} inputs (seed {base}) in {:.1} s: {} valid, {} refused with a message; {} runs of the binary; \
         panics {}, hangs {}, non-finite outputs {}, bad exits {}",
        counts.inputs,
        start.elapsed().as_secs_f64(),
        counts.valid,
        counts.refused,
        counts.process_runs,
        counts.panics,
        counts.hangs,
        counts.non_finite,
        counts.bad_exits
    );
    counts
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned()).unwrap_or_else(|| "panic".into())
}

#[test]
fn mutators_are_deterministic_and_find_numbers() {
    assert_eq!(numbers(b"a = 1.5e-3, b2 = -4 x7 [0, .5]"), vec![(4, 10), (17, 19), (24, 25), (27, 29)]);
    let seeds = seeds();
    let a = input(&seeds, 7, 123);
    let b = input(&seeds, 7, 123);
    assert_eq!((a.text, a.mutations), (b.text, b.mutations));
    assert_eq!(non_finite_word("x NaN y"), Some("NaN".into()));
    assert_eq!(non_finite_word("max -inf"), Some("inf".into()));
    assert_eq!(non_finite_word("information, infinite 1e-3"), None);
}

/// The CI budget ([`CI_INPUTS`] in release, a tenth in debug, or `SROC_FUZZ_CI_INPUTS`).
#[test]
fn fuzz_inputs_short() {
    // A debug build is some 30 times slower: a tenth of the budget there.
    let n = env_u64("SROC_FUZZ_CI_INPUTS", if cfg!(debug_assertions) { CI_INPUTS / 10 } else { CI_INPUTS });
    let c = fuzz("short", n, env_u64("SROC_FUZZ_SEED", 1), env_u64("SROC_FUZZ_PROCESS_EVERY", PROCESS_EVERY));
    assert_eq!(c.failures(), 0, "{c:?}: see target/tmp/fuzz_inputs/short/failures/");
    assert!(c.valid > 0 && c.refused > 0, "the mutations should give both valid and refused inputs: {c:?}");
}

/// The long run: `SROC_FUZZ_INPUTS` inputs (default 10⁶).
#[test]
#[ignore = "long: SROC_FUZZ_INPUTS=1000000 cargo test --release -p sroc-cli --test fuzz_inputs -- --ignored --nocapture"]
fn fuzz_inputs_long() {
    let n = env_u64("SROC_FUZZ_INPUTS", 1_000_000);
    let c = fuzz("long", n, env_u64("SROC_FUZZ_SEED", 2), env_u64("SROC_FUZZ_PROCESS_EVERY", 200));
    assert_eq!(c.failures(), 0, "{c:?}: see target/tmp/fuzz_inputs/long/failures/");
}
