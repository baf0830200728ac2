//! Motion profiles of prescribed hinge coordinates: `q(t)`, `u(t)`, `u̇(t)`
//! consistent with one another (docs/derivation.md eq. (7.9)–(7.11)).

use std::f64::consts::PI;

/// Position, rate and acceleration of a coordinate at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    pub q: f64,
    pub u: f64,
    pub a: f64,
}

/// Where a prescribed coordinate's motion comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// The rate is the input `<body>.joint.u_cmd[k]`, held between
    /// communication points (`u̇ = 0`; a jump is an impulse, eq. (7.8)).
    Input,
    /// `q = q0 + Ω τ`, eq. (7.9).
    ConstantRate { q0: f64, rate: f64 },
    /// The Kane–Ryan–Banerjee spin-up, eq. (7.10).
    SpinUp { q0: f64, rate: f64, ramp_time: f64 },
    /// A clamped cubic spline through `(t, q)` rows, eq. (7.11).
    Table(Spline),
}

impl Profile {
    /// The profile at `tau = t − t_start` (`t` for a table, whose times are
    /// absolute); `None` for [`Profile::Input`], which has no profile.
    pub fn at(&self, t: f64, tau: f64) -> Option<ProfilePoint> {
        match self {
            Profile::Input => None,
            Profile::ConstantRate { q0, rate } => Some(ProfilePoint {
                q: q0 + rate * tau,
                u: *rate,
                a: 0.0,
            }),
            Profile::SpinUp {
                q0,
                rate,
                ramp_time,
            } => {
                let p = spin_up(*rate, *ramp_time, tau);
                Some(ProfilePoint { q: q0 + p.q, ..p })
            }
            Profile::Table(s) => Some(s.at(t)),
        }
    }
}

/// Eq. (7.10): `θ = (Ωs/Ts)(t²/2 + (Ts/2π)²(cos(2πt/Ts) − 1))` for
/// `t < Ts`, `Ωs (t − Ts/2)` after; `θ̇ = (Ωs/Ts)(t − (Ts/2π) sin(2πt/Ts))`,
/// `θ̈ = (Ωs/Ts)(1 − cos(2πt/Ts))`. Before `t = 0` the hub is at rest.
pub fn spin_up(rate: f64, ramp_time: f64, t: f64) -> ProfilePoint {
    if t <= 0.0 {
        return ProfilePoint {
            q: 0.0,
            u: 0.0,
            a: 0.0,
        };
    }
    if t >= ramp_time {
        return ProfilePoint {
            q: rate * (t - 0.5 * ramp_time),
            u: rate,
            a: 0.0,
        };
    }
    let k = rate / ramp_time;
    let w = 2.0 * PI / ramp_time;
    let c = 1.0 / w;
    ProfilePoint {
        q: k * (0.5 * t * t + c * c * ((w * t).cos() - 1.0)),
        u: k * (t - c * (w * t).sin()),
        a: k * (1.0 - (w * t).cos()),
    }
}

/// A cubic spline with zero end slopes through knots `(t_i, q_i)`: `q` is
/// C² inside the table and held (u = u̇ = 0) outside it, eq. (7.11).
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    t: Vec<f64>,
    q: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl Spline {
    /// The spline through `rows` (at least two, strictly increasing times,
    /// checked by the caller).
    pub fn new(rows: &[[f64; 2]]) -> Spline {
        let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let q: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        let m = clamped_second_derivatives(&t, &q);
        Spline { t, q, m }
    }

    pub fn at(&self, x: f64) -> ProfilePoint {
        let n = self.t.len();
        if x <= self.t[0] || x >= self.t[n - 1] {
            let q = if x <= self.t[0] {
                self.q[0]
            } else {
                self.q[n - 1]
            };
            return ProfilePoint { q, u: 0.0, a: 0.0 };
        }
        let i = self
            .t
            .partition_point(|&ti| ti <= x)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.t[i + 1] - self.t[i];
        let (a, b) = ((self.t[i + 1] - x) / h, (x - self.t[i]) / h);
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (q0, q1) = (self.q[i], self.q[i + 1]);
        ProfilePoint {
            q: a * q0 + b * q1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0,
            u: (q1 - q0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0,
            a: a * m0 + b * m1,
        }
    }
}

/// Knot second derivatives of the cubic spline with `q'(t_0) = q'(t_n) = 0`
/// (the tridiagonal system solved by the Thomas algorithm).
fn clamped_second_derivatives(t: &[f64], q: &[f64]) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|i| (q[i + 1] - q[i]) / h[i]).collect();
    let (mut diag, mut upper, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut lower = vec![0.0; n];
    diag[0] = h[0] / 3.0;
    upper[0] = h[0] / 6.0;
    rhs[0] = slope[0];
    for i in 1..n - 1 {
        lower[i] = h[i - 1] / 6.0;
        diag[i] = (h[i - 1] + h[i]) / 3.0;
        upper[i] = h[i] / 6.0;
        rhs[i] = slope[i] - slope[i - 1];
    }
    lower[n - 1] = h[n - 2] / 6.0;
    diag[n - 1] = h[n - 2] / 3.0;
    rhs[n - 1] = -slope[n - 2];
    for i in 1..n {
        let w = lower[i] / diag[i - 1];
        diag[i] -= w * upper[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - upper[i] * m[i + 1]) / diag[i];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spin-up's rate and acceleration are the derivatives of its
    /// angle (central differences, h = 1e-5 s: error ~h² |θ'''| ≈ 1e-10),
    /// continuous at `Ts`.
    #[test]
    fn spin_up_is_consistent() {
        let (rate, ts) = (6.0, 15.0);
        for &t in &[0.3, 4.0, 7.5, 11.0, 14.9, 16.0, 30.0] {
            let h = 1e-5;
            let (p, m, c) = (
                spin_up(rate, ts, t + h),
                spin_up(rate, ts, t - h),
                spin_up(rate, ts, t),
            );
            assert!(((p.q - m.q) / (2.0 * h) - c.u).abs() < 1e-8, "u at {t}");
            assert!(((p.u - m.u) / (2.0 * h) - c.a).abs() < 1e-8, "a at {t}");
        }
        let (a, b) = (spin_up(rate, ts, ts - 1e-12), spin_up(rate, ts, ts + 1e-12));
        assert!((a.q - b.q).abs() < 1e-9 && (a.u - b.u).abs() < 1e-9);
    }

    /// The spline interpolates its knots, has zero end slopes and its `u`,
    /// `u̇` are the derivatives of `q` (central differences, h = 1e-6).
    #[test]
    fn spline_is_consistent() {
        let rows = [[0.0, 0.0], [1.0, 0.5], [2.5, -0.3], [4.0, 1.0]];
        let s = Spline::new(&rows);
        for r in &rows {
            assert!((s.at(r[0] + 1e-14).q - r[1]).abs() < 1e-12 || r[0] == 4.0);
        }
        assert!(s.at(1e-9).u.abs() < 1e-6 && s.at(4.0 - 1e-9).u.abs() < 1e-6);
        for &t in &[0.4, 1.3, 2.0, 3.3] {
            let h = 1e-6;
            let (p, m, c) = (s.at(t + h), s.at(t - h), s.at(t));
            assert!(((p.q - m.q) / (2.0 * h) - c.u).abs() < 1e-7, "u at {t}");
            assert!(((p.u - m.u) / (2.0 * h) - c.a).abs() < 1e-7, "a at {t}");
        }
    }
}
