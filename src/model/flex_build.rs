//! Validation of flexible-body data (docs/conventions.md §6) into a [`FlexBody`].

use super::error::{check_finite, err, ModelError};
use super::schema::{BeamFamily, BeamFileSpec, FlexSpec, NodalSpec, NodeSpec};
use crate::flex::beam::{BeamPointMass, BeamSpec, ModeFamilies, ModeFamily};
use crate::flex::body::{beam_body, FlexBody, FlexNode, Particle};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Relative size below which a mode shape counts as zero at the inboard
/// node (the constrained-mode condition).
const CLAMP_TOL: f64 = 1e-9;

/// A body from nodal data (docs/model-format.md "`[body.flex.nodal]`";
/// docs/derivation.md §10): one particle per node, with its modal
/// stiffness from a frequency or given (eq. (10.8)).
pub(super) fn nodal_body(path: &str, n: &NodalSpec) -> Result<FlexBody, ModelError> {
    let nm = n.modes.len();
    super::limits::flex_sizes(path, "modes", nm, n.nodes.len())?;
    if n.nodes.is_empty() {
        return Err(err(
            format!("{path}.nodes"),
            "expected at least one node, found none",
        ));
    }
    let nn = n.nodes.len();
    let mut nodes = Vec::with_capacity(nn);
    let mut particles = Vec::with_capacity(nn);
    let mut seen = std::collections::HashSet::with_capacity(nn);
    for k in 0..nn {
        let name = &n.nodes[k].name;
        let np = format!("{path}.nodes[{k}].name");
        super::limits::name_length(&np, name)?;
        if !seen.insert(name.as_str()) {
            return Err(err(
                np,
                format!("expected a unique node name, found \"{name}\" twice"),
            ));
        }
        let (node, particle) = nodal_node(path, n, k)?;
        nodes.push(node);
        particles.push(particle);
    }
    let mut body = FlexBody::new(
        nm,
        particles,
        nodes,
        DMatrix::zeros(nm, nm),
        vec![0.0; nm],
        None,
    );
    nodal_stiffness(path, n, &mut body)?;
    if let Some(g) = &n.geometric_stiffness {
        let gp = format!("{path}.geometric_stiffness");
        body.field = Some(super::geometric_stiffness::field_stiffening(&gp, g, nm)?);
    }
    if let Some(k) = &n.ksigma {
        super::prestress::apply(&format!("{path}.ksigma"), k, &mut body)?;
    }
    super::sid::second_order_needs_field(
        &format!("{path}.nodes"),
        &format!("{path}.geometric_stiffness"),
        &body,
    )?;
    Ok(body)
}

/// Node `k` of nodal data, and the particle it carries (its name checked
/// by the caller): finite position, mass `>= 0`, PSD rotary inertia, shapes.
fn nodal_node(path: &str, n: &NodalSpec, k: usize) -> Result<(FlexNode, Particle), ModelError> {
    let node = &n.nodes[k];
    let p = format!("{path}.nodes[{k}]");
    check_finite(&format!("{p}.position"), &node.position)?;
    if node.mass.is_nan() || node.mass < 0.0 || !node.mass.is_finite() {
        return Err(err(
            format!("{p}.mass"),
            format!("expected a finite mass >= 0 [kg], found {}", node.mass),
        ));
    }
    let i = nodal_rotary_inertia(&p, node)?;
    let (phi, psi) = nodal_shapes(path, n, k)?;
    // The node's second-order term (eq. (10.20)) moves what attaches
    // there; the node's own mass is the body's, whose stiffening is in
    // its geometric_stiffness, so its particle has none.
    let fs = match &node.second_order {
        Some(g) => Some(super::sid::second_order(
            &format!("{p}.second_order"),
            g,
            n.modes.len(),
        )?),
        None => None,
    };
    Ok((
        FlexNode {
            name: node.name.clone(),
            r_NB_B: Vector3::from(node.position),
            phi: phi.clone(),
            psi: psi.clone(),
            fs,
        },
        Particle {
            r_PB_B: Vector3::from(node.position),
            mass: node.mass,
            I_B: i,
            phi,
            psi,
            fs: None,
        },
    ))
}

/// The rotary inertia of the node at `p`, positive semi-definite.
fn nodal_rotary_inertia(p: &str, node: &NodeSpec) -> Result<Matrix3<f64>, ModelError> {
    check_finite(&format!("{p}.inertia"), &node.inertia)?;
    check_finite(&format!("{p}.inertia_products"), &node.inertia_products)?;
    let [a, b, c] = node.inertia;
    let [xy, xz, yz] = node.inertia_products;
    let i = Matrix3::new(a, xy, xz, xy, b, yz, xz, yz, c);
    let eig = nalgebra::SymmetricEigen::new(i).eigenvalues;
    if eig.min() < -1e-12 * eig.abs().max() {
        return Err(err(
            format!("{p}.inertia"),
            format!(
                "expected a positive semi-definite rotary inertia, found eigenvalues [{}, {}, {}]",
                eig[0], eig[1], eig[2]
            ),
        ));
    }
    Ok(i)
}

