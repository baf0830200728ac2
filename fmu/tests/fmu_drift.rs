//! Issue #11: in the FMU, an inaccurate step warns through the logger (the
//! drift monitor, docs/reliability.md) and an unstable one is discarded with
//! the likely cause and `fmi2LastSuccessfulTime` at the last good time.

mod common;

use common::*;
use gyroflex::model::Model;
use gyroflex_fmu::fmi2::*;

/// `models/bus_4vscmg_panels.toml` with text replacements.
fn panels(edits: &[(&str, &str)]) -> Model {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/bus_4vscmg_panels.toml");
    let mut text = std::fs::read_to_string(path).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a));
        text = text.replace(a, b);
    }
    let spec =
        gyroflex::model::load::parse_str(&text, gyroflex::model::load::Format::Toml, "p").unwrap();
    Model::from_spec(&spec).unwrap()
}

/// A stiff hinge spring at a 10 ms step: stable, but |H| drifts by
/// percents. One `fmi2Warning` per drifting quantity, naming the drift and
/// the likely cause; the steps themselves succeed.
#[test]
fn an_inaccurate_step_logs_one_warning_per_quantity() {
    let m = panels(&[
        ("stiffness = [60.0]", "stiffness = [8.0e5]"),
        ("step = 0.001", "step = 0.01"),
    ]);
    let u = package(&m);
    let api = u.load();
    let inst = Inst::new(&api, &u, "drift");
    inst.setup_and_init(0.0, None);
    inst.env.take();
    for k in 0..20 {
        assert_eq!(inst.step(0.1 * k as f64, 0.1), fmi2OK);
    }
    let warnings: Vec<_> = inst
        .env
        .take()
        .into_iter()
        .filter(|l| l.status == fmi2Warning)
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.message.contains("|ΔH|/|H|") && w.message.contains("likely cause")),
        "{warnings:?}"
    );
    assert!(warnings.len() <= 2, "{warnings:?}");
}

/// A spring of 1e9 N m/rad at 1 ms: the step is discarded, the message has
/// the failing step and the suggested step, and the last successful time
/// is the start of the communication step.
#[test]
fn an_unstable_step_is_discarded_with_the_cause() {
    let m = panels(&[("stiffness = [60.0]", "stiffness = [1.0e9]")]);
    let u = package(&m);
    let api = u.load();
    let inst = Inst::new(&api, &u, "stiff");
    inst.setup_and_init(0.0, None);
    inst.env.take();
    assert_eq!(inst.step(0.0, 0.1), fmi2Discard);
    let log = inst.env.messages();
    assert!(
        log.contains("in the step from t = ") && log.contains("solver.step ≤"),
        "{log}"
    );
    let mut t = -1.0;
    let st = unsafe { (api.GetRealStatus)(inst.c, fmi2LastSuccessfulTime, &mut t) };
    assert_eq!((st, t), (fmi2OK, 0.0));
}
