//! Validation of flexible-body data (docs/conventions.md §6) into a [`FlexBody`].

use super::error::{check_finite, err, ModelError};
use super::schema::{FlexSpec, NodalSpec};
use crate::flex::beam::BeamSpec;
use crate::flex::body::{beam_body, FlexBody, FlexNode, Particle};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Relative size below which a mode shape counts as zero at the inboard
/// node (the constrained-mode condition).
const CLAMP_TOL: f64 = 1e-9;

fn nodal_body(path: &str, n: &NodalSpec) -> Result<FlexBody, ModelError> {
    let nm = n.modes.len();
    if n.nodes.is_empty() {
        return Err(err(
            format!("{path}.nodes"),
            "expected at least one node, found none",
        ));
    }
    let nn = n.nodes.len();
    let mut nodes = Vec::with_capacity(nn);
    let mut particles = Vec::with_capacity(nn);
    for (k, node) in n.nodes.iter().enumerate() {
        let p = format!("{path}.nodes[{k}]");
        if n.nodes[..k].iter().any(|o| o.name == node.name) {
            return Err(err(
                format!("{p}.name"),
                format!("expected a unique node name, found \"{}\" twice", node.name),
            ));
        }
        check_finite(&format!("{p}.position"), &node.position)?;
        if node.mass.is_nan() || node.mass < 0.0 || !node.mass.is_finite() {
            return Err(err(
                format!("{p}.mass"),
                format!("expected a finite mass >= 0 [kg], found {}", node.mass),
            ));
        }
        check_finite(&format!("{p}.inertia"), &node.inertia)?;
        check_finite(&format!("{p}.inertia_products"), &node.inertia_products)?;
        let [a, b, c] = node.inertia;
        let [xy, xz, yz] = node.inertia_products;
        let i = Matrix3::new(a, xy, xz, xy, b, yz, xz, yz, c);
        let eig = nalgebra::SymmetricEigen::new(i).eigenvalues;
        if eig.min() < -1e-12 * eig.abs().max() {
            return Err(err(format!("{p}.inertia"), format!("expected a positive semi-definite rotary inertia, found eigenvalues [{}, {}, {}]", eig[0], eig[1], eig[2])));
        }
        let mut phi = Vec::with_capacity(nm);
        let mut psi = Vec::with_capacity(nm);
        for (m, mode) in n.modes.iter().enumerate() {
            let mp = format!("{path}.modes[{m}]");
            if mode.phi.len() != nn {
                return Err(err(
                    format!("{mp}.phi"),
                    format!(
                        "expected one [x, y, z] per node ({nn}), found {}",
                        mode.phi.len()
                    ),
                ));
            }
            check_finite(&format!("{mp}.phi"), mode.phi[k].as_slice())?;
            phi.push(Vector3::from(mode.phi[k]));
            match &mode.psi {
                Some(ps) => {
                    if ps.len() != nn {
                        return Err(err(
                            format!("{mp}.psi"),
                            format!("expected one [x, y, z] per node ({nn}), found {}", ps.len()),
                        ));
                    }
                    check_finite(&format!("{mp}.psi"), ps[k].as_slice())?;
                    psi.push(Vector3::from(ps[k]));
                }
                None => psi.push(Vector3::zeros()),
            }
        }
        nodes.push(FlexNode {
            name: node.name.clone(),
            r_NB_B: Vector3::from(node.position),
            phi: phi.clone(),
            psi: psi.clone(),
            fs: None,
        });
        particles.push(Particle {
            r_PB_B: Vector3::from(node.position),
            mass: node.mass,
            I_B: i,
            phi,
            psi,
            fs: None,
        });
    }
    let mut body = FlexBody::new(
        nm,
        particles,
        nodes,
        DMatrix::zeros(nm, nm),
        vec![0.0; nm],
        None,
    );
    for (m, mode) in n.modes.iter().enumerate() {
        let mp = format!("{path}.modes[{m}]");
        let mass = body.modal_mass[(m, m)];
        if mass.is_nan() || mass <= 0.0 {
            return Err(err(
                format!("{mp}.phi"),
                "expected a mode that moves some mass (modal mass > 0), found modal mass 0",
            ));
        }
        let k = match (mode.frequency, mode.stiffness) {
            (Some(f), None) if f.is_finite() && f >= 0.0 => {
                // K_mm = (2π f)² M_mm, eq. (10.8).
                (2.0 * std::f64::consts::PI * f).powi(2) * mass
            }
            (None, Some(k)) if k.is_finite() && k >= 0.0 => k,
            (Some(_), Some(_)) => {
                return Err(err(
                    &mp,
                    "expected either frequency or stiffness, found both",
                ))
            }
            (None, None) => {
                return Err(err(
                    &mp,
                    "expected a frequency [Hz] or a modal stiffness, found neither",
                ))
            }
            (f, k) => {
                return Err(err(
                    &mp,
                    format!("expected a finite frequency or stiffness >= 0, found {f:?} / {k:?}"),
                ))
            }
        };
        body.stiffness[(m, m)] = k;
        body.omega[m] = (k / mass).sqrt();
    }
    Ok(body)
}

