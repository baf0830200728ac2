//! The error norm of the adaptive pairs, weighted per state group
//! (docs/solvers.md §3, eq. (S4)–(S5)).
//!
//! Component `i` of a step's error estimate `e_i` is measured against
//! `sc_i = atol + rtol · max(|y_i|, |y_new,i|, r_g)`, where `r_g` is the
//! reference magnitude of the component's group: 1 for the coordinates
//! measured in radians or metres (attitude quaternions, hinge coordinates,
//! gimbal angles), so that `rtol` is the error allowed per radian however
//! small the angle; 0 for rates, wheel speeds and modal coordinates, which
//! are controlled relative to their size, down to `atol`. Wheel angles θ
//! of imbalanced wheels grow without bound (300 rad per second at 3000
//! rpm) while their error is a phase: they are held to `rtol` radians
//! whatever their size, `sc_i = atol + rtol` (S4a). The motor-work
//! monitor is not controlled (it does not feed back into the motion). The
//! norm is the largest weighted component, so a tolerance bounds every
//! component's local error, not an average over the state.

/// The groups of the state vector, each with its reference magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateGroup {
    /// Components of a unit quaternion (a free or spherical hinge).
    Attitude,
    /// Other hinge coordinates: angles [rad] and translations [m].
    HingeCoordinate,
    /// Hinge speeds [rad/s, m/s].
    Rate,
    /// Modal coordinates and their rates.
    Modal,
    /// Gimbal angles [rad].
    GimbalAngle,
    /// Gimbal rates [rad/s].
    GimbalRate,
    /// Wheel speeds relative to their gimbal [rad/s].
    WheelSpeed,
    /// Wheel angles of imbalanced wheels [rad], absolute (eq. (S4a)).
    WheelAngle,
    /// The motor-work monitor [J] (not controlled).
    MotorWork,
}

impl StateGroup {
    /// `r_g` of eq. (S4); `None` for a group outside the error control.
    pub fn reference(self) -> Option<f64> {
        match self {
            StateGroup::Attitude
            | StateGroup::HingeCoordinate
            | StateGroup::GimbalAngle
            | StateGroup::WheelAngle => Some(1.0),
            StateGroup::Rate
            | StateGroup::Modal
            | StateGroup::GimbalRate
            | StateGroup::WheelSpeed => Some(0.0),
            StateGroup::MotorWork => None,
        }
    }

    /// Whether the component's own size enters `sc_i` (eq. (S4)); not for
    /// the wheel angles, held to an absolute phase (eq. (S4a)).
    pub fn follows_size(self) -> bool {
        self != StateGroup::WheelAngle
    }
}

/// Per-component reference magnitudes of eq. (S4).
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorWeights {
    /// `r_g` of each component; negative for an uncontrolled one.
    reference: Vec<f64>,
    /// 1 where the component's size enters `sc_i`, 0 for an absolute one
    /// (eq. (S4a)); a factor, so that the others' arithmetic is unchanged.
    size_factor: Vec<f64>,
}

impl ErrorWeights {
    /// Every component relative to its size, as eq. (9.2) of
    /// docs/derivation.md §9 (`r_g = 0`).
    pub fn uniform(n: usize) -> Self {
        ErrorWeights {
            reference: vec![0.0; n],
            size_factor: vec![1.0; n],
        }
    }

    /// The weights of a state whose component `i` is in `groups[i]`.
    pub fn of_groups(groups: &[StateGroup]) -> Self {
        ErrorWeights {
            reference: groups
                .iter()
                .map(|g| g.reference().unwrap_or(-1.0))
                .collect(),
            size_factor: groups
                .iter()
                .map(|g| if g.follows_size() { 1.0 } else { 0.0 })
                .collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.reference.len()
    }

    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// `sc_i` of eq. (S4) into `sc`, infinite for an uncontrolled
    /// component (so that `|e_i| / sc_i` is 0 and drops out of the
    /// largest, as [`ErrorWeights::norm`] skips it).
    pub fn scales(&self, rtol: f64, atol: f64, y: &[f64], y_new: &[f64], sc: &mut [f64]) {
        let n = sc.len();
        let (r, f, y, y_new) = (
            &self.reference[..n],
            &self.size_factor[..n],
            &y[..n],
            &y_new[..n],
        );
        for i in 0..n {
            sc[i] = if r[i] < 0.0 {
                f64::INFINITY
            } else {
                let size = f[i] * y[i].abs().max(y_new[i].abs());
                atol + rtol * size.max(r[i])
            };
        }
    }

    /// `max_i |h e_i| / sc_i`, eq. (S5), with `sc_i` of eq. (S4).
    pub fn norm(&self, rtol: f64, atol: f64, y: &[f64], y_new: &[f64], h: f64, e: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..e.len() {
            let r = self.reference[i];
            if r < 0.0 {
                continue;
            }
            let size = self.size_factor[i] * y[i].abs().max(y_new[i].abs());
            let sc = atol + rtol * size.max(r);
            worst = worst.max((h * e[i]).abs() / sc);
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wheel angle of 1000 rad with a step error of 1e-9 rad at
    /// `rtol = 1e-10`, `atol = 0`: held as an absolute phase (S4a) the step
    /// is rejected (norm 10); as a gimbal angle, relative to its size (S4),
    /// it would pass (norm 1e-2). Other groups' norms are unchanged by the
    /// size factor.
    #[test]
    fn wheel_angles_are_held_to_an_absolute_phase() {
        let (y, e) = ([1000.0], [1e-9]);
        let norm = |g| ErrorWeights::of_groups(&[g]).norm(1e-10, 0.0, &y, &y, 1.0, &e);
        assert!((norm(StateGroup::WheelAngle) - 10.0).abs() < 1e-12);
        assert!((norm(StateGroup::GimbalAngle) - 1e-2).abs() < 1e-15);
        assert_eq!(
            norm(StateGroup::Rate),
            ErrorWeights::uniform(1).norm(1e-10, 0.0, &y, &y, 1.0, &e)
        );
    }
}