/// One vector per mode at a node (a translational or rotational shape).
type ModeVectors = Vec<Vector3<f64>>;

/// The translational shapes `Φ` and rotational shapes `Ψ` (zero when
/// absent) of every mode at node `k`.
fn nodal_shapes(
    path: &str,
    n: &NodalSpec,
    k: usize,
) -> Result<(ModeVectors, ModeVectors), ModelError> {
    let (nm, nn) = (n.modes.len(), n.nodes.len());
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
    Ok((phi, psi))
}

/// Per mode of nodal data: modal mass `> 0`, and the modal stiffness
/// `K_mm` from a frequency, `(2π f)² M_mm`, or given, with `ω_m =
/// √(K_mm / M_mm)` (eq. (10.8)).
fn nodal_stiffness(path: &str, n: &NodalSpec, body: &mut FlexBody) -> Result<(), ModelError> {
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
    Ok(())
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
/// inboard hinge node is at `r_hinge_B` (docs/model-format.md "Flexible
/// bodies", "`[body.flex]`"): the modes from exactly one source, then
/// damping, initial modal state, sensors and geometric stiffening.
pub fn build_flex(
    path: &str,
    f: &FlexSpec,
    r_hinge_B: &Vector3<f64>,
) -> Result<FlexBody, ModelError> {
    build_flex_mounted(path, f, r_hinge_B, &[])
}

/// [`build_flex`] for a beam whose finite-element model also carries the
/// `mounted` masses (devices, child bodies) for its modal reduction only
/// (docs/beam.md §5, eq. (B.19)); `mounted` must be empty for other sources.
pub fn build_flex_mounted(
    path: &str,
    f: &FlexSpec,
    r_hinge_B: &Vector3<f64>,
    mounted: &[BeamPointMass],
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
    let mut body = modal_source(&fp, f, r_hinge_B, mounted)?;
    modal_damping(&fp, f, &mut body, !mounted.is_empty())?;
    initial_modal_state(&fp, f, &mut body)?;
    sensors(&fp, f, &mut body)?;
    body.geometric_stiffening = geometric_stiffening(&fp, f, &body)?;
    Ok(body)
}

/// The modes from the one source at `fp` (`{path}.flex`): a beam, nodal
/// data or SID invariants, the last two with constrained modes at
/// `r_hinge_B`. Data files must have been inlined by the loader.
fn modal_source(
    fp: &str,
    f: &FlexSpec,
    r_hinge_B: &Vector3<f64>,
    mounted: &[BeamPointMass],
) -> Result<FlexBody, ModelError> {
    if let Some(b) = &f.beam {
        beam_source(&format!("{fp}.beam"), b, mounted)
    } else if let Some(n) = &f.nodal {
        let body = nodal_body(&format!("{fp}.nodal"), n)?;
        constrained_modes(
            &body,
            r_hinge_B,
            &format!("{fp}.nodal.nodes"),
            &format!("{fp}.nodal.modes"),
        )?;
        Ok(body)
    } else if let Some(s) = &f.sid {
        let sp = format!("{fp}.sid");
        let body = super::sid::sid_body(&sp, s)?;
        constrained_modes(
            &body,
            r_hinge_B,
            &format!("{sp}.nodes"),
            &format!("{sp}.nodes"),
        )?;
        Ok(body)
    } else if f.sid_file.is_some() {
        Err(err(format!("{fp}.sid_file"), "expected the file's data inlined by the loader, found a bare reference (read the model with Model::from_file)"))
    } else {
        Err(err(format!("{fp}.nodal_file"), "expected the file's data inlined by the loader, found a bare reference (read the model with Model::from_file)"))
    }
}

/// A beam body from `[body.flex.beam]` at `bp` (docs/model-format.md;
/// docs/beam.md): finite properties, unit and perpendicular axes.
fn beam_source(
    bp: &str,
    b: &BeamFileSpec,
    mounted: &[BeamPointMass],
) -> Result<FlexBody, ModelError> {
    super::limits::beam_sizes(bp, b.elements, b.modes)?;
    check_finite(
        bp,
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
        point_masses: beam_point_masses(bp, b)?,
        mounted_masses: mounted.to_vec(),
        families: beam_families(bp, b)?,
    };
    let (body, _, _) = beam_body(&spec).map_err(|e| {
        let e = e.strip_prefix("beam: ").unwrap_or(&e).to_string();
        err(bp, format!("expected a valid beam: {e}"))
    })?;
    Ok(body)
}

/// The point masses of `[body.flex.beam]` at `bp`: on the beam
/// (`0 < position ≤ length`), mass and inertia finite and `≥ 0`.
fn beam_point_masses(bp: &str, b: &BeamFileSpec) -> Result<Vec<BeamPointMass>, ModelError> {
    b.point_masses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let path = format!("{bp}.point_masses[{i}]");
            check_finite(
                &path,
                &[p.position, p.mass, p.inertia[0], p.inertia[1], p.inertia[2]],
            )?;
            if !(p.position > 0.0 && p.position <= b.length) {
                return Err(err(
                    format!("{path}.position"),
                    format!(
                        "expected a distance from the root in (0, length = {}], found {}",
                        b.length, p.position
                    ),
                ));
            }
            if p.mass < 0.0 || p.inertia.iter().any(|j| *j < 0.0) {
                return Err(err(
                    path,
                    format!(
                        "expected mass and inertia >= 0, found mass {} and inertia {:?}",
                        p.mass, p.inertia
                    ),
                ));
            }
            Ok(BeamPointMass {
                position: p.position,
                mass: p.mass,
                inertia: Vector3::from(p.inertia),
            })
        })
        .collect()
}