/// Constrained modes: a node at the inboard hinge point where every shape
/// vanishes (docs/conventions.md §6). `nodes_path` names the nodes, `modes_path` the
/// shapes in errors.
pub fn constrained_modes(
    body: &FlexBody,
    r_hinge_B: &Vector3<f64>,
    nodes_path: &str,
    modes_path: &str,
) -> Result<(), ModelError> {
    let scale = body
        .nodes
        .iter()
        .flat_map(|n| n.phi.iter().chain(&n.psi))
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    let at = body
        .nodes
        .iter()
        .position(|n| (n.r_NB_B - r_hinge_B).norm() <= 1e-9 * (1.0 + r_hinge_B.norm()));
    match at {
        None => Err(err(nodes_path, format!(
            "expected a node at the inboard hinge point [{}, {}, {}] (where the modes vanish), found none",
            r_hinge_B.x, r_hinge_B.y, r_hinge_B.z
        ))),
        Some(k) => {
            let n = &body.nodes[k];
            let worst = n.phi.iter().chain(&n.psi).map(|v| v.norm()).fold(0.0, f64::max);
            if worst > CLAMP_TOL * scale {
                return Err(err(modes_path, format!(
                    "expected mode shapes that vanish at the inboard hinge node \"{}\" (constrained modes), found |shape| = {worst:e} there",
                    n.name
                )));
            }
            Ok(())
        }
    }
}

