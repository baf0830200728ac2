//! The one table of named variables (contract §2 names), built once from the
//! model. The CSV header of `simulate`, the FMU's value references and its
//! `modelDescription.xml` all come from it.

use crate::model::{Channel, JointKind, Model};
use crate::system::Inputs;

/// FMI causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Independent,
    Input,
    Output,
    Parameter,
}

/// What a variable is, with the indices needed to read or write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    Time,
    // Outputs (i, k count from 0 here; names count from 1).
    BodyPosition(usize, usize),
    BodyVelocity(usize, usize),
    BodyQuat(usize, usize),
    BodyOmega(usize, usize),
    JointQ(usize, usize),
    JointU(usize, usize),
    Gamma(usize),
    GammaDot(usize),
    Omega(usize),
    GimbalTorque(usize),
    WheelTorque(usize),
    SysH(usize),
    SysP(usize),
    SysT,
    SysV,
    SysE,
    SysWMotor,
    SysQuatNormDrift,
    /// Modal coordinate and rate of flexible body `j`, mode `m`.
    ModalEta(usize, usize),
    ModalEtaDot(usize, usize),
    /// Elastic displacement / rotation of sensor node `k` of body `j`,
    /// body frame, component `i`.
    NodeDisp(usize, usize, usize),
    NodeRot(usize, usize, usize),
    // Inputs.
    GimbalTorqueCmd(usize),
    WheelTorqueCmd(usize),
    GimbalRateCmd(usize),
    WheelSpeedCmd(usize),
    WheelAccelCmd(usize),
    /// Hinge actuator, by global speed index.
    JointTau(usize),
    ForceExt(usize, usize),
    TorqueExt(usize, usize),
}

/// One named variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub var: Var,
    pub causality: Causality,
    pub unit: &'static str,
    pub description: String,
}

/// All variables of a model, in a fixed order (value reference = index).
#[derive(Debug, Clone)]
pub struct VariableTable {
    pub variables: Vec<Variable>,
}

fn joint_units(kind: JointKind) -> (Vec<&'static str>, Vec<&'static str>, Vec<&'static str>) {
    // (coordinate units, speed units, actuator units)
    match kind {
        JointKind::Fixed => (vec![], vec![], vec![]),
        JointKind::Revolute => (vec!["rad"], vec!["rad/s"], vec!["N.m"]),
        JointKind::Prismatic => (vec!["m"], vec!["m/s"], vec!["N"]),
        JointKind::Cylindrical => (vec!["rad", "m"], vec!["rad/s", "m/s"], vec!["N.m", "N"]),
        JointKind::Universal => (
            vec!["rad", "rad"],
            vec!["rad/s", "rad/s"],
            vec!["N.m", "N.m"],
        ),
        JointKind::Planar => (
            vec!["m", "m", "rad"],
            vec!["m/s", "m/s", "rad/s"],
            vec!["N", "N", "N.m"],
        ),
        JointKind::Spherical => (vec!["1"; 4], vec!["rad/s"; 3], vec!["N.m"; 3]),
        JointKind::Free => (
            vec!["m", "m", "m", "1", "1", "1", "1"],
            vec!["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"],
            vec!["N", "N", "N", "N.m", "N.m", "N.m"],
        ),
    }
}

