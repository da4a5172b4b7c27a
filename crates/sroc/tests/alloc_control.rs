//! Zero heap allocations per control tick, for every controller, outside, inside and exactly at
//! singular regions, and for the singularity identification functions (counting allocator,
//! counting only on this thread while the calls under test run).

use sroc::control::{by_name, JointState, TaskReference, NAMES};
use sroc::kinematics::forward_kinematics;
use sroc::model::robots;
use sroc::singularity::{classify, measures, region_state};
use sroc::spatial::Vec6;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

struct Counting;
thread_local! {
    // Both per thread, so other test threads' allocations are never counted.
    static ON: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
fn note() {
    if ON.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
    }
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        System.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        System.realloc(p, l, n)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> usize {
    let before = ALLOCS.with(|n| n.get());
    ON.with(|c| c.set(true));
    black_box(f());
    ON.with(|c| c.set(false));
    ALLOCS.with(|n| n.get()) - before
}

#[test]
fn the_counter_sees_allocations() {
    assert!(count(|| vec![1u8; 10]) >= 1);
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
        assert_eq!(count(|| measures(m, &kin)), 0, "measures");
        assert_eq!(count(|| region_state(m, &kin)), 0, "region_state");
        let d = &m.singularities()[0];
        assert_eq!(count(|| classify(m, &st.q, d, 1e-9)), 0, "classify");
        for name in NAMES {
            let mut c = by_name(name).unwrap();
            // Two ticks: the first may set controller state; neither may allocate.
            assert_eq!(count(|| c.tick(m, &st, &r)), 0, "{name} at {q:?}");
            assert_eq!(count(|| c.tick(m, &st, &r)), 0, "{name} at {q:?}");
        }
    }
}
