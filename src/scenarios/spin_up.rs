//! The spin-up of a cantilever beam attached to a rotating base (T. R. Kane,
//! R. R. Ryan, A. K. Banerjee, "Dynamics of a cantilever beam attached to a
//! moving base", J. Guidance 10(2), 1987): a 10 m beam (EI = 14 000 N m²,
//! ρA = 1.2 kg/m) spun up over T = 15 s to Ω_s = 4 rad/s, above its first
//! clamped bending frequency (3.80 rad/s). Used by `tests/spin_up.rs` and
//! by `cargo run --release --example spin_up` (the plot in docs/).

use crate::simulation::Simulation;
use crate::variables::VariableTable;

pub const OMEGA_S: f64 = 4.0;
pub const T_UP: f64 = 15.0;

/// Spin-up profile θ̈(t) = (Ω_s/T)(1 − cos 2πt/T) for t < T, then 0.
pub fn theta_ddot(t: f64) -> f64 {
    theta_ddot_to(OMEGA_S, t)
}

/// The same profile to a final rate `omega_s`.
pub fn theta_ddot_to(omega_s: f64, t: f64) -> f64 {
    if t < T_UP {
        omega_s / T_UP * (1.0 - (2.0 * std::f64::consts::PI * t / T_UP).cos())
    } else {
        0.0
    }
}

/// One spin-up case: final rate, stiffening on or off, the beam's finite
/// elements and modes, and whether only the in-plane bending family
/// (`bending_xy`, the plane of rotation) is kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinUpCase {
    pub omega_s: f64,
    pub stiffening: bool,
    pub elements: usize,
    pub modes: usize,
    pub in_plane_only: bool,
}

impl SpinUpCase {
    /// The Kane–Ryan–Banerjee case: 4 rad/s, 10 elements, the 4 lowest
    /// modes of all families.
    pub fn kane(stiffening: bool) -> SpinUpCase {
        SpinUpCase {
            omega_s: OMEGA_S,
            stiffening,
            elements: 10,
            modes: 4,
            in_plane_only: false,
        }
    }
}

fn model(case: &SpinUpCase) -> String {
    let SpinUpCase {
        stiffening,
        elements,
        modes,
        ..
    } = *case;
    let families = if case.in_plane_only {
        ", families = [\"bending_xy\"]"
    } else {
        ""
    };
    format!(
        r#"
name = "spin_up"
[solver]
method = "dopri5"
rtol = 1e-9
atol = 1e-11
max_step = 0.01
[[body]]
name = "hub"
parent = "ground"
mass = 1.0
inertia = [1.0e9, 1.0e9, 1.0e9]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = {{ length = 10.0, EI_y = 28000.0, EI_z = 14000.0, EA = 2.8e7, GJ = 1.0e4, mass_per_length = 1.2, polar_inertia_per_length = 1.0e-4, elements = {elements}, modes = {modes}{families} }}
geometric_stiffening = {stiffening}
sensors = ["tip"]
"#
    )
}

/// Runs the Kane–Ryan–Banerjee case (4 rad/s) to `t_end`; see
/// [`spin_up_case`].
pub fn spin_up(stiffening: bool, t_end: f64) -> (Vec<(f64, f64)>, Option<f64>) {
    spin_up_case(&SpinUpCase::kane(stiffening), t_end)
}

/// Runs `case` to `t_end` with the hub torque `I θ̈(t)` held over 5 ms steps at
/// its mid-step value (the hub's inertia, 1e9 kg m², makes the beam's
/// reaction negligible: the base motion is prescribed to ~1e-6); returns
/// the (time, in-plane tip deflection) history, or the time it failed.
pub fn spin_up_case(case: &SpinUpCase, t_end: f64) -> (Vec<(f64, f64)>, Option<f64>) {
    let mut sim = Simulation::new(
        crate::model::Model::from_spec(
            &crate::model::load::parse_str(
                &model(case),
                crate::model::load::Format::Toml,
                "<spin-up>",
            )
            .expect("spin-up model"),
        )
        .expect("spin-up model"),
    );
    let table = VariableTable::new(&sim.model);
    let tip = table.variables[table.find("beam.tip.disp[2]").unwrap()].var;
    let dt = 0.005;
    let mut hist = Vec::new();
    let n = (t_end / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        sim.inputs_mut().tau[0] = 1.0e9 * theta_ddot_to(case.omega_s, t + 0.5 * dt);
        if sim.advance_to(t + dt).is_err() {
            return (hist, Some(t));
        }
        let d = sim.evaluate().unwrap().read(tip);
        hist.push((t + dt, d));
        if !d.is_finite() || d.abs() > 20.0 {
            return (hist, Some(t + dt));
        }
    }
    (hist, None)
}
