//! The streamed loop: the same summary whatever the sink, bounded collectors, the refused run
//! sizes, and the joint-limit metrics of issue 10.

use sroc::control::SrOsc;
use sroc::model::robots;
use sroc::spatial::Vec3;
use sroc_sim::trajectory::{MoveFrame, Segment, Trajectory};
use sroc_sim::{simulate, simulate_streamed, Decimated, Record, RecordSink, Scenario, Simulation};
use std::path::Path;

fn planar_sim(duration: f64) -> Simulation {
    let arm = robots::planar2();
    let q0 = arm.pose("bent").unwrap();
    let path = [
        Segment::Cartesian { duration: 0.5, translation: Vec3::new(0.05, 0.0, 0.0), axis: Vec3::z(), angle: 0.0, frame: MoveFrame::Base },
        Segment::Hold { duration: 1.0 },
    ];
    let trajectory = Trajectory::new(&arm, &q0, &path);
    let mut sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
    sim.duration = duration;
    sim
}

#[test]
fn the_summary_does_not_depend_on_the_sink() {
    let (records, collected) = simulate(&mut planar_sim(1.5)).unwrap();
    let mut thin = Decimated::new(100);
    let streamed = simulate_streamed(&mut planar_sim(1.5), &mut thin).unwrap();
    assert_eq!(collected, streamed);
    assert_eq!(simulate_streamed(&mut planar_sim(1.5), &mut ()).unwrap(), collected);
    // The decimated series: bounded, evenly spaced, from the first tick to the last.
    assert_eq!(thin.seen(), records.len());
    let stride = thin.stride();
    let kept = thin.into_records();
    assert!(kept.len() <= 101, "{}", kept.len());
    assert_eq!(kept[0], records[0]);
    assert_eq!(kept.last(), records.last());
    assert!(kept.windows(2).take(kept.len() - 2).all(|w| ((w[1].t - w[0].t) / 1e-3 - stride as f64).abs() < 1e-6));
}

#[test]
fn run_sizes_beyond_the_bounds_are_refused_naming_the_keys() {
    let msg = |sim: Simulation| sim.validate().unwrap_err().to_string();
    let mut s = planar_sim(1e5);
    assert!(msg(planar_sim(1e5)).starts_with("duration: "));
    for needle in ["rates.control_dt", "rates.plant_dt", "20000000 ticks", "100000000 plant steps"] {
        assert!(msg(planar_sim(1e5)).contains(needle), "{needle}: {}", msg(planar_sim(1e5)));
    }
    s.duration = 1.0;
    s.control_dt = 1e-7;
    s.plant_dt = 1e-7;
    assert_eq!(msg(s), "rates.control_dt: a period in [1e-5, 0.1] s, got 1e-7");
    let mut s = planar_sim(1.0);
    s.control_dt = 0.1;
    s.plant_dt = 1e-12;
    assert!(msg(s).starts_with("rates.plant_dt: at most 1000 plant steps per control tick"));
    // simulate() keeps the records: it refuses long runs and says what to use instead.
    let e = simulate(&mut planar_sim(300.0)).unwrap_err().to_string();
    assert!(e.contains("200000") && e.contains("simulate_streamed"), "{e}");
}

fn planar3() -> sroc::Model {
    sroc_io::load_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3.toml")).unwrap()
}

#[test]
fn joint_limit_metrics() {
    // A joint move of the elbow (limits ±2.8 rad, 3 rad/s) to 3.0 rad: past its upper limit by
    // 0.2 rad, fast enough to use most of its velocity limit.
    let arm = planar3();
    let q0 = arm.pose("bent").unwrap();
    let target = arm.joint_vector("q", &[0.3, 3.0, -0.8]).unwrap();
    let path = [Segment::Joint { duration: 1.0, q: target }, Segment::Hold { duration: 1.0 }];
    let trajectory = Trajectory::new(&arm, &q0, &path);
    // Plain osc: it does not keep the joints within their limits (sr-osc does).
    let mut sim = Simulation::new(arm, q0, Box::new(sroc::control::Osc::default()), trajectory);
    let (records, s) = simulate(&mut sim).unwrap();
    let outside = records.iter().filter(|r| r.q[1] > 2.8).count();
    assert!(outside > 100 && s.joint_limit_violations == outside, "{outside} {}", s.joint_limit_violations);
    assert!((s.max_limit_excess_rad - 0.2).abs() < 0.01, "{}", s.max_limit_excess_rad);
    let ratio = records.iter().map(|r| r.qd[1].abs() / 3.0).fold(0.0, f64::max);
    assert!(s.max_speed_ratio >= ratio && s.max_speed_ratio > 0.5, "{} {ratio}", s.max_speed_ratio);
    // Within the limits: none.
    let (_, s) = simulate(&mut planar_sim(1.5)).unwrap();
    assert_eq!((s.joint_limit_violations, s.max_limit_excess_rad, s.max_speed_ratio), (0, 0.0, 0.0));
    // planar2: no limits
}