impl VariableTable {
    pub fn new(model: &Model) -> VariableTable {
        let mut v = Vec::new();
        let mut push = |name: String, var: Var, causality, unit, description: String| {
            v.push(Variable {
                name,
                var,
                causality,
                unit,
                description,
            })
        };
        push(
            "time".into(),
            Var::Time,
            Causality::Independent,
            "s",
            "Simulation time".into(),
        );
        let xyz = ["x", "y", "z"];
        for (j, b) in model.bodies.iter().enumerate() {
            let n = &b.name;
            for i in 0..3 {
                push(
                    format!("{n}.r[{}]", i + 1),
                    Var::BodyPosition(j, i),
                    Causality::Output,
                    "m",
                    format!("Position of the origin of {n}, inertial {}", xyz[i]),
                );
            }
            for i in 0..3 {
                push(
                    format!("{n}.v[{}]", i + 1),
                    Var::BodyVelocity(j, i),
                    Causality::Output,
                    "m/s",
                    format!("Velocity of the origin of {n}, inertial {}", xyz[i]),
                );
            }
            for i in 0..4 {
                push(
                    format!("{n}.quat[{}]", i + 1),
                    Var::BodyQuat(j, i),
                    Causality::Output,
                    "1",
                    format!("Attitude quaternion of {n} (scalar first, body to inertial), q{i}"),
                );
            }
            for i in 0..3 {
                push(
                    format!("{n}.omega[{}]", i + 1),
                    Var::BodyOmega(j, i),
                    Causality::Output,
                    "rad/s",
                    format!("Angular velocity of {n}, body-frame {}", xyz[i]),
                );
            }
            let (qu, uu, _) = joint_units(b.joint.kind);
            for k in 0..b.joint.nq {
                push(
                    format!("{n}.joint.q[{}]", k + 1),
                    Var::JointQ(j, k),
                    Causality::Output,
                    qu[k],
                    format!(
                        "Coordinate {} of the {} hinge of {n}",
                        k + 1,
                        format!("{:?}", b.joint.kind).to_lowercase()
                    ),
                );
            }
            for k in 0..b.joint.nu {
                push(
                    format!("{n}.joint.u[{}]", k + 1),
                    Var::JointU(j, k),
                    Causality::Output,
                    uu[k],
                    format!(
                        "Speed {} of the {} hinge of {n}",
                        k + 1,
                        format!("{:?}", b.joint.kind).to_lowercase()
                    ),
                );
            }
            if let Some(f) = &b.flex {
                for m in 0..f.n_modes {
                    push(
                        format!("{n}.eta[{}]", m + 1),
                        Var::ModalEta(j, m),
                        Causality::Output,
                        "1",
                        format!("Modal coordinate {} of {n}", m + 1),
                    );
                }
                for m in 0..f.n_modes {
                    push(
                        format!("{n}.eta_dot[{}]", m + 1),
                        Var::ModalEtaDot(j, m),
                        Causality::Output,
                        "1/s",
                        format!("Modal rate {} of {n}", m + 1),
                    );
                }
                for &k in &f.sensors {
                    let node = &f.nodes[k].name;
                    for i in 0..3 {
                        push(
                            format!("{n}.{node}.disp[{}]", i + 1),
                            Var::NodeDisp(j, k, i),
                            Causality::Output,
                            "m",
                            format!(
                                "Elastic displacement of node {node} of {n}, body-frame {}",
                                xyz[i]
                            ),
                        );
                    }
                    for i in 0..3 {
                        push(
                            format!("{n}.{node}.rot[{}]", i + 1),
                            Var::NodeRot(j, k, i),
                            Causality::Output,
                            "rad",
                            format!(
                                "Elastic rotation of node {node} of {n}, body-frame {}",
                                xyz[i]
                            ),
                        );
                    }
                }
            }
        }
        for (i, d) in model.devices.iter().enumerate() {
            let n = &d.name;
            push(
                format!("{n}.gamma"),
                Var::Gamma(i),
                Causality::Output,
                "rad",
                format!("Gimbal angle of {n}"),
            );
            push(
                format!("{n}.gamma_dot"),
                Var::GammaDot(i),
                Causality::Output,
                "rad/s",
                format!("Gimbal rate of {n}"),
            );
            push(
                format!("{n}.Omega"),
                Var::Omega(i),
                Causality::Output,
                "rad/s",
                format!("Wheel spin rate of {n} relative to its gimbal"),
            );
            let how = |c: Channel| {
                if c.is_kinematic() {
                    "required"
                } else {
                    "applied"
                }
            };
            push(
                format!("{n}.u_g"),
                Var::GimbalTorque(i),
                Causality::Output,
                "N.m",
                format!("Gimbal motor torque of {n} ({})", how(d.gimbal)),
            );
            push(
                format!("{n}.u_s"),
                Var::WheelTorque(i),
                Causality::Output,
                "N.m",
                format!("Wheel motor torque of {n} ({})", how(d.wheel)),
            );
        }
        for i in 0..3 {
            push(
                format!("system.H[{}]", i + 1),
                Var::SysH(i),
                Causality::Output,
                "N.m.s",
                format!(
                    "Total angular momentum about the system centre of mass, inertial {}",
                    xyz[i]
                ),
            );
        }
        for i in 0..3 {
            push(
                format!("system.p[{}]", i + 1),
                Var::SysP(i),
                Causality::Output,
                "N.s",
                format!("Total linear momentum, inertial {}", xyz[i]),
            );
        }
        push(
            "system.T".into(),
            Var::SysT,
            Causality::Output,
            "J",
            "Kinetic energy".into(),
        );
        push(
            "system.V".into(),
            Var::SysV,
            Causality::Output,
            "J",
            "Potential energy (hinge springs, gravity)".into(),
        );
        push(
            "system.E".into(),
            Var::SysE,
            Causality::Output,
            "J",
            "Total mechanical energy T + V".into(),
        );
        push(
            "system.W_motor".into(),
            Var::SysWMotor,
            Causality::Output,
            "J",
            "Work done by all VSCMG motors since the start".into(),
        );
        push(
            "system.quat_norm_drift".into(),
            Var::SysQuatNormDrift,
            Causality::Output,
            "1",
            "Largest deviation of a hinge quaternion norm from 1 before renormalisation".into(),
        );

        // Inputs.
        for (i, d) in model.devices.iter().enumerate() {
            let n = &d.name;
            match d.gimbal {
                Channel::Torque => push(
                    format!("{n}.u_g_cmd"),
                    Var::GimbalTorqueCmd(i),
                    Causality::Input,
                    "N.m",
                    format!("Gimbal motor torque command of {n}"),
                ),
                Channel::Servo | Channel::Prescribed => push(
                    format!("{n}.gamma_dot_cmd"),
                    Var::GimbalRateCmd(i),
                    Causality::Input,
                    "rad/s",
                    format!("Gimbal rate command of {n}"),
                ),
                Channel::Locked => {}
            }
            match d.wheel {
                Channel::Torque => push(
                    format!("{n}.u_s_cmd"),
                    Var::WheelTorqueCmd(i),
                    Causality::Input,
                    "N.m",
                    format!("Wheel motor torque command of {n}"),
                ),
                Channel::Servo => push(
                    format!("{n}.Omega_cmd"),
                    Var::WheelSpeedCmd(i),
                    Causality::Input,
                    "rad/s",
                    format!("Wheel speed command of {n}"),
                ),
                Channel::Prescribed => push(
                    format!("{n}.Omega_dot_cmd"),
                    Var::WheelAccelCmd(i),
                    Causality::Input,
                    "rad/s2",
                    format!("Wheel acceleration command of {n}"),
                ),
                Channel::Locked => {}
            }
        }
        for (j, b) in model.bodies.iter().enumerate() {
            let n = &b.name;
            if b.joint.actuated {
                let (_, _, au) = joint_units(b.joint.kind);
                for k in 0..b.joint.nu {
                    push(
                        format!("{n}.joint.tau[{}]", k + 1),
                        Var::JointTau(b.u_offset + k),
                        Causality::Input,
                        au[k],
                        format!(
                            "Actuator force/torque on speed {} of the hinge of {n}",
                            k + 1
                        ),
                    );
                }
            }
            if b.external_load {
                for i in 0..3 {
                    push(
                        format!("{n}.F_ext[{}]", i + 1),
                        Var::ForceExt(j, i),
                        Causality::Input,
                        "N",
                        format!("External force at the origin of {n}, body-frame {}", xyz[i]),
                    );
                }
                for i in 0..3 {
                    push(
                        format!("{n}.T_ext[{}]", i + 1),
                        Var::TorqueExt(j, i),
                        Causality::Input,
                        "N.m",
                        format!("External torque on {n}, body-frame {}", xyz[i]),
                    );
                }
            }
        }
        VariableTable { variables: v }
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    pub fn outputs(&self) -> impl Iterator<Item = (usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
    }

    pub fn inputs(&self) -> impl Iterator<Item = (usize, &Variable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Input)
    }
}

