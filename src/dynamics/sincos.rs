//! `sin` and `cos` of one angle together, inlined, for the gimbal angles
//! of the rigid cluster's derivative (docs/derivation.md (15.3)): the
//! argument reduction by `π/2` of FreeBSD's `e_rem_pio2.c` (Cody–Waite,
//! `π/2` in three 33-bit parts, good to 118 bits before the third part)
//! and its minimax kernels `k_sin.c`, `k_cos.c` on `[−π/4, π/4]` (each
//! under one ulp; fdlibm, © Sun Microsystems, freely redistributable).
//! Angles from `2^19 π/2` up, and non-finite ones, take libm's
//! `f64::sin_cos`. `tests::within_one_ulp_of_libm` bounds the error
//! against libm over the angles a gimbal reaches.

// The coefficients keep fdlibm's digits.
#![allow(clippy::excessive_precision)]

/// 2/π (fdlibm's `invpio2`, 6.36619772367581382433e-01, the same double).
const INVPIO2: f64 = core::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.57079632673412561417e+00;
const PIO2_1T: f64 = 6.07710050650619224932e-11;
const PIO2_2: f64 = 6.07710050630396597660e-11;
const PIO2_2T: f64 = 2.02226624879595063154e-21;
const PIO2_3: f64 = 2.02226624871116645580e-21;
const PIO2_3T: f64 = 8.47842766036889956997e-32;

const S1: f64 = -1.66666666666666324348e-01;
const S2: f64 = 8.33333333332248946124e-03;
const S3: f64 = -1.98412698298579493134e-04;
const S4: f64 = 2.75573137070700676789e-06;
const S5: f64 = -2.50507602534068634195e-08;
const S6: f64 = 1.58969099521155010221e-10;

const C1: f64 = 4.16666666666666019037e-02;
const C2: f64 = -1.38888888888741095749e-03;
const C3: f64 = 2.48015872894767294178e-05;
const C4: f64 = -2.75573143513906633035e-07;
const C5: f64 = 2.08757232129817482790e-09;
const C6: f64 = -1.13596475577881948265e-11;

/// `sin(x + y)` for `|x + y| ≤ π/4`, `y` the tail of the reduced angle
/// (fdlibm `__kernel_sin`; its `iy = 0` form without a tail).
#[inline(always)]
fn k_sin(x: f64, y: Option<f64>) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    match y {
        None => x + v * (S1 + z * r),
        Some(y) => x - ((z * (0.5 * y - v * r) - y) - v * S1),
    }
}

/// `cos(x + y)` for `|x + y| ≤ π/4` (fdlibm `__kernel_cos`).
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// The exponent bits of `v`.
#[inline(always)]
fn exponent(v: f64) -> i64 {
    ((v.to_bits() >> 52) & 0x7ff) as i64
}

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= core::f64::consts::FRAC_PI_4 {
        return (k_sin(x, None), k_cos(x, 0.0));
    }
    // 2^19 π/2: |n| < 2^19, `n · PIO2_1` exact (33 + 20 bits).
    if ax.is_nan() || ax >= 823549.6654463343 {
        return x.sin_cos();
    }
    // n = rint(x · 2/π) by the 1.5 · 2^52 shift (|x · 2/π| < 2^20).
    const SHIFT: f64 = 6755399441055744.0;
    let f = (x * INVPIO2 + SHIFT) - SHIFT;
    let n = f as i64;
    let mut r = x - f * PIO2_1;
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let j = exponent(x);
    if j - exponent(y0) > 16 {
        // Cancellation: the second (and third) part of π/2.
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if j - exponent(y0) > 49 {
            let t = r;
            w = f * PIO2_3;
            r = t - w;
            w = f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    let (s, c) = (k_sin(y0, Some(y1)), k_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    /// Distance in ulps of `a` from `b` (the reference).
    /// (the spacing of the smaller magnitude's binade, so that an error
    /// across a power of two is not undercounted).
    fn ulps(a: f64, b: f64) -> f64 {
        let m = a.abs().min(b.abs());
        let ulp = f64::from_bits(m.to_bits() + 1) - m;
        ((a - b) / ulp).abs()
    }

    /// The largest error against libm's `sin_cos` (itself within an ulp,
    /// correctly rounded in nearly all cases) over the angles a gimbal
    /// reaches: 2·10^6 random angles in |γ| ≤ 100 rad (the torqued bus's
    /// gimbals reach 1 rad in 20 s; 100 rad is a gimbal spinning at 5 rad/s
    /// for 20 s), the multiples of π/4 (the branch points of the reduction
    /// and the quadrants) and their neighbours, and near the zeros of sin
    /// and cos (the cancellation of the reduction). Bound: 1 ulp (measured:
    /// 1). Checked to fail: `S2` cut to 12 digits gives 7 ulp, `PIO2_2`
    /// cut to 14 digits 2·10^11 ulp, the second reduction round skipped
    /// 7·10^6 ulp, a wrong quadrant sign 10^16 ulp.
    #[test]
    fn within_one_ulp_of_libm() {
        let mut cases = vec![0.0, -0.0, 1e-300, -1e-300, 1e-8, 0.5, 1.0, 100.0];
        for k in -200..=200 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let mut v = a;
            for _ in 0..4 {
                cases.push(v);
                v = f64::from_bits(v.to_bits() + 1);
            }
            let mut v = a;
            for _ in 0..4 {
                cases.push(v);
                v = f64::from_bits(v.to_bits().wrapping_sub(1));
            }
        }
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..2_000_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            cases.push(((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 200.0);
        }
        let mut worst: f64 = 0.0;
        for v in cases {
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            for (a, b) in [(s, s0), (c, c0)] {
                if b == 0.0 {
                    assert!(a.abs() < 1e-300, "{v}: {a} against 0");
                    continue;
                }
                worst = worst.max(ulps(a, b));
            }
        }
        eprintln!("sin_cos: largest error against libm {worst} ulp");
        assert!(worst <= 1.0, "{worst} ulp");
    }

    /// Past the reduction's range, and for non-finite angles, libm's values.
    #[test]
    fn large_and_non_finite_angles_are_libm() {
        for v in [1e6, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(v);
            let (s0, c0) = v.sin_cos();
            assert!(s.to_bits() == s0.to_bits() || (s.is_nan() && s0.is_nan()));
            assert!(c.to_bits() == c0.to_bits() || (c.is_nan() && c0.is_nan()));
        }
    }
}
