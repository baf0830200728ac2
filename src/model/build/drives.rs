//! Hinge drives: the `drive` field of `[body.joint]` resolved into one
//! [`HingeDrive`] per hinge speed (docs/model-format.md "Hinge drives",
//! docs/derivation.md §7.5).

use super::super::error::{err, ModelError};
use super::super::schema::{DriveSpecs, HingeDriveSpec, JointKind, JointSpec};
use super::profile::{Profile, Spline};
use super::{Body, Joint};

/// The servo law's constants, eq. (7.12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeServo {
    /// ω_bw [rad/s].
    pub bandwidth: f64,
    /// ζ.
    pub damping_ratio: f64,
    /// |τ| ≤ limit (`f64::INFINITY`: unlimited).
    pub limit: f64,
    /// m_eff [kg m² or kg]; `None` until the body is built (the default is
    /// the body's own inertia about the axis, or its mass).
    pub inertia: Option<f64>,
}

/// How one hinge coordinate is driven.
#[derive(Debug, Clone, PartialEq)]
pub enum HingeDrive {
    /// Spring, damper and the actuator input `<body>.joint.tau[k]`.
    Free,
    /// The coordinate follows a profile; the force it needs is an output.
    Prescribed(Profile),
    /// A PD servo with feed-forward tracks `q_cmd`, `u_cmd`, eq. (7.12).
    Servo(HingeServo),
}

impl HingeDrive {
    /// Whether the coordinate's acceleration is known (prescribed).
    pub fn is_prescribed(&self) -> bool {
        matches!(self, HingeDrive::Prescribed(_))
    }
}

/// The drives of the hinge at `path` (per speed); `q0`, `u0` of a profile
/// coordinate are checked against the profile at `t_start`.
pub(super) fn build_drives(
    path: &str,
    j: &JointSpec,
    nu: usize,
    q0: &[f64],
    u0: &[f64],
) -> Result<Vec<HingeDrive>, ModelError> {
    let specs: Vec<HingeDriveSpec> = match &j.drive {
        None => return Ok(vec![HingeDrive::Free; nu]),
        Some(DriveSpecs::One(d)) if nu == 1 => vec![d.clone()],
        Some(DriveSpecs::One(_)) => {
            return Err(err(
                format!("{path}.drive"),
                format!(
                "expected a list of {nu} drives (one per speed) for a {} hinge, found one table",
                j.kind.name()
            ),
            ))
        }
        Some(DriveSpecs::PerSpeed(v)) if v.len() == nu => v.clone(),
        Some(DriveSpecs::PerSpeed(v)) => {
            return Err(err(
                format!("{path}.drive"),
                format!(
                    "expected {nu} drives (one per speed) for a {} hinge, found {}",
                    j.kind.name(),
                    v.len()
                ),
            ))
        }
    };
    let one = nu == 1;
    specs
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let fp = if one {
                format!("{path}.drive")
            } else {
                format!("{path}.drive[{k}]")
            };
            let drive = build_drive(&fp, d)?;
            if drive != HingeDrive::Free && matches!(j.kind, JointKind::Spherical | JointKind::Free)
            {
                return Err(err(
                    format!("{fp}.mode"),
                    format!(
                        "expected \"free\" on a {} hinge (drives act on coordinates whose rate is the speed: revolute, prismatic, cylindrical, universal, planar), found \"{}\"",
                        j.kind.name(),
                        d.mode.as_deref().unwrap_or("free")
                    ),
                ));
            }
            Ok(with_initial_state(drive, q0[k]))
        })
        .collect::<Result<Vec<_>, _>>()
        .and_then(|drives| check_initial_rates(path, &drives, u0).map(|()| drives))
}

/// A constant-rate or spin-up profile starts at the coordinate's `q0`.
fn with_initial_state(d: HingeDrive, q0: f64) -> HingeDrive {
    match d {
        HingeDrive::Prescribed(Profile::ConstantRate { rate, .. }) => {
            HingeDrive::Prescribed(Profile::ConstantRate { q0, rate })
        }
        HingeDrive::Prescribed(Profile::SpinUp {
            rate, ramp_time, ..
        }) => HingeDrive::Prescribed(Profile::SpinUp {
            q0,
            rate,
            ramp_time,
        }),
        d => d,
    }
}

