//! The text of an `f64` that `format!("{v}")` writes — the shortest
//! decimal that parses back to `v`, in positional notation (never an
//! exponent), `-0` for negative zero — made from the shortest digits of the
//! `zmij` crate (Schubfach), about ten times faster than `core::fmt`'s
//! Grisu/Dragon path, which was 7 % of a `gyroflex simulate` run of the
//! torqued bus (docs/solvers.md §7).
//!
//! Both algorithms give the shortest digit string that round-trips, the
//! closest to `v` when several of that length do, so the digits are the
//! same (but for ties, see [`push_f64`]); only the layout (`zmij` writes
//! `1e-7`, `1.0`) is redone here.
//! Test: `tests::same_text_as_display` compares the two on 10^6 random bit
//! patterns, 2·10^6 values of the fast path's range and the edge cases.

/// Appends the text of `format!("{v}")` to `out`.
///
/// Where two shortest candidates are equally close to `v`, `core::fmt`
/// takes the even last digit and `zmij` the upper one
/// (`1.54972076416015625e-6` prints as `…562` and `…563`). A tie needs
/// the exact decimal expansion of `v` to be one digit longer than the
/// shortest, so at most 18 significant digits ([`may_tie`]); such values
/// (rare: `c 2^q` with a small odd `c`, like 0.5) take the `core::fmt`
/// path, as do non-finite ones and those from 2^53 up.
pub fn push_f64(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    // The common case, 1e-4 ≤ |v| < 2^53 without a possible tie: zmij
    // writes these positionally (its fixed layout spans 1e-5 ≤ |v| <
    // 1e16), as `format!` does, but for the `.0` of an integer, so its
    // text is appended as it is. A tie needs `point − q ≤ 18` ([`may_tie`])
    // with `point ≥ −3` here: impossible for `q < −21` (most values, whose
    // mantissa has bits down to 2^-50 and beyond) and for `q ≥ 0`.
    let a = v.abs();
    if (1e-4..9007199254740992.0).contains(&a) {
        let q = binary_exponent(v);
        if !(-21..0).contains(&q) {
            let mut buf = zmij::Buffer::new();
            let s = buf.format_finite(v);
            out.push_str(s.strip_suffix(".0").unwrap_or(s));
            return;
        }
    }
    if !v.is_finite() || a >= 9007199254740992.0 {
        let _ = write!(out, "{v}");
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    // zmij writes `d+[.d+][e[-]d+]`: the integer digits, the fraction
    // digits, the exponent; value = 0.d1 d2 … × 10^point with the digits
    // of both parts, leading zeros dropped (each one after the point moves
    // the point left).
    let run = |from: usize| from + s[from..].iter().take_while(|c| c.is_ascii_digit()).count();
    let int_end = run(0);
    let (frac_start, frac_end) = match s.get(int_end) {
        Some(b'.') => (int_end + 1, run(int_end + 1)),
        _ => (int_end, int_end),
    };
    let exp = match s.get(frac_end) {
        Some(b'e' | b'E') => parse_exponent(&s[frac_end + 1..]),
        _ => 0,
    };
    let int = &s[..int_end];
    let int = &int[int.iter().take_while(|&&c| c == b'0').count()..];
    let mut frac = &s[frac_start..frac_end];
    let mut point = exp + int.len() as i32;
    if int.is_empty() {
        let zeros = frac.iter().take_while(|&&c| c == b'0').count();
        frac = &frac[zeros..];
        point -= zeros as i32;
    }
    let mut digits = [0u8; 32];
    let mut n = int.len() + frac.len();
    if n > digits.len() {
        let _ = write!(out, "{v}");
        return;
    }
    digits[..int.len()].copy_from_slice(int);
    digits[int.len()..n].copy_from_slice(frac);
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if n > 0 && may_tie(v, point) {
        let _ = write!(out, "{v}");
        return;
    }
    // The text is laid out in a buffer filled with '0' beforehand, so the
    // zeros of the positional notation cost nothing, and appended at once:
    // "-0." + 40 zeros + 17 digits at most here; smaller values (below
    // 1e-40, up to 323 zeros) take the `core::fmt` path.
    if point < -40 {
        let _ = write!(out, "{v}");
        return;
    }
    let mut text = [b'0'; 64];
    let mut i = 0;
    if neg {
        text[0] = b'-';
        i = 1;
    }
    if n == 0 {
        i += 1;
    } else if point <= 0 {
        text[i + 1] = b'.';
        i += 2 + (-point) as usize;
        text[i..i + n].copy_from_slice(&digits[..n]);
        i += n;
    } else if point as usize >= n {
        text[i..i + n].copy_from_slice(&digits[..n]);
        i += point as usize;
    } else {
        let p = point as usize;
        text[i..i + p].copy_from_slice(&digits[..p]);
        text[i + p] = b'.';
        text[i + p + 1..i + n + 1].copy_from_slice(&digits[p..n]);
        i += n + 1;
    }
    // SAFETY: every byte of `text[..i]` is ASCII ('-', '.', '0' and the
    // digits zmij wrote), so it is UTF-8.
    out.push_str(unsafe { std::str::from_utf8_unchecked(&text[..i]) });
}

/// Whether the exact value of `v` (nonzero, `|v| < 2^53`, `0.1 ≤ |v| /
/// 10^point < 1`) has at most 18 significant decimal digits: with `v = c
/// 2^q`, `c` odd, `q < 0`, it is `c 5^(−q) / 10^(−q)`, an integer not
/// divisible by 10 over a power of ten, with `point − q` digits. An
/// integer (`q ≥ 0`, below 2^53) prints exactly, without a tie.
fn may_tie(v: f64, point: i32) -> bool {
    let q = binary_exponent(v);
    q < 0 && point - q <= 18
}

/// `q` of `v = c 2^q` with `c` odd (`v` nonzero and finite).
#[inline]
fn binary_exponent(v: f64) -> i32 {
    let bits = v.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & 0x000f_ffff_ffff_ffff;
    let (m, e2) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | 1 << 52, exp - 1075)
    };
    e2 + m.trailing_zeros() as i32
}