/// Reads an input; `None` for a variable that is not an input.
pub fn read_input(inp: &Inputs, var: Var) -> Option<f64> {
    Some(match var {
        Var::GimbalTorqueCmd(i) => inp.u_g_cmd[i],
        Var::WheelTorqueCmd(i) => inp.u_s_cmd[i],
        Var::GimbalRateCmd(i) => inp.gamma_dot_cmd[i],
        Var::WheelSpeedCmd(i) => inp.omega_cmd[i],
        Var::WheelAccelCmd(i) => inp.omega_dot_cmd[i],
        Var::JointTau(k) => inp.tau[k],
        Var::ForceExt(j, i) => inp.f_ext[j][i],
        Var::TorqueExt(j, i) => inp.t_ext[j][i],
        _ => return None,
    })
}

/// Writes an input. Returns `false` for a variable that is not an input.
/// (`Simulation::set_input` writes through this and marks the change.)
pub fn write_input(inp: &mut Inputs, var: Var, value: f64) -> bool {
    match var {
        Var::GimbalTorqueCmd(i) => inp.u_g_cmd[i] = value,
        Var::WheelTorqueCmd(i) => inp.u_s_cmd[i] = value,
        Var::GimbalRateCmd(i) => inp.gamma_dot_cmd[i] = value,
        Var::WheelSpeedCmd(i) => inp.omega_cmd[i] = value,
        Var::WheelAccelCmd(i) => inp.omega_dot_cmd[i] = value,
        Var::JointTau(k) => inp.tau[k] = value,
        Var::ForceExt(j, i) => inp.f_ext[j][i] = value,
        Var::TorqueExt(j, i) => inp.t_ext[j][i] = value,
        _ => return false,
    }
    true
}
