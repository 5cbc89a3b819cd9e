//! Numbers as the dump writes them: the shortest round-trip decimal of
//! an f64 exactly as Rust's `{}` writes it ([`write_shortest`]), and
//! C's `%.16g` for the frame's time as LAMMPS writes it ([`write_g16`]).

use std::io::Write;

/// Appends `x` as Rust's `{}` of f64 writes it: the shortest decimal that
/// reads back to `x`, never in exponent notation (`0.00012`, `1`,
/// `100000000000000000000`, `-0`, `NaN`, `inf`). The digits are Ryu's
/// (the `ryu` crate: the shortest, closest to `x`, as Rust's own); its
/// `d.ddde±X` form is written out as `core::fmt`'s `digits_to_dec_str`
/// places digits, its `ddd.0` without `.0`, its other forms as they are.
/// A value that may lie exactly halfway between two shortest decimals
/// (Ryu breaks the tie to even, `{}` may not: `maybe_tie`) is written
/// by `{}` itself. Tests compare the two byte for byte.
pub fn write_shortest(buf: &mut Vec<u8>, x: f64) {
    if !x.is_finite() || maybe_tie(x) {
        let _ = write!(buf, "{x}");
        return;
    }
    if x == 0.0 {
        buf.extend_from_slice(if x.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    let mut r = ryu::Buffer::new();
    let s = r.format_finite(x).as_bytes();
    let n = s.len();
    // Ryu's exponent is at most three digits and a sign: its `e` is in
    // the last five bytes, if anywhere.
    match s[n.saturating_sub(5)..].iter().position(|&b| b == b'e') {
        Some(k) => expand(buf, s, n.saturating_sub(5) + k),
        None if s.ends_with(b".0") => buf.extend_from_slice(&s[..n - 2]),
        None => buf.extend_from_slice(s),
    }
}

/// Whether `x` = odd · 2^two could be exactly halfway between two
/// decimals of the shortest length, which needs its exact decimal to have
/// at most 18 significant digits: odd · 5^(−two) < 10^18 for two < 0, or
/// an integer beyond 2^53 (below, integers are written exactly).
fn maybe_tie(x: f64) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, q) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let t = m.trailing_zeros() as i32;
    let (odd, two) = (u128::from(m >> t), q + t);
    if two >= 0 {
        return x.abs() >= 9_007_199_254_740_992.0;
    }
    // 5^26 > 10^18: beyond it no odd part is small enough.
    let k = -two;
    k <= 26 && 5u128.pow(k as u32) * odd < 1_000_000_000_000_000_000
}

/// Appends Ryu's `d.ddde±X` (or `de±X`, a sign first if negative; `e` at
/// byte `e`) as `{}` writes it: digits d at the decimal point 1 + X.
fn expand(buf: &mut Vec<u8>, s: &[u8], e: usize) {
    let (neg, mant) = match s[..e].split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, &s[..e]),
    };
    let mut digits = [0u8; 24];
    let mut nd = 0;
    for &b in mant.iter().filter(|&&b| b != b'.') {
        digits[nd] = b;
        nd += 1;
    }
    let x_exp: i32 = std::str::from_utf8(&s[e + 1..])
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(0);
    let exp = x_exp + 1;
    let d = &digits[..nd];
    if neg {
        buf.push(b'-');
    }
    if exp <= 0 {
        buf.extend_from_slice(b"0.");
        buf.extend(std::iter::repeat_n(b'0', (-exp) as usize));
        buf.extend_from_slice(d);
    } else if (exp as usize) < nd {
        buf.extend_from_slice(&d[..exp as usize]);
        buf.push(b'.');
        buf.extend_from_slice(&d[exp as usize..]);
    } else {
        buf.extend_from_slice(d);
        buf.extend(std::iter::repeat_n(b'0', exp as usize - nd));
    }
}

/// Appends `x` as C's `printf("%.16g")` writes it, which is what LAMMPS's
/// `fmt::print("{:.16}", t)` gives for the time of a dump frame (LAMMPS
/// src/dump_custom.cpp, header_item): 16 significant digits, fixed
/// notation when the decimal exponent X of the rounded value is in
/// −4 ≤ X < 16 and `d.ddde±XX` otherwise, trailing zeros removed.
pub fn write_g16(buf: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        let s = if x.is_nan() {
            "nan"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        };
        buf.extend_from_slice(s.as_bytes());
        return;
    }
    if x == 0.0 {
        buf.extend_from_slice(if x.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    // `{:.15e}`: one digit, the point, 15 digits, `e`, the exponent of
    // the value rounded to 16 significant digits.
    let e = format!("{x:.15e}");
    let (mant, exp) = e.split_once('e').unwrap_or((&e, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-4..16).contains(&exp) {
        let fixed = format!("{x:.*}", (15 - exp) as usize);
        buf.extend_from_slice(strip_zeros(&fixed).as_bytes());
    } else {
        buf.extend_from_slice(strip_zeros(mant).as_bytes());
        let sign = if exp < 0 { '-' } else { '+' };
        let _ = write!(buf, "e{sign}{:02}", exp.abs());
    }
}

/// `s` without the trailing zeros of its fraction (and without the point
/// if nothing is left after it).
fn strip_zeros(s: &str) -> &str {
    if !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g16(x: f64) -> String {
        let mut b = Vec::new();
        write_g16(&mut b, x);
        String::from_utf8(b).unwrap()
    }

    #[test]
    fn g16_is_c_printf() {
        // The times of a LAMMPS units si dump (4e-13 s steps) as LAMMPS
        // 22 Jul 2025 wrote them, and printf's own cases.
        for (x, want) in [
            (0.0, "0"),
            (4e-12, "4e-12"),
            (4e-13 * 20.0, "8e-12"),
            (4e-13 * 30.0, "1.2e-11"),
            (1.0, "1"),
            (0.04, "0.04"),
            (0.1 + 0.2, "0.3"),
            (123456.789, "123456.789"),
            (1e16, "1e+16"),
            (9999999999999998.0, "9999999999999998"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (-2.5e-300, "-2.5e-300"),
            (1.0 / 3.0, "0.3333333333333333"),
        ] {
            assert_eq!(g16(x), want, "{x:e}");
        }
    }

    /// `write_shortest` is `{}` byte for byte: on special values, powers
    /// of ten and their neighbours, and a million random bit patterns
    /// (every exponent) and values of a run's magnitudes.
    #[test]
    fn shortest_is_display() {
        let mut b = Vec::new();
        let mut check = |x: f64| {
            b.clear();
            write_shortest(&mut b, x);
            assert_eq!(
                std::str::from_utf8(&b).unwrap(),
                format!("{x}"),
                "{x:e} ({:#x})",
                x.to_bits()
            );
        };
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-9,
            1.2e-6,
            6.02e23,
            -3.5,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            123456789012345680.0,
            1e16,
            1e15,
            9007199254740993.0,
            f64::from_bits(0xc310_565a_94b4_e5f5),
            f64::from_bits(0xc300_4d9e_6f8a_30c2),
            1149636667324797.0 + 0.25, // exact: doubles here are 0.25 apart
            0.5 + 2f64.powi(-40),
        ] {
            check(x);
        }
        for k in -320..=308 {
            let p: f64 = format!("1e{k}").parse().unwrap();
            for x in [
                p,
                f64::from_bits(p.to_bits() + 1),
                f64::from_bits(p.to_bits() - 1),
            ] {
                check(x);
                check(-x);
            }
        }
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..1_000_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            check(f64::from_bits(s));
            check((s >> 11) as f64 / (1u64 << 53) as f64 * 2000.0 - 1000.0);
        }
    }
}
