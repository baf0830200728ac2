//! `solver.formulation`: the integrator runs the formulation the model asks
//! for (`global`, `recursive`, or `auto` by the number of bodies), refuses
//! `recursive` for a model it does not support, and the file key is checked.

use gyroflex::model::schema::Formulation;
use gyroflex::model::{load, Model};
use gyroflex::simulation::{Simulation, AUTO_RECURSIVE_MIN_BODIES, AUTO_RECURSIVE_MIN_FLEX_BODIES};
use std::path::{Path, PathBuf};

fn model_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
}

fn with_formulation(m: &Model, f: Formulation) -> Model {
    let mut spec = m.spec.clone();
    spec.solver.formulation = f;
    Model::from_spec(&spec).unwrap()
}

/// A chain of `n` rigid bodies (`examples::rigid_tree`, the chain of
/// `benches/scaling.rs`); `formulation` left to its default unless given.
fn chain(n: usize, formulation: Option<Formulation>) -> Model {
    let m = gyroflex::examples::rigid_tree(n, |k| k - 1);
    match formulation {
        None => m,
        Some(f) => with_formulation(&m, f),
    }
}

/// (a) Both formulations integrate the same ODE with the same RK4 steps, so
/// the trajectories differ only by the round-off of the derivatives (~1e-13
/// relative, `tests/recursive_agreement.rs`) amplified by the flow over
/// 2000 steps; 1e-9 (componentwise, relative to `max(1, |x|)`) leaves room
/// for that amplification and is far below any modelling difference.
#[test]
fn tree8_recursive_and_global_trajectories_agree_over_2_s() {
    let base = Model::from_file(&model_path("tree8_all_hinges.toml")).unwrap();
    let mut sims: Vec<Simulation> = [Formulation::Recursive, Formulation::Global]
        .iter()
        .map(|&f| {
            let mut spec = base.spec.clone();
            spec.solver.formulation = f;
            spec.solver.method = gyroflex::model::Method::Rk4;
            spec.solver.step = 1e-3;
            Simulation::try_new(Model::from_spec(&spec).unwrap()).unwrap()
        })
        .collect();
    assert_eq!(sims[0].formulation_in_use(), "recursive");
    assert_eq!(sims[1].formulation_in_use(), "global");
    let mut worst: f64 = 0.0;
    let t0 = sims[0].state().t;
    for k in 1..=20 {
        let t = t0 + 0.1 * k as f64;
        for s in sims.iter_mut() {
            s.advance_to(t).unwrap();
        }
        let (a, b) = (&sims[0].state().x, &sims[1].state().x);
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).abs() / y.abs().max(1.0));
        }
    }
    println!("tree8, 2 s: largest componentwise difference {worst:e}");
    assert!(worst <= 1e-9, "trajectories differ by {worst:e}");
    // Not bit-identical: the recursive run did call the other formulation.
    assert!(worst > 0.0, "the recursive run used the global derivative");
    // Snapshot/restore and reset keep the formulation.
    let snap = sims[0].snapshot();
    sims[0].reset();
    assert_eq!(sims[0].formulation_in_use(), "recursive");
    sims[0].restore(&snap);
    assert_eq!(sims[0].state(), &snap.state);
}

/// (b) `recursive` runs a model with flexible bodies (docs/recursive.md §5),
/// and so does `auto`; `global` is obeyed.
#[test]
fn recursive_runs_the_flexible_model() {
    let m = Model::from_file(&model_path("bus_4vscmg_flex_arrays.toml")).unwrap();
    for (f, used) in [
        (Formulation::Recursive, "recursive"),
        (Formulation::Auto, "recursive"),
        (Formulation::Global, "global"),
    ] {
        let s = Simulation::try_new(with_formulation(&m, f)).unwrap();
        assert_eq!(s.formulation_in_use(), used, "{f:?}");
    }
}

/// (c) `auto`: the rigid example models (1–8 bodies) run global, the
/// flexible ones of 3 bodies or more recursive (SID bodies included,
/// docs/recursive.md §8), the 2-body spin-up global — a 20-body rigid
/// chain recursive; the thresholds are 16 bodies (rigid) and 3 bodies
/// (with a flexible body).
#[test]
fn auto_chooses_by_size_and_support() {
    assert_eq!(AUTO_RECURSIVE_MIN_BODIES, 16);
    assert_eq!(AUTO_RECURSIVE_MIN_FLEX_BODIES, 3);
    let (mut rigid, mut flexible) = (0, 0);
    for p in gyroflex::examples::example_model_files() {
        let m = Model::from_file(&p).unwrap();
        assert_eq!(m.solver.formulation, Formulation::Auto, "{}", p.display());
        let flex = m.bodies.iter().any(|b| b.flex.is_some());
        let expected = if flex {
            flexible += 1;
            match m.bodies.len() >= 3 {
                true => "recursive",
                false => "global",
            }
        } else {
            rigid += 1;
            "global"
        };
        let s = Simulation::try_new(m).unwrap();
        assert_eq!(s.formulation_in_use(), expected, "{}", p.display());
    }
    assert!(
        rigid >= 3 && flexible >= 3,
        "{rigid} rigid, {flexible} flexible"
    );
    let c20 = chain(20, None);
    assert_eq!(c20.solver.formulation, Formulation::Auto);
    assert_eq!(Simulation::new(c20).formulation_in_use(), "recursive");
    assert_eq!(
        Simulation::new(chain(15, None)).formulation_in_use(),
        "global"
    );
    assert_eq!(
        Simulation::new(chain(16, None)).formulation_in_use(),
        "recursive"
    );
    assert_eq!(
        Simulation::new(chain(20, Some(Formulation::Global))).formulation_in_use(),
        "global"
    );
    assert_eq!(
        Simulation::new(chain(3, Some(Formulation::Recursive))).formulation_in_use(),
        "recursive"
    );
    // And the 20-body chain integrates the same way under either.
    let mut r = Simulation::new(chain(20, None));
    let mut g = Simulation::new(chain(20, Some(Formulation::Global)));
    r.advance_to(0.05).unwrap();
    g.advance_to(0.05).unwrap();
    for (x, y) in r.state().x.iter().zip(&g.state().x) {
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{x} vs {y}");
    }
}

/// (d) An unknown formulation names the field.
#[test]
fn unknown_formulation_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.toml");
    let good = std::fs::read_to_string(model_path("bus_4vscmg.toml")).unwrap();
    assert!(good.contains("[solver]\n"));
    let text = good.replacen("[solver]\n", "[solver]\nformulation = \"fast\"\n", 1);
    assert!(text.contains("formulation = \"fast\""));
    std::fs::write(&p, text).unwrap();
    let e = Model::from_file(&p).expect_err("formulation = \"fast\" must be rejected");
    assert_eq!(e.path, "solver.formulation", "{e}");
    let line = e.to_string();
    println!("{line}");
    assert!(
        line.contains("global") && line.contains("recursive") && line.contains("auto"),
        "{line}"
    );
    // The three documented values are accepted.
    for (v, f) in [
        ("global", Formulation::Global),
        ("recursive", Formulation::Recursive),
        ("auto", Formulation::Auto),
    ] {
        let t = format!("name = \"m\"\n[solver]\nformulation = \"{v}\"\n[[body]]\nname = \"b\"\nparent = \"ground\"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[body.joint]\ntype = \"free\"\n");
        let spec = load::parse_str(&t, load::Format::Toml, "<m>").unwrap();
        assert_eq!(spec.solver.formulation, f);
    }
}