fn parse_exponent(s: &[u8]) -> i32 {
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, s),
    };
    let e = s
        .iter()
        .fold(0i32, |e, &c| e * 10 + i32::from(c.wrapping_sub(b'0')));
    if neg {
        -e
    } else {
        e
    }
}

#[cfg(test)]
mod tests {
    use super::push_f64;

    fn text(v: f64) -> String {
        let mut s = String::new();
        push_f64(&mut s, v);
        s
    }

    /// Every value's text equals `format!("{v}")` exactly: the edge cases
    /// (zeros, subnormals, the extremes, powers of ten and integers around
    /// the switch of `zmij`'s layout, non-finite values) and 10^6 random bit
    /// patterns (a xorshift sequence, so the run is reproducible). One
    /// differing digit or layout fails it.
    #[test]
    fn same_text_as_display() {
        let mut cases = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.5,
            600.0,
            1e-7,
            1.5e-7,
            123456789.0,
            1e15,
            1e16,
            1e17,
            1e21,
            1e22,
            1e23,
            9007199254740993.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.3,
            2.0 / 3.0,
        ];
        for e in -30..30 {
            cases.push(10f64.powi(e));
            cases.push(-1.25 * 10f64.powi(e));
        }
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..1_000_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            cases.push(f64::from_bits(x));
        }
        // The range of the fast path: random mantissas, and values with
        // few fraction bits (the candidates for a tie), of every exponent
        // below NO_TIES_BELOW.
        for i in 0..1_000_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let e = (x >> 53) % 80;
            let m = f64::from_bits(0x3ff0_0000_0000_0000 | (x & 0x000f_ffff_ffff_ffff));
            let v = m * 2f64.powi(9 - e as i32);
            let bits = 1 + (i % 52) as i32;
            let few = (v * 2f64.powi(bits)).round() / 2f64.powi(bits);
            cases.push(if i % 2 == 0 { v } else { -v });
            cases.push(few);
        }
        // The fast path's whole range, 1e-4 ≤ |v| < 2^53: random mantissas
        // of every binary exponent from 2^52 down to 2^-15, and the same
        // with few fraction bits (the integers and the possible ties).
        for i in 0..1_000_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let e = (x >> 53) % 68;
            let m = f64::from_bits(0x3ff0_0000_0000_0000 | (x & 0x000f_ffff_ffff_ffff));
            let v = m * 2f64.powi(52 - e as i32);
            let bits = (i % 60) as i32 - 4;
            let few = (v * 2f64.powi(bits)).round() / 2f64.powi(bits);
            cases.push(if i % 2 == 0 { v } else { -v });
            cases.push(few);
        }
        for v in cases {
            assert_eq!(text(v), format!("{v}"), "bits {:#x}", v.to_bits());
        }
    }
}