/// The mode families of `[body.flex.beam]` at `bp` (all four by default),
/// each at most once, at least one.
fn beam_families(bp: &str, b: &BeamFileSpec) -> Result<ModeFamilies, ModelError> {
    let Some(list) = &b.families else {
        return Ok(ModeFamilies::ALL);
    };
    if list.is_empty() {
        return Err(err(
            format!("{bp}.families"),
            format!(
                "expected at least one of {}",
                BeamFamily::ALL
                    .iter()
                    .map(|f| f.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let fams: Vec<ModeFamily> = list
        .iter()
        .map(|f| match f {
            BeamFamily::Axial => ModeFamily::Axial,
            BeamFamily::Torsion => ModeFamily::Torsion,
            BeamFamily::BendingXY => ModeFamily::BendingXY,
            BeamFamily::BendingXZ => ModeFamily::BendingXZ,
        })
        .collect();
    for (i, f) in fams.iter().enumerate() {
        if fams[..i].contains(f) {
            return Err(err(
                format!("{bp}.families[{i}]"),
                format!("expected each family once, found \"{}\" again", f.word()),
            ));
        }
    }
    Ok(ModeFamilies::of(&fams))
}

/// Modal damping `D = diag(2 ζ ω m)` (eq. (10.8)) from one ratio for all
/// modes or one per mode.
///
/// `mass_normalised`: the modes are those of a loaded FE model whose modal
/// mass is 1 (a beam with mounted masses, eq. (B.19)), while the body's own
/// `modal_mass` lacks the mounted share; the damping then is `2 ζ ω`.
fn modal_damping(
    fp: &str,
    f: &FlexSpec,
    body: &mut FlexBody,
    mass_normalised: bool,
) -> Result<(), ModelError> {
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
            let mass = if mass_normalised {
                1.0
            } else {
                body.modal_mass[(m, m)]
            };
            body.damping[(m, m)] = 2.0 * zeta * body.omega[m] * mass;
        }
    }
    Ok(())
}

/// Initial modal coordinates `eta0` and rates `eta_dot0`, one per mode.
fn initial_modal_state(fp: &str, f: &FlexSpec, body: &mut FlexBody) -> Result<(), ModelError> {
    let nm = body.n_modes;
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
    Ok(())
}

/// The nodes named as sensors, in order, each once (a sensor's outputs
/// are named after its node).
fn sensors(fp: &str, f: &FlexSpec, body: &mut FlexBody) -> Result<(), ModelError> {
    let mut seen = std::collections::HashMap::with_capacity(f.sensors.len());
    for (k, s) in f.sensors.iter().enumerate() {
        if let Some(first) = seen.insert(s.as_str(), k) {
            return Err(err(
                format!("{fp}.sensors[{k}]"),
                format!("expected each sensor node once, found \"{s}\" again (first at sensors[{first}])"),
            ));
        }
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
    Ok(())
}

/// Geometric stiffening (eq. (10.9)–(10.18)): through the beam's
/// foreshortening, on by default for beams; for nodal data and SID
/// invariants through their geometric stiffness per unit load, on by
/// default when it is given, and an error when asked for without it.
fn geometric_stiffening(fp: &str, f: &FlexSpec, body: &FlexBody) -> Result<bool, ModelError> {
    let has_field = body.field.is_some();
    match (f.geometric_stiffening, f.beam.is_some()) {
        (Some(true), false) if !has_field && body.invariants.is_some() => Err(err(
            format!("{fp}.geometric_stiffening"),
            "expected false for SID invariants without sid.geometric_stiffness (the geometric stiffness per unit load, docs/model-format.md), found true",
        )),
        (Some(true), false) if !has_field => Err(err(
            format!("{fp}.geometric_stiffening"),
            "expected false for nodal data without nodal.geometric_stiffness (the geometric stiffness per unit load, docs/model-format.md), found true",
        )),
        (Some(v), _) => Ok(v),
        (None, true) => Ok(true),
        (None, false) => Ok(has_field),
    }
}