/// A profile coordinate starts on its profile: its `u0` must be the
/// profile's rate at `τ = 0` (a table starts at its own `q`, checked
/// against `q0` too).
fn check_initial_rates(path: &str, drives: &[HingeDrive], u0: &[f64]) -> Result<(), ModelError> {
    for (k, d) in drives.iter().enumerate() {
        let HingeDrive::Prescribed(p) = d else {
            continue;
        };
        if let Profile::ConstantRate { rate, .. } = p {
            if u0[k] != *rate {
                return Err(err(
                    format!("{path}.u0"),
                    format!(
                        "expected u0[{k}] = {rate} (the prescribed constant rate), found {}",
                        u0[k]
                    ),
                ));
            }
        }
        if matches!(p, Profile::SpinUp { .. }) && u0[k] != 0.0 {
            return Err(err(
                format!("{path}.u0"),
                format!(
                    "expected u0[{k}] = 0 (a spin-up starts at rest), found {}",
                    u0[k]
                ),
            ));
        }
    }
    Ok(())
}

fn positive(fp: &str, name: &str, v: Option<f64>) -> Result<f64, ModelError> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(err(
            format!("{fp}.{name}"),
            format!("expected a finite value > 0, found {x}"),
        )),
        None => Err(err(format!("{fp}.{name}"), "expected a value, found none")),
    }
}

fn finite(fp: &str, name: &str, v: Option<f64>) -> Result<f64, ModelError> {
    match v {
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => Err(err(
            format!("{fp}.{name}"),
            format!("expected a finite value, found {x}"),
        )),
        None => Err(err(format!("{fp}.{name}"), "expected a value, found none")),
    }
}

/// Fields that only some modes or profiles read: an error when given
/// where they are not read.
fn unused(fp: &str, d: &HingeDriveSpec, allowed: &[&str], what: &str) -> Result<(), ModelError> {
    let given = [
        ("profile", d.profile.is_some()),
        ("rate", d.rate.is_some()),
        ("ramp_time", d.ramp_time.is_some()),
        ("table", d.table.is_some()),
        ("file", d.file.is_some()),
        ("bandwidth", d.bandwidth.is_some()),
        ("damping_ratio", d.damping_ratio.is_some()),
        ("limit", d.limit.is_some()),
        ("inertia", d.inertia.is_some()),
    ];
    match given.iter().find(|(n, g)| *g && !allowed.contains(n)) {
        Some((n, _)) => Err(err(
            format!("{fp}.{n}"),
            format!("expected no {n} for {what}, found one"),
        )),
        None => Ok(()),
    }
}

fn build_drive(fp: &str, d: &HingeDriveSpec) -> Result<HingeDrive, ModelError> {
    match d.mode.as_deref().unwrap_or("free") {
        "free" => {
            unused(fp, d, &[], "a free drive")?;
            Ok(HingeDrive::Free)
        }
        "prescribed" => build_profile(fp, d).map(HingeDrive::Prescribed),
        "servo" => {
            unused(
                fp,
                d,
                &["bandwidth", "damping_ratio", "limit", "inertia"],
                "a servo",
            )?;
            let damping_ratio = match d.damping_ratio {
                None => 1.0,
                v => positive(fp, "damping_ratio", v)?,
            };
            let limit = match d.limit {
                None => f64::INFINITY,
                v => positive(fp, "limit", v)?,
            };
            let inertia = match d.inertia {
                None => None,
                v => Some(positive(fp, "inertia", v)?),
            };
            Ok(HingeDrive::Servo(HingeServo {
                bandwidth: positive(fp, "bandwidth", d.bandwidth)?,
                damping_ratio,
                limit,
                inertia,
            }))
        }
        m => Err(err(
            format!("{fp}.mode"),
            format!("expected \"free\", \"prescribed\" or \"servo\", found \"{m}\""),
        )),
    }
}

