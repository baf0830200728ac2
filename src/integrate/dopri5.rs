//! Dormand–Prince 5(4) with local extrapolation (Hairer, Nørsett and
//! Wanner, *Solving ODEs I*, §II.4–§II.6) and the fourth-order dense output
//! of Shampine (1986) (docs/solvers.md §2, eq. (S2)).

pub use super::adaptive::Tolerances;
use super::adaptive::{Adaptive, Pair};
use super::tableau::{Row, Tableau};
use super::weights::ErrorWeights;

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const B: Row = &[
    (0, 35.0 / 384.0),
    (2, 500.0 / 1113.0),
    (3, 125.0 / 192.0),
    (4, -2187.0 / 6784.0),
    (5, 11.0 / 84.0),
];
const A: [Row; 7] = [
    &[],
    &[(0, 1.0 / 5.0)],
    &[(0, 3.0 / 40.0), (1, 9.0 / 40.0)],
    &[(0, 44.0 / 45.0), (1, -56.0 / 15.0), (2, 32.0 / 9.0)],
    &[
        (0, 19372.0 / 6561.0),
        (1, -25360.0 / 2187.0),
        (2, 64448.0 / 6561.0),
        (3, -212.0 / 729.0),
    ],
    &[
        (0, 9017.0 / 3168.0),
        (1, -355.0 / 33.0),
        (2, 46732.0 / 5247.0),
        (3, 49.0 / 176.0),
        (4, -5103.0 / 18656.0),
    ],
    B,
];
/// Error weights `b − b̂` (fifth- minus fourth-order solution).
pub const E: Row = &[
    (0, 71.0 / 57600.0),
    (2, -71.0 / 16695.0),
    (3, 71.0 / 1920.0),
    (4, -17253.0 / 339200.0),
    (5, 22.0 / 525.0),
    (6, -1.0 / 40.0),
];
/// Shampine's dense-output weights.
const D: Row = &[
    (0, -12715105075.0 / 11282082432.0),
    (2, 87487479700.0 / 32700410799.0),
    (3, -10690763975.0 / 1880347072.0),
    (4, 701980252875.0 / 199316789632.0),
    (5, -1453857185.0 / 822651844.0),
    (6, 69997945.0 / 29380423.0),
];

/// The coefficients of DOPRI5.
#[derive(Debug, Clone, Copy)]
pub struct Dopri5Pair;

impl Pair for Dopri5Pair {
    const TABLEAU: Tableau = Tableau { c: &C, a: &A, b: B };
    const MAIN: usize = 7;
    const FSAL: usize = 6;
    const EXPONENT_DENOMINATOR: f64 = 5.0;
    const FACTOR_RANGE: (f64, f64) = (0.2, 10.0);
    const DENSE_TERMS: usize = 5;

    fn error(
        w: &ErrorWeights,
        tol: &Tolerances,
        h: f64,
        y: &[f64],
        y_new: &[f64],
        k: &[Vec<f64>],
        _dir: &[f64],
        e: &mut [f64],
        _e2: &mut [f64],
    ) -> f64 {
        super::tableau::combination(E, k, e);
        w.norm(tol.rtol, tol.atol, y, y_new, h, e)
    }

    /// `r0 = y, r1 = y_new − y, r2 = h k1 − r1, r3 = r1 − h k7 − r2,
    /// r4 = h Σ d_j k_j`, eq. (S2).
    fn dense_coefficients(h: f64, y: &[f64], y_new: &[f64], k: &[Vec<f64>], r: &mut [Vec<f64>]) {
        for i in 0..y.len() {
            let dy = y_new[i] - y[i];
            let bspl = h * k[0][i] - dy;
            r[0][i] = y[i];
            r[1][i] = dy;
            r[2][i] = bspl;
            r[3][i] = dy - h * k[6][i] - bspl;
            r[4][i] = h * D.iter().map(|&(j, d)| d * k[j][i]).sum::<f64>();
        }
    }

    /// `y(θ) = r0 + θ (r1 + (1−θ)(r2 + θ (r3 + (1−θ) r4)))`, eq. (S2).
    fn interpolate(theta: f64, r: &[Vec<f64>], out: &mut [f64]) {
        let s1 = 1.0 - theta;
        for i in 0..out.len() {
            out[i] =
                r[0][i] + theta * (r[1][i] + s1 * (r[2][i] + theta * (r[3][i] + s1 * r[4][i])));
        }
    }
}

/// Adaptive Dormand–Prince 5(4).
pub type Dopri5 = Adaptive<Dopri5Pair>;
