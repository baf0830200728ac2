//! Beam and nodal bodies without geometric stiffening are assembled through
//! the invariants of their particles (docs/derivation.md §11, eq.
//! (11.1)–(11.10); `dynamics::Workspace::particle_invariants`), which are
//! exact for them: the state derivative agrees with the particle sums of
//! eq. (10.7) (`Workspace::with_particle_sums`) to round-off at random
//! states, on the example models with such bodies (nodal data: the space
//! robot, the space structure, the flexible tree) and on the flexible-array
//! bus with its beams' stiffening turned off. Stiffened beams take their
//! invariant form too: tests/stiffened_invariant_form.rs.

mod common;

use common::{build, random_state, spec_named, Rng};
use gyroflex::dynamics::Workspace;
use gyroflex::model::Model;
use gyroflex::system::{derivative, Inputs};

/// Random state (`common::random_state`, wheel speeds up to ±500 rad/s),
/// modal coordinates scaled to [−0.05, 0.05] (elastic displacements of
/// centimetres: the quadratic terms of `J(η)`, `B_m(η)` matter at the
/// tolerance below), locked gimbals at rest.
fn state(m: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut x = random_state(m, rng, 500.0);
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            for v in &mut x[f.q_offset..f.q_offset + f.n_modes] {
                *v *= 0.05;
            }
        }
    }
    let l = gyroflex::system::StateLayout::of(m);
    for (i, d) in m.devices.iter().enumerate() {
        if d.gimbal == gyroflex::model::Channel::Locked {
            x[l.gamma_dot().start + i] = 0.0;
        }
    }
    x
}

/// The largest difference of the two paths' derivatives over `n` random
/// states, relative to the largest component of each derivative.
fn worst_difference(m: &Model, n: usize, seed: u64) -> f64 {
    let mut fast = Workspace::new(m);
    let mut slow = Workspace::with_particle_sums(m);
    let inputs = Inputs::new(m);
    let mut rng = Rng::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..n {
        let x = state(m, &mut rng);
        let mut a = vec![0.0; x.len()];
        let mut b = vec![0.0; x.len()];
        derivative(&mut fast, m, &inputs, &x, &mut a).unwrap();
        derivative(&mut slow, m, &inputs, &x, &mut b).unwrap();
        let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for (p, q) in a.iter().zip(&b) {
            worst = worst.max((p - q).abs() / scale);
        }
    }
    worst
}

/// Every flexible body of the example models without stiffening takes the
/// invariants path, and both paths give the same derivative: relative
/// difference ≤ 1e-11. Both sum the same products in another order
/// (round-off ~1e-15 of each sum), amplified by the solve with the mass
/// matrix (condition numbers up to ~1e3–1e4 on these models); a missing or
/// wrong term (a rotary invariant counted twice or not at all, a first
/// moment without its `Φη` part) shows at 1e-4 or more.
#[test]
fn invariants_path_agrees_with_the_particle_sums() {
    for name in [
        "bus_4vscmg_flex_arrays",
        "space_robot",
        "space_structure",
        "tree8_flexible",
    ] {
        let mut s = spec_named(name);
        for b in &mut s.bodies {
            if let Some(f) = &mut b.flex {
                f.geometric_stiffening = Some(false);
            }
        }
        let m = build(&s);
        let ws = Workspace::new(&m);
        for (j, b) in m.bodies.iter().enumerate() {
            if let Some(f) = &b.flex {
                assert_eq!(
                    ws.uses_invariant_form(j),
                    f.invariants.is_none(),
                    "{name}: body {}",
                    b.name
                );
            }
        }
        assert!(
            (0..m.bodies.len()).any(|j| ws.uses_invariant_form(j)),
            "{name}: no body takes the invariants path"
        );
        let d = worst_difference(&m, 20, 7);
        eprintln!("{name}: worst relative difference {d:.2e}");
        assert!(d <= 1e-11, "{name}: {d:e}");
    }
}