fn build_profile(fp: &str, d: &HingeDriveSpec) -> Result<Profile, ModelError> {
    match d.profile.as_deref() {
        Some("input") => {
            unused(fp, d, &["profile"], "the input profile")?;
            Ok(Profile::Input)
        }
        Some("constant_rate") => {
            unused(fp, d, &["profile", "rate"], "a constant-rate profile")?;
            Ok(Profile::ConstantRate {
                q0: 0.0,
                rate: finite(fp, "rate", d.rate)?,
            })
        }
        Some("spin_up") => {
            unused(fp, d, &["profile", "rate", "ramp_time"], "a spin-up profile")?;
            Ok(Profile::SpinUp {
                q0: 0.0,
                rate: finite(fp, "rate", d.rate)?,
                ramp_time: positive(fp, "ramp_time", d.ramp_time)?,
            })
        }
        Some("table") => {
            unused(fp, d, &["profile", "table", "file"], "a table profile")?;
let rows = d.table.as_ref().ok_or_else(|| match d.file {
                Some(_) => err(
                    format!("{fp}.file"),
                    "expected the file to be read with the model file (Model::from_file), found it unread",
                ),
                None => err(format!("{fp}.table"), "expected rows [t, q] (or a file), found none"),
            })?;
            check_table(&format!("{fp}.table"), rows)?;
            Ok(Profile::Table(Spline::new(rows)))
        }
        Some(p) => Err(err(
            format!("{fp}.profile"),
            format!("expected \"input\", \"constant_rate\", \"spin_up\" or \"table\", found \"{p}\""),
        )),
        None => Err(err(
            format!("{fp}.profile"),
            "expected a profile (\"input\", \"constant_rate\", \"spin_up\" or \"table\") for a prescribed drive, found none",
        )),
    }
}

/// At least two finite rows with strictly increasing times.
pub(crate) fn check_table(fp: &str, rows: &[[f64; 2]]) -> Result<(), ModelError> {
    if rows.len() < 2 {
        return Err(err(
            fp,
            format!("expected at least 2 rows [t, q], found {}", rows.len()),
        ));
    }
    if let Some(i) = rows
        .iter()
        .position(|r| !r[0].is_finite() || !r[1].is_finite())
    {
        return Err(err(
            fp,
            format!("expected finite values, found {:?} in row {i}", rows[i]),
        ));
    }
    if let Some(i) = rows.windows(2).position(|w| w[1][0] <= w[0][0]) {
        return Err(err(
            fp,
            format!(
                "expected strictly increasing times, found {} after {} (row {})",
                rows[i + 1][0],
                rows[i][0],
                i + 1
            ),
        ));
    }
    Ok(())
}

/// The default servo inertia of each servo coordinate of `body`: the
/// body's own inertia about the hinge axis through `F_j` (a rotation) or
/// its mass (a translation), at the initial coordinates — the least inertia the
/// drive moves, so the closed loop is at least as fast as its bandwidth.
pub(super) fn default_servo_inertias(path: &str, body: &mut Body) -> Result<(), ModelError> {
    let (m, c, i_c) = (body.mass, body.r_CB_B, body.I_C_B);
    let jt: &mut Joint = &mut body.joint;
    debug_assert_eq!(jt.drives.len(), jt.nu);
    let r = c - jt.r_FB_B;
    let i_f = i_c + (nalgebra::Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m;
    if !jt.drives.iter().any(|d| matches!(d, HingeDrive::Servo(_))) {
        return Ok(());
    }
    let mut motion = crate::hinge::HingeMotion::default();
    let zeros = [0.0; crate::hinge::MAX_HINGE_SPEEDS];
    crate::hinge::hinge_motion(jt, &jt.q0, &zeros[..jt.nu], &mut motion);
    for k in 0..jt.nu {
        let w = jt.C_B_F * motion.h_omega_F[k];
        let inertia = if w.norm() > 0.5 { w.dot(&(i_f * w)) } else { m };
        if let HingeDrive::Servo(s) = &mut jt.drives[k] {
            if s.inertia.is_none() {
                if inertia.is_nan() || inertia <= 0.0 {
                    let fp = if jt.nu == 1 {
                        format!("{path}.drive")
                    } else {
                        format!("{path}.drive[{k}]")
                    };
                    return Err(err(
                        format!("{fp}.inertia"),
                        "expected an inertia (the body has none about the axis to default to), found none",
                    ));
                }
                s.inertia = Some(inertia);
            }
        }
    }
    Ok(())
}

/// A table coordinate starts on its table: `q0`, `u0` are the table's at
/// `t_start` (docs/model-format.md "Hinge drives").
pub(super) fn start_on_tables(joint: &mut Joint, t_start: f64) {
    for k in 0..joint.nu {
        if let HingeDrive::Prescribed(Profile::Table(s)) = &joint.drives[k] {
            let p = s.at(t_start);
            joint.q0[k] = p.q;
            joint.u0[k] = p.u;
        }
    }
}