#[test]
fn starting_outside_the_limits_is_refused_naming_the_joint() {
    let arm = planar3();
    let q0 = arm.joint_vector("q", &[0.3, 2.9, -0.8]).unwrap();
    let trajectory = Trajectory::new(&arm, &q0, &[Segment::Hold { duration: 1.0 }]);
    let sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
    let e = sim.validate().unwrap_err().to_string();
    assert_eq!(e, "initial: joint 2 ('elbow') starts at 2.9 rad, outside its position limits [-2.8, 2.8] rad");
    // From a scenario file: the key is the one that gave the configuration.
    let text = "name = \"x\"\nrobot = \"planar3.toml\"\n[initial]\nq = [0.3, 2.9, -0.8]\n[controller]\nname = \"sr-osc\"\n\
                [[segments]]\ntype = \"hold\"\nduration = 1.0\n";
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("streaming");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3.toml"), dir.join("planar3.toml")).unwrap();
    std::fs::write(dir.join("x.toml"), text).unwrap();
    let e = Scenario::load(&dir.join("x.toml")).unwrap().build(None).err().unwrap().to_string();
    assert!(e.ends_with("x.toml: initial.q: joint 2 ('elbow') starts at 2.9 rad, outside its position limits [-2.8, 2.8] rad"), "{e}");
}

#[test]
fn scenario_magnitudes_are_bounded() {
    let base = include_str!("../../../scenarios/wrist-escape.toml");
    let err = |from: &str, to: &str| {
        assert!(base.contains(from), "{from}");
        Scenario::parse(&base.replacen(from, to, 1), "w.toml").unwrap().build(None).err().expect(to).to_string()
    };
    let e = err("translate = [-0.15, 0.0, 0.0]", "translate = [1e300, 0.0, 0.0]");
    assert_eq!(e, "w.toml: segments[0].translate: components in m within ±1e3, got 1e300");
    let e = err("angle_deg = 15.0", "angle_deg = 1e9");
    assert!(e.contains("segments[0].angle_deg: an angle within ±3600 degrees"), "{e}");
    let e = err("duration = 3.0", "duration = 1e300");
    assert!(e.contains("segments[0].duration: expected a duration in (0, 1e7] s, got 1e300"), "{e}");
    let e = err("[controller]", "[plant]\nmass_scale = 1e9\n\n[controller]");
    assert!(e.contains("plant.mass_scale: a factor in [1e-3, 1e3], got 1e9"), "{e}");
    let e = err("[controller]", "[plant]\nnoise_qd = 1e200\n\n[controller]");
    assert!(e.contains("plant.noise_qd"), "{e}");
    let e = err("pose = \"qz\"", "q = [0, 0, 5e3, 0, 0, 0]");
    assert!(e.contains("initial.q[2]: joint 3: a joint position within ±1e3"), "{e}");
    // A huge but finite axis is only a direction.
    let ok = base.replacen("axis = [1.0, 0.0, 0.0]", "axis = [1e300, 1e300, 0.0]", 1);
    let mut sim = Scenario::parse(&ok, "w.toml").unwrap().build(None).unwrap();
    sim.duration = 0.01;
    struct Finite;
    impl RecordSink for Finite {
        fn record(&mut self, r: &Record) -> std::io::Result<()> {
            assert!(r.non_finite().is_none());
            Ok(())
        }
    }
    assert!(simulate_streamed(&mut sim, &mut Finite).unwrap().non_finite().is_none());
}

#[test]
fn a_massless_plant_is_refused_naming_the_joint() {
    use sroc::model::{Dh, DhConvention, JointSpec, ModelBuilder};
    let arm = ModelBuilder::new("kinematic")
        .joint(JointSpec::revolute(DhConvention::Standard, Dh { a: 0.5, ..Dh::default() }).named("shoulder"))
        .build()
        .unwrap();
    let q0 = arm.joint_vector("q", &[0.1]).unwrap();
    let trajectory = Trajectory::new(&arm, &q0, &[Segment::Hold { duration: 1.0 }]);
    let sim = Simulation::new(arm, q0, Box::new(SrOsc::default()), trajectory);
    let e = sim.validate().unwrap_err().to_string();
    assert!(e.starts_with("robot: joint 1 ('shoulder') moves no mass, inertia or rotor"), "{e}");
}
