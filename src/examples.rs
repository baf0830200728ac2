//! Built-in example models, compiled into the binary so that a new user sees
//! the tool work without writing a model first.

use crate::model::load::Format;
use crate::model::{Model, ModelError};
use std::fmt::Write as _;

/// The rigid bus with four VSCMGs in a 54.74° pyramid (`models/bus_4vscmg.toml`).
pub const BUS_4VSCMG: &str = include_str!("../models/bus_4vscmg.toml");

/// Name shown in messages for the built-in example.
pub const BUILTIN_NAME: &str = "<built-in bus_4vscmg>";

/// The built-in example model.
pub fn builtin() -> Result<Model, ModelError> {
    Model::from_str(BUS_4VSCMG, Format::Toml, BUILTIN_NAME)
}

/// The example model files of the repository's `models/` folder (`.toml`
/// and `.json`, sorted): what the tests and benchmarks run over.
pub fn example_model_files() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut v: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file() && p.extension().is_some_and(|e| e == "toml" || e == "json")
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A generated tree of `n` rigid bodies, for the scaling benchmark and the
/// formulation tests: body 0 on a free hinge, body `k ≥ 1` on `parent(k)` by
/// a revolute hinge about x, y or z in turn, 0.6 m out along the hinge's
/// normal, with a spring; every body carries a VSCMG spinning at 300 rad/s
/// with a moving gimbal. (`parent(k) = k − 1` is a chain.)
pub fn rigid_tree(n: usize, parent: impl Fn(usize) -> usize) -> Model {
    let mut t = String::from("name = \"rigid_tree\"\ngravity = [0.0, 0.0, 0.0]\n");
    for k in 0..n {
        let axis = ["[1.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]", "[0.0, 0.0, 1.0]"][k % 3];
        let off = ["[0.0, 0.6, 0.0]", "[0.0, 0.0, 0.6]", "[0.6, 0.0, 0.0]"][k % 3];
        let _ = write!(
            t,
            "[[body]]\nname = \"b{k}\"\nmass = 10.0\ncom = [0.1, 0.05, 0.0]\ninertia = [1.0, 1.2, 1.4]\n"
        );
        if k == 0 {
            t.push_str(
                "parent = \"ground\"\n[body.joint]\ntype = \"free\"\nu0 = [0.01, 0.0, 0.0, 0.01, -0.02, 0.03]\n",
            );
        } else {
            let _ = write!(
                t,
                "parent = \"b{}\"\n[body.joint]\ntype = \"revolute\"\naxis = {axis}\nparent_frame = {{ position = {off} }}\nq0 = [0.1]\nu0 = [0.05]\nstiffness = [10.0]\n",
                parent(k)
            );
        }
        let _ = write!(
            t,
            "[[vscmg]]\nname = \"d{k}\"\nbody = \"b{k}\"\nposition = [0.0, 0.0, 0.1]\n{TREE_VSCMG}"
        );
    }
    Model::from_str(&t, Format::Toml, "<rigid_tree>").expect("a valid generated model")
}

/// The VSCMG of every body of the generated models (also used by the
/// benchmark's flexible trees).
pub const TREE_VSCMG: &str = "gimbal_axis = [0.0, 0.0, 1.0]\nspin_axis = [1.0, 0.0, 0.0]\nmass = 1.0\nI_Gs = 0.002\nI_Gt = 0.002\nI_Gg = 0.003\nI_Ws = 0.01\nI_Wt = 0.006\ngamma0 = 0.2\ngamma_dot0 = 0.1\nOmega0 = 300.0\n";
