//! Nothing is allocated in a derivative evaluation, an integrator step, an
//! input update or an output evaluation once a simulation is set up: a
//! counting global allocator, active on this thread only, proves it.

mod common;
use common::*;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::derivative;
use gyroflex::variables::VariableTable;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            COUNT.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            COUNT.with(|n| n.set(n.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn allocations<F: FnMut()>(mut f: F) -> u64 {
    COUNT.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(|n| n.get())
}

#[test]
fn stepping_path_does_not_allocate() {
    use gyroflex::model::schema::DriveMode;
    for path in example_models() {
        for drive in [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed] {
            let mut s = spec(&path);
            for d in &mut s.vscmgs {
                d.drive = drive;
            }
            for solver in [with_rk4(s.clone(), 1e-3), with_dopri(s.clone(), 1e-9, 1e-9)] {
                let m = build(&solver);
                let mut engines = vec![Engine::global(&m)];
                engines.extend(Engine::recursive(&m).ok());
                for engine in engines {
                    let outputs: Vec<_> = VariableTable::new(&m)
                        .outputs()
                        .map(|(_, v)| v.var)
                        .collect();
                    let mut sim = Simulation::with_engine(m.clone(), engine);
                    let mut sum = 0.0;
                    // Warm-up outside the count (first step, as the FMU does at
                    // initialisation).
                    sim.advance_to(0.01).unwrap();
                    let mut dx = vec![0.0; sim.state().x.len()];
                    let x = sim.state().x.clone();
                    let n = allocations(|| {
                        sim.derivative(&x, &mut dx).unwrap();
                    });
                    assert_eq!(n, 0, "{}: derivative allocated", path.display());
                    let snap = sim.snapshot();
                    let n = allocations(|| {
                        for k in 2..20 {
                            let inputs = sim.inputs_mut();
                            if let Some(g) = inputs.gamma_dot_cmd.first_mut() {
                                *g = 0.01 * k as f64;
                            }
                            if let Some(u) = inputs.u_g_cmd.first_mut() {
                                *u = 0.001 * k as f64;
                            }
                            // Hinge rate and coordinate commands (servo and
                            // prescribed-input drives: a jump is an impulse).
                            for u in inputs.u_cmd.iter_mut() {
                                *u += 0.001;
                            }
                            sim.inputs_changed().unwrap();
                            sim.advance_to(0.01 * k as f64).unwrap();
                            let out = sim.evaluate().unwrap();
                            sum += outputs.iter().map(|&v| out.read(v)).sum::<f64>();
                        }
                        sim.restore(&snap);
                    });
                    assert_eq!(
                        n,
                        0,
                        "{} ({drive:?}, {}): stepping allocated {n} times",
                        path.display(),
                        sim.formulation_in_use()
                    );
                    assert!(sum.is_finite());
                }
            }
        }
    }
}

/// The recursive formulation's derivative allocates nothing after
/// `recursive::Workspace::new`, for rigid and flexible models (particles,
/// modal condensation, hinges and VSCMGs on flexible nodes) in every drive
/// mode, at a state with non-zero modal coordinates and rates.
#[test]
fn recursive_derivative_does_not_allocate() {
    use gyroflex::model::schema::DriveMode;
    use gyroflex::recursive;
    use gyroflex::system::{Inputs, State, StateLayout};
    for name in ["tree8_all_hinges", "tree8_flexible", "space_robot"] {
        for drive in [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed] {
            let mut s = spec_named(name);
            for d in &mut s.vscmgs {
                d.drive = drive;
            }
            let m = build(&s);
            let mut ws = recursive::Workspace::new(&m);
            let inputs = Inputs::new(&m);
            let l = StateLayout::of(&m);
            let mut x = State::initial(&m).x;
            for (k, v) in x[l.nq - 1..l.nq + l.nu].iter_mut().enumerate() {
                *v += 0.01 * (k as f64 + 1.0);
            }
            let mut dx: Vec<f64> = vec![0.0; x.len()];
            let n = allocations(|| {
                derivative(&mut ws, &m, &inputs, &x, &mut dx).unwrap();
            });
            assert_eq!(n, 0, "{name} ({drive:?}): recursive derivative allocated");
            // The counter sees this thread's allocations (the test can fail).
            assert!(allocations(|| drop(recursive::Workspace::new(&m))) > 0);
            assert!(dx.iter().all(|v| v.is_finite()));
        }
    }
}

/// Point loads on rigid points and flexible nodes, in both frames, with
/// every load non-zero: neither formulation's derivative allocates.
#[test]
fn point_loads_do_not_allocate() {
    use gyroflex::dynamics;
    use gyroflex::model::schema::{LoadFrame, LoadSpec};
    use gyroflex::recursive;
    use gyroflex::system::{Formulation, Inputs, State};
    let mut s = spec_named("tree8_flexible");
    let load = |name: &str, node: Option<&str>, frame| LoadSpec {
        name: name.into(),
        node: node.map(Into::into),
        position: node.is_none().then_some([0.1, 0.2, 0.3]),
        frame,
    };
    s.bodies[0].loads = vec![load("p", None, LoadFrame::Inertial)];
    s.bodies[1].loads = vec![
        load("tip", Some("tip"), LoadFrame::Body),
        load("n1", Some("n1"), LoadFrame::Inertial),
    ];
    let m = build(&s);
    let mut inputs = Inputs::new(&m);
    for (k, f) in inputs
        .load_f
        .iter_mut()
        .chain(inputs.load_t.iter_mut())
        .enumerate()
    {
        *f = nalgebra::Vector3::new(1.0, -2.0, 0.5) * (k as f64 + 1.0);
    }
    let x = State::initial(&m).x;
    let mut dx = vec![0.0; x.len()];
    let mut engines: Vec<Box<dyn Formulation>> = vec![
        Box::new(dynamics::Workspace::new(&m)),
        Box::new(recursive::Workspace::new(&m)),
    ];
    for ws in engines.iter_mut() {
        let n = allocations(|| {
            derivative(ws.as_mut(), &m, &inputs, &x, &mut dx).unwrap();
        });
        assert_eq!(n, 0, "point loads: derivative allocated");
        assert!(dx.iter().all(|v| v.is_finite()));
    }
}

/// Geometric stiffening from load cases (docs/derivation.md (10.14)–(10.19))
/// allocates nothing in the derivative or a step: a SID body read from the
/// file `gyroflex invariants` writes for the stiffened spin-up beam (the
/// invariants path, global formulation), and tree8_flexible's nodal body
/// with load cases and a pre-stress `ksigma` (the particle path, both
/// formulations; docs/derivation.md (10.36)–(10.37), the energy observer
/// included).
#[test]
fn load_case_stiffening_does_not_allocate() {
    use gyroflex::model::schema::GeometricStiffnessSpec;
    use gyroflex::model::Model;
    let dir = tempfile::tempdir().unwrap();
    let src = models_dir().join("spin_up.toml");
    let json = dir.path().join("beam_sid.json");
    gyroflex::cli::invariants::run(&src, "beam", &json).unwrap();
    let text = std::fs::read_to_string(&src).unwrap();
    let start = text.find("beam = {").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    let sid_path = dir.path().join("sid.toml");
    let sid_text = format!(
        "{}sid_file = \"beam_sid.json\"{}",
        &text[..start],
        &text[end..]
    );
    std::fs::write(&sid_path, sid_text).unwrap();
    let sid = Model::from_file(&sid_path).unwrap();
    let mut s = spec_named("tree8_flexible");
    let b4 = s.bodies.iter_mut().find(|b| b.name == "b4").unwrap();
    let nodal = b4.flex.as_mut().unwrap().nodal.as_mut().unwrap();
    let nm = nodal.modes.len();
    let m1 = || vec![vec![0.5; nm]; nm];
    nodal.geometric_stiffness = Some(GeometricStiffnessSpec {
        translation: (0..3).map(|_| m1()).collect(),
        linear: (0..3).map(|_| (0..3).map(|_| m1()).collect()).collect(),
        ..Default::default()
    });
    nodal.ksigma = Some(gyroflex::model::schema::PrestressSpec {
        m0: Some(vec![0.01; nm]),
        m1: Some(
            (0..nm)
                .map(|i| (0..nm).map(|j| if i == j { 0.5 } else { 0.0 }).collect())
                .collect(),
        ),
    });
    let tree = build(&s);
    for m in [sid, tree] {
        assert!(m.bodies.iter().any(|b| b
            .flex
            .as_ref()
            .is_some_and(|f| !f.field_points().is_empty())));
        let mut engines = vec![Engine::global(&m)];
        engines.extend(Engine::recursive(&m).ok());
        for engine in engines {
            let mut sim = Simulation::with_engine(m.clone(), engine);
            sim.advance_to(0.01).unwrap();
            let x = sim.state().x.clone();
            let mut dx = vec![0.0; x.len()];
            let n = allocations(|| {
                sim.derivative(&x, &mut dx).unwrap();
                sim.advance_to(0.05).unwrap();
                assert!(sim.evaluate().unwrap().quantities().potential.is_finite());
            });
            assert_eq!(
                n,
                0,
                "{} ({}): allocated {n} times",
                m.name,
                sim.formulation_in_use()
            );
        }
    }
}

/// Nodes with a general second-order term (docs/derivation.md
/// (10.20)–(10.22)) allocate nothing in the derivative or a step, in both
/// formulations: `tree8_flexible` with its nodal body b4 given load cases
/// and `second_order` at every node (a child's hinge and a VSCMG's mass on
/// them: the particle path), and its beam b6 (a child at its tip, one at a
/// node, a VSCMG on a node) exported as SID invariants whose nodes carry
/// `second_order = −x̂_i G_n` (the invariants path, the device's load
/// cases in the field).
#[test]
fn second_order_nodes_do_not_allocate() {
    use gyroflex::flex::stiffening::SecondOrder;
    use gyroflex::model::flex_build::build_flex;
    use gyroflex::model::schema::GeometricStiffnessSpec;
    use nalgebra::Vector3;
    let mut s = spec_named("tree8_flexible");
    let b4 = s.bodies.iter_mut().find(|b| b.name == "b4").unwrap();
    let nodal = b4.flex.as_mut().unwrap().nodal.as_mut().unwrap();
    let nm = nodal.modes.len();
    let m1 = |v: f64| vec![vec![v; nm]; nm];
    nodal.geometric_stiffness = Some(GeometricStiffnessSpec {
        translation: (0..3).map(|_| m1(0.5)).collect(),
        linear: (0..3).map(|_| (0..3).map(|_| m1(0.5)).collect()).collect(),
        ..Default::default()
    });
    for n in nodal.nodes.iter_mut() {
        n.second_order = Some(vec![m1(-0.3), m1(0.2), m1(0.1)]);
    }
    let i6 = s.bodies.iter().position(|b| b.name == "b6").unwrap();
    let b6 = &s.bodies[i6];
    let hinge = Vector3::from(b6.joint.child_frame.position);
    let fb = build_flex("b6", b6.flex.as_ref().unwrap(), &hinge).unwrap();
    let mut sid = gyroflex::model::sid::sid_spec(&fb);
    sid.foreshortening_axis = None;
    for (k, n) in sid.nodes.iter_mut().enumerate() {
        n.foreshortening = None;
        if let Some(SecondOrder::Axis(g)) = fb.nodes[k].fs.as_ref() {
            let rows = |i: usize| {
                let gi = g * -fb.fs_axis[i];
                (0..gi.nrows())
                    .map(|r| (0..gi.ncols()).map(|c| gi[(r, c)]).collect())
                    .collect()
            };
            n.second_order = Some((0..3).map(rows).collect());
        }
    }
    let f6 = s.bodies[i6].flex.as_mut().unwrap();
    f6.beam = None;
    f6.sid = Some(sid);
    let m = build(&s);
    let general = |name: &str| {
        let f = m.bodies[m.body_index(name).unwrap()].flex.as_ref().unwrap();
        f.geometric_stiffening
            && f.nodes
                .iter()
                .any(|n| matches!(n.fs, Some(SecondOrder::General(_))))
    };
    assert!(general("b4") && general("b6"));
    let mut engines = vec![Engine::global(&m)];
    engines.push(Engine::recursive(&m).unwrap());
    for engine in engines {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        sim.advance_to(0.01).unwrap();
        let x = sim.state().x.clone();
        let mut dx = vec![0.0; x.len()];
        let n = allocations(|| {
            sim.derivative(&x, &mut dx).unwrap();
            sim.advance_to(0.05).unwrap();
        });
        assert_eq!(n, 0, "{}: allocated {n} times", sim.formulation_in_use());
        assert!(dx.iter().all(|v| v.is_finite()));
    }
}

/// `tree8_flexible` with an imbalanced wheel on every device (rigid points
/// and flexible nodes; docs/derivation.md §14): simple on all, then fully
/// coupled on all (the recursion's on rigid points and on nodes,
/// docs/recursive.md §12). Neither formulation's derivative allocates.
#[test]
fn imbalance_does_not_allocate() {
    use gyroflex::dynamics;
    use gyroflex::model::schema::{ImbalanceModel, ImbalanceSpec};
    use gyroflex::recursive;
    use gyroflex::system::{Formulation, Inputs, State};
    for model in [ImbalanceModel::Simple, ImbalanceModel::FullyCoupled] {
        let mut s = spec_named("tree8_flexible");
        for d in s.vscmgs.iter_mut() {
            d.wheel_mass = 0.5 * d.mass;
            d.imbalance = Some(ImbalanceSpec {
                model,
                u_s: 1e-3,
                u_d: 2e-4,
            });
        }
        let m = build(&s);
        let inputs = Inputs::new(&m);
        let x = State::initial(&m).x;
        let mut dx = vec![0.0; x.len()];
        let mut engines: Vec<Box<dyn Formulation>> = vec![
            Box::new(dynamics::Workspace::new(&m)),
            Box::new(recursive::Workspace::new(&m)),
        ];
        for ws in engines.iter_mut() {
            let n = allocations(|| {
                derivative(ws.as_mut(), &m, &inputs, &x, &mut dx).unwrap();
            });
            assert_eq!(n, 0, "{model:?}: derivative allocated");
            assert!(dx.iter().all(|v| v.is_finite()));
        }
    }
}

/// The rigid cluster's derivative (`dynamics::cluster`, docs/derivation.md
/// §15) allocates nothing after `Workspace::new`, on the bus (free hinge,
/// the decoupled solve (15.8)) and on the bus with a damped spherical hinge
/// (the general ≤ 6 × 6 solve (15.5)), for every (gimbal,
/// wheel) pair of channel modes; and the bus does take that path.
#[test]
fn rigid_cluster_derivative_does_not_allocate() {
    use gyroflex::dynamics::Workspace;
    use gyroflex::model::Channel;
    use gyroflex::system::{Inputs, State};
    let modes = [
        Channel::Torque,
        Channel::Servo,
        Channel::Prescribed,
        Channel::Locked,
    ];
    let bus = build(&spec_named("bus_4vscmg"));
    let mut s = spec_named("bus_4vscmg");
    s.bodies[0].joint.kind = gyroflex::model::schema::JointKind::Spherical;
    s.bodies[0].joint.q0 = Some(vec![1.0, 0.0, 0.0, 0.0]);
    s.bodies[0].joint.u0 = Some(vec![0.01, -0.01, 0.005]);
    s.bodies[0].joint.damping = Some(vec![0.1, 0.2, 0.3]);
    let spherical = build(&s);
    for base in [bus, spherical] {
        for k in 0..16 {
            let mut m = base.clone();
            for d in &mut m.devices {
                d.gimbal = modes[k / 4];
                d.wheel = modes[k % 4];
            }
            let mut ws = Workspace::new(&m);
            assert!(ws.uses_cluster());
            let mut inputs = Inputs::new(&m);
            inputs.u_g_cmd.iter_mut().for_each(|v| *v = 0.01);
            inputs.omega_dot_cmd.iter_mut().for_each(|v| *v = 0.1);
            let x = State::initial(&m).x;
            let mut dx = vec![0.0; x.len()];
            let n = allocations(|| {
                derivative(&mut ws, &m, &inputs, &x, &mut dx).unwrap();
            });
            assert_eq!(n, 0, "{} ({k}): the cluster's derivative allocated", m.name);
        }
    }
}
