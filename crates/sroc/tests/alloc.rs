//! Proves that the kinematics and dynamics kernels, the singularity identification functions and
//! every controller tick never touch the heap.
//!
//! A counting `#[global_allocator]` wraps the system allocator. Counting is per thread (a
//! thread-local flag and count) and enabled only around the calls under test, so neither the
//! test harness nor other test threads can interfere; models and inputs are built beforehand.
// A `GlobalAlloc` implementation is unsafe by definition; it only forwards to `System`.
#![allow(unsafe_code)]

use sroc::control::{by_name, from_spec, names, ControllerSpec, JointState, TaskReference};
use sroc::dynamics::{
    aba, coriolis_torque, crba, forward_dynamics, gravity_torque, kinetic_energy, nonlinear_effects, potential_energy, rnea,
    ForwardDynamics,
};
use sroc::kinematics::{bias_acceleration, forward_kinematics, jacobian, Expressed, Point};
use sroc::model::{robots, Model};
use sroc::singularity::{classify, measures, region_state};
use sroc::spatial::Vec6;
use sroc::JVec;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

struct Counting;

thread_local! {
    // Both per thread, so that tests running in parallel cannot see each other's allocations.
    // `const` initialisation and no destructor: accessing them never allocates.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the allocator may be called while thread-locals are being torn down.
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of heap allocations `f` makes on this thread.
fn allocations<R>(f: impl FnOnce() -> R) -> usize {
    let before = ALLOCS.with(|n| n.get());
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    black_box(r);
    ALLOCS.with(|n| n.get()) - before
}

fn assert_no_alloc<R>(model: &Model, what: &str, f: impl FnOnce() -> R) {
    let n = allocations(f);
    assert_eq!(n, 0, "{} on {}: {n} heap allocation(s), expected none", what, model.name());
}

#[test]
fn counter_detects_allocations() {
    // Sanity check of the instrument itself: an allocation in the counted region is seen.
    assert!(allocations(|| vec![1.0f64; 16]) >= 1);
    assert_eq!(allocations(JVec::zeros), 0);
}

#[test]
fn kernels_do_not_allocate() {
    for m in [robots::puma560(), robots::planar2()] {
        let n = m.dof();
        let fill = |f: &dyn Fn(usize) -> f64| {
            let v: Vec<f64> = (0..n).map(f).collect();
            m.joint_vector("v", &v).unwrap()
        };
        let q = fill(&|i| 0.3 - 0.4 * i as f64);
        let qd = fill(&|i| -0.5 + 0.2 * i as f64);
        let qdd = fill(&|i| 1.0 - 0.3 * i as f64);
        let tau = rnea(&m, &q, &qd, &qdd);
        let pt = Point::control_point(&m);
        let kin = forward_kinematics(&m, &q);
        let (rot, _) = kin.point_frame(&m, &pt);
        let m = &m;

        assert_no_alloc(m, "forward_kinematics", || forward_kinematics(m, black_box(&q)));
        for e in [Expressed::Base, Expressed::Local, Expressed::Rotated(rot)] {
            assert_no_alloc(m, "jacobian", || jacobian(m, black_box(&kin), &pt, e));
        }
        assert_no_alloc(m, "bias_acceleration", || bias_acceleration(m, black_box(&kin), &qd, &pt));
        assert_no_alloc(m, "rnea", || rnea(m, black_box(&q), &qd, &qdd));
        assert_no_alloc(m, "crba", || crba(m, black_box(&q)));
        assert_no_alloc(m, "gravity_torque", || gravity_torque(m, black_box(&q)));
        assert_no_alloc(m, "coriolis_torque", || coriolis_torque(m, black_box(&q), &qd));
        assert_no_alloc(m, "nonlinear_effects", || nonlinear_effects(m, black_box(&q), &qd));
        assert_no_alloc(m, "forward_dynamics", || forward_dynamics(m, black_box(&q), &qd, &tau).unwrap());
        assert_no_alloc(m, "aba", || aba(m, black_box(&q), &qd, &tau).unwrap());
        assert_no_alloc(m, "ForwardDynamics", || ForwardDynamics::new(m).eval(black_box(&q), &qd, &tau).unwrap());
        assert_no_alloc(m, "kinetic_energy", || kinetic_energy(m, black_box(&q), &qd));
        assert_no_alloc(m, "potential_energy", || potential_energy(m, black_box(&q)));
    }
}

#[test]
fn control_ticks_and_identification_do_not_allocate() {
    let p = robots::puma560();
    let a = robots::planar2();
    let cases = [
        (&p, vec![0.3, -0.5, 0.4, 0.7, 1.1, -0.4]),    // outside every region
        (&p, vec![0.3, -0.5, 0.4, 0.7, 0.03, -0.4]),   // inside wrist lock
        (&p, vec![0.0; 6]),                            // exactly in wrist lock
        (&p, vec![0.4, -0.6, 1.6177, 0.5, 0.0, -0.3]), // elbow and wrist
        (&a, vec![0.3, 1.2]),
        (&a, vec![0.3, 0.0]), // exactly stretched
    ];
    for (m, q) in &cases {
        let st = JointState { q: m.joint_vector("q", q).unwrap(), qd: m.joint_vector("qd", &vec![0.1; m.dof()]).unwrap() };
        let mut r = TaskReference::hold(m, &st.q);
        r.twist = Vec6::new(0.01, 0.02, 0.0, 0.1, 0.0, 0.0);
        let kin = forward_kinematics(m, &st.q);
        assert_eq!(allocations(|| measures(m, &kin)), 0, "measures");
        assert_eq!(allocations(|| region_state(m, &kin)), 0, "region_state");
        let d = &m.singularities()[0];
        assert_eq!(allocations(|| classify(m, &st.q, d, 1e-9)), 0, "classify");
        for name in names() {
            let plain = by_name(name).unwrap();
            let observed =
                from_spec(&ControllerSpec { name: name.into(), observer: Some("momentum".into()), ..Default::default() }).unwrap();
            let predicted = from_spec(&ControllerSpec {
                name: name.into(),
                observer: Some("momentum".into()),
                zoh: Some("predict".into()),
                ..Default::default()
            })
            .unwrap();
            let friction = from_spec(&ControllerSpec {
                name: name.into(),
                observer: Some("momentum".into()),
                friction: Some("coulomb".into()),
                zoh: Some("predict".into()),
                ..Default::default()
            })
            .unwrap();
            for mut c in [plain, observed, predicted, friction] {
                // Two ticks: the first may set controller state; neither may allocate.
                assert_eq!(allocations(|| c.tick(m, &st, &r)), 0, "{name} at {q:?}");
                assert_eq!(allocations(|| c.tick(m, &st, &r)), 0, "{name} at {q:?}");
            }
        }
    }
}
