//! Nothing is allocated in fmi2DoStep once initialized: a counting global
//! allocator around `Instance::do_step` (the safe method behind the entry
//! point), with outputs read after each step as an importer would, the
//! inputs ramping (input derivatives), and the output derivatives and the
//! directional derivatives of every output by every input taken.

use gyroflex_fmu::instance::{Instance, Logger};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

// Counted per thread: the test harness's own thread allocates while the
// test runs (which made a shared counter report a few allocations in about
// one run in three).
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the allocator also runs while thread-locals are torn down.
    let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
}

fn allocations() -> usize {
    ALLOCS.with(|n| n.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn do_step_get_real_and_derivatives_allocate_nothing_after_initialization() {
    let paths = gyroflex::examples::example_model_files();
    for path in paths {
        let model = gyroflex::model::Model::from_file(&path).unwrap();
        let logger = Logger {
            logger: None,
            env: std::ptr::null_mut(),
        };
        let mut inst = Instance::from_model("a", "{guid}".into(), model, logger, false);
        inst.setup_experiment(0.0, None, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let vrs: Vec<u32> = inst.table.outputs().map(|(i, _)| i as u32).collect();
        let inputs: Vec<u32> = inst.table.inputs().map(|(i, _)| i as u32).collect();
        let mut out = vec![0.0; vrs.len()];
        let vals = vec![0.001; inputs.len()];
        let dv = vec![1.0; inputs.len()];
        let orders = vec![1; inputs.len()];
        let out_orders = vec![1; vrs.len()];
        // Ramps on every input but a prescribed gimbal rate (refused).
        let ramped: Vec<u32> = inputs
            .iter()
            .copied()
            .filter(|&vr| inst.set_input_derivatives(&[vr], &[1], &[1e-3]).is_ok())
            .collect();
        let slopes = vec![1e-3; ramped.len()];
        let h = 0.01;
        // One step first: lazily sized buffers of the integrator settle.
        inst.do_step(0.0, h).unwrap();
        let before = allocations();
        assert!(before > 0, "the counting allocator is in use");
        for k in 1..20 {
            inst.set_real(&inputs, &vals).unwrap();
            inst.do_step(k as f64 * h, h).unwrap();
            inst.get_real(&vrs, &mut out).unwrap();
            inst.directional_derivative(&vrs, &inputs, &dv, &mut out)
                .unwrap();
            inst.set_input_derivatives(&ramped, &orders[..ramped.len()], &slopes)
                .unwrap();
            inst.output_derivatives(&vrs, &out_orders, &mut out)
                .unwrap();
        }
        let n = allocations() - before;
        assert_eq!(
            n,
            0,
            "{}: {n} allocations in 19 steps (with input ramps, output and directional derivatives)",
            path.display()
        );
    }
}
