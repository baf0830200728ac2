//! Load points: each entry of a body's `loads` resolved into a
//! [`LoadPoint`] at a node of a flexible body or a point of a rigid one
//! (docs/model-format.md "Loads"; docs/derivation.md §12).

use super::super::error::{check_finite, err, ModelError};
use super::super::limits::{at_most, name_length};
use super::super::schema::BodySpec;
use super::fields::check_name;
use super::{Body, LoadPoint, LoadSite};
use crate::flex::body::FlexBody;
use nalgebra::Vector3;

/// Names a load point may not take: `<body>.joint.*` are the hinge's
/// variables.
const RESERVED: [&str; 1] = ["joint"];

/// Most load points of one model (each adds six inputs): a bound on the
/// sizes an untrusted model file can ask for, like those of `limits`.
pub const MAX_LOADS: usize = 1024;

/// The load points of body `b` (field path `p`, e.g. `body[2]`), with
/// `flex` its flexible data if any; their indices are set later by
/// [`number_loads`].
pub(super) fn build_loads(
    p: &str,
    b: &BodySpec,
    flex: Option<&FlexBody>,
) -> Result<Vec<LoadPoint>, ModelError> {
    at_most(
        &format!("{p}.loads"),
        "load points",
        b.loads.len(),
        MAX_LOADS,
    )?;
    let mut out: Vec<LoadPoint> = Vec::with_capacity(b.loads.len());
    for (i, l) in b.loads.iter().enumerate() {
        let lp = format!("{p}.loads[{i}]");
        name_length(&format!("{lp}.name"), &l.name)?;
        check_name(&format!("{lp}.name"), &l.name)?;
        if RESERVED.contains(&l.name.as_str()) {
            return Err(err(
                format!("{lp}.name"),
                format!("expected a name other than the reserved \"{}\"", l.name),
            ));
        }
        if let Some(k) = out.iter().position(|o| o.name == l.name) {
            return Err(err(
                format!("{lp}.name"),
                format!(
                    "expected a load name unique on body \"{}\", found \"{}\" already used at {p}.loads[{k}]",
                    b.name, l.name
                ),
            ));
        }
        let site = load_site(&lp, b, l.node.as_deref(), l.position, flex)?;
        out.push(LoadPoint {
            name: l.name.clone(),
            index: 0,
            site,
            frame: l.frame,
        });
    }
    Ok(out)
}

/// A node (flexible body) or a position (rigid body), exactly one of them.
fn load_site(
    lp: &str,
    b: &BodySpec,
    node: Option<&str>,
    position: Option<[f64; 3]>,
    flex: Option<&FlexBody>,
) -> Result<LoadSite, ModelError> {
    match (flex, node, position) {
        (Some(f), Some(name), None) => f.node_index(name).map(LoadSite::Node).ok_or_else(|| {
            err(
                format!("{lp}.node"),
                format!(
                    "expected the name of a node of \"{}\", found \"{name}\"",
                    b.name
                ),
            )
        }),
        (Some(_), _, Some(_)) => Err(err(
            format!("{lp}.position"),
            format!(
                "expected a node (not a position) on the flexible body \"{}\"",
                b.name
            ),
        )),
        (Some(_), None, None) => Err(err(
            format!("{lp}.node"),
            format!(
                "expected the name of a node of the flexible body \"{}\", found none",
                b.name
            ),
        )),
        (None, Some(name), _) => Err(err(
            format!("{lp}.node"),
            format!(
                "expected no node on the rigid body \"{}\" (give a position), found \"{name}\"",
                b.name
            ),
        )),
        (None, None, Some(r)) => {
            check_finite(&format!("{lp}.position"), &r)?;
            Ok(LoadSite::Point(Vector3::from(r)))
        }
        (None, None, None) => Err(err(
            format!("{lp}.position"),
            format!(
                "expected a position [x, y, z] in the frame of the rigid body \"{}\", found none",
                b.name
            ),
        )),
    }
}

/// Numbers the load points of all bodies in body (tree) order: the index
/// into `Inputs::load_f` and `Inputs::load_t`.
pub(super) fn number_loads(bodies: &mut [Body]) -> Result<(), ModelError> {
    let mut n = 0;
    for b in bodies.iter_mut() {
        for l in b.loads.iter_mut() {
            l.index = n;
            n += 1;
        }
    }
    at_most("body[].loads", "load points in all", n, MAX_LOADS)
}