/// Builds and validates the flexible data of the body at `path`, whose
/// inboard hinge node is at `r_hinge_B`.
pub fn build_flex(
    path: &str,
    f: &FlexSpec,
    r_hinge_B: &Vector3<f64>,
) -> Result<FlexBody, ModelError> {
    let fp = format!("{path}.flex");
    let sources = [
        f.beam.is_some(),
        f.nodal.is_some(),
        f.nodal_file.is_some(),
        f.sid.is_some(),
        f.sid_file.is_some(),
    ]
    .iter()
    .filter(|x| **x)
    .count();
    if sources != 1 {
        return Err(err(
            &fp,
            format!(
                "expected exactly one of beam, nodal, nodal_file, sid, sid_file, found {sources}"
            ),
        ));
    }
    let mut body = if let Some(b) = &f.beam {
        let bp = format!("{fp}.beam");
        check_finite(
            &bp,
            &[
                b.length,
                b.ei_y,
                b.ei_z,
                b.ea,
                b.gj,
                b.mass_per_length,
                b.polar_inertia_per_length,
            ],
        )?;
        let unit = |name: &str, v: [f64; 3]| -> Result<Vector3<f64>, ModelError> {
            let x = Vector3::from(v);
            if (x.norm() - 1.0).abs() > 1e-6 {
                return Err(err(
                    format!("{bp}.{name}"),
                    format!("expected a unit vector, found norm {}", x.norm()),
                ));
            }
            Ok(x.normalize())
        };
        let axis = unit("axis", b.axis)?;
        let y = unit("y_axis", b.y_axis)?;
        if axis.dot(&y).abs() > 1e-6 {
            return Err(err(
                format!("{bp}.y_axis"),
                format!(
                    "expected a direction perpendicular to axis, found a cosine of {}",
                    axis.dot(&y)
                ),
            ));
        }
        let spec = BeamSpec {
            length: b.length,
            ei_y: b.ei_y,
            ei_z: b.ei_z,
            ea: b.ea,
            gj: b.gj,
            mass_per_length: b.mass_per_length,
            polar_inertia_per_length: b.polar_inertia_per_length,
            n_elements: b.elements,
            n_modes: b.modes,
            origin: Vector3::from(b.origin),
            axis,
            y_axis: (y - axis * axis.dot(&y)).normalize(),
        };
        let (body, _, _) = beam_body(&spec).map_err(|e| {
            let e = e.strip_prefix("beam: ").unwrap_or(&e).to_string();
            err(&bp, format!("expected a valid beam: {e}"))
        })?;
        body
    } else if let Some(n) = &f.nodal {
        let body = nodal_body(&format!("{fp}.nodal"), n)?;
        constrained_modes(
            &body,
            r_hinge_B,
            &format!("{fp}.nodal.nodes"),
            &format!("{fp}.nodal.modes"),
        )?;
        body
    } else if let Some(s) = &f.sid {
        let sp = format!("{fp}.sid");
        let body = super::sid::sid_body(&sp, s)?;
        constrained_modes(
            &body,
            r_hinge_B,
            &format!("{sp}.nodes"),
            &format!("{sp}.nodes"),
        )?;
        body
    } else if f.sid_file.is_some() {
        return Err(err(format!("{fp}.sid_file"), "expected the file's data inlined by the loader, found a bare reference (read the model with Model::from_file)"));
    } else {
        return Err(err(format!("{fp}.nodal_file"), "expected the file's data inlined by the loader, found a bare reference (read the model with Model::from_file)"));
    };
    let nm = body.n_modes;
    if let Some(z) = &f.damping_ratio {
        check_finite(&format!("{fp}.damping_ratio"), z)?;
        if z.len() != 1 && z.len() != nm {
            return Err(err(
                format!("{fp}.damping_ratio"),
                format!("expected 1 or {nm} values, found {}", z.len()),
            ));
        }
        if let Some(x) = z.iter().find(|x| **x < 0.0) {
            return Err(err(
                format!("{fp}.damping_ratio"),
                format!("expected values >= 0, found {x}"),
            ));
        }
        // D = diag(2 ζ ω m), eq. (10.8).
        for m in 0..nm {
            let zeta = if z.len() == 1 { z[0] } else { z[m] };
            body.damping[(m, m)] = 2.0 * zeta * body.omega[m] * body.modal_mass[(m, m)];
        }
    }
    for (name, v, dst) in [("eta0", &f.eta0, 0), ("eta_dot0", &f.eta_dot0, 1)] {
        if let Some(v) = v {
            if v.len() != nm {
                return Err(err(
                    format!("{fp}.{name}"),
                    format!("expected {nm} values (one per mode), found {}", v.len()),
                ));
            }
            check_finite(&format!("{fp}.{name}"), v)?;
            if dst == 0 {
                body.eta0 = v.clone();
            } else {
                body.eta_dot0 = v.clone();
            }
        }
    }
    for (k, s) in f.sensors.iter().enumerate() {
        let idx = body.node_index(s).ok_or_else(|| {
            let names: Vec<&str> = body.nodes.iter().map(|n| n.name.as_str()).take(8).collect();
            err(
                format!("{fp}.sensors[{k}]"),
                format!(
                    "expected the name of a node (e.g. {}), found \"{s}\"",
                    names.join(", ")
                ),
            )
        })?;
        body.sensors.push(idx);
    }
    // Geometric stiffening through the beam's foreshortening (eq. (10.9)):
    // on by default for beams; nodal data and SID invariants carry no
    // foreshortening data.
    body.geometric_stiffening = match (f.geometric_stiffening, f.beam.is_some()) {
        (Some(true), false) if body.invariants.is_some() => {
            return Err(err(
                format!("{fp}.geometric_stiffening"),
                "expected false for SID invariants (they carry no foreshortening data, so the body is linear), found true",
            ))
        }
        (Some(true), false) => {
            return Err(err(
                format!("{fp}.geometric_stiffening"),
                "expected false for nodal data (geometric stiffening needs the foreshortening of a beam body), found true",
            ))
        }
        (Some(v), true) => v,
        (None, true) => true,
        (_, false) => false,
    };
    Ok(body)
}
