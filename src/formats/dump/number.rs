//! Numbers as the dump writes them: the shortest round-trip decimal of
//! an f64 exactly as Rust's `{}` writes it ([`write_shortest`]), and
//! C's `%.16g` for the frame's time as LAMMPS writes it ([`write_g16`]).

use std::io::Write;

/// Appends `x` as Rust's `{}` of f64 writes it: the shortest decimal that
/// reads back to `x`, never in exponent notation (`0.00012`, `1`,
/// `100000000000000000000`, `-0`, `NaN`, `inf`). The digits are Ryu's
/// (the `ryu` crate: the shortest, closest to `x`, as Rust's own), placed
/// as `core::fmt`'s `digits_to_dec_str` places them, except a 17-digit
/// result with an even last digit (a possible tie, which Ryu breaks to
/// even and `{}` may not), which `{}` writes; tests compare the two byte
/// for byte.
pub fn write_shortest(buf: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        let _ = write!(buf, "{x}");
        return;
    }
    if x == 0.0 {
        buf.extend_from_slice(if x.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    let mut r = ryu::Buffer::new();
    let s = r.format_finite(x).as_bytes();
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    // The significant digits (at most 17) and the position of the decimal
    // point among them: x = 0.d1d2... × 10^exp.
    let mut digits = [0u8; 24];
    let mut nd = 0;
    let mut exp: i32;
    let mut push = |d: u8, nd: &mut usize| {
        if *nd > 0 || d != b'0' {
            digits[*nd] = d;
            *nd += 1;
            true
        } else {
            false
        }
    };
    if let Some(e) = s.iter().position(|&b| b == b'e') {
        // `d.ddde±X` or `de±X`: the point follows the first digit.
        for &b in s[..e].iter().filter(|&&b| b != b'.') {
            push(b, &mut nd);
        }
        let x_exp: i32 = std::str::from_utf8(&s[e + 1..])
            .ok()
            .and_then(|t| t.parse().ok())
            .unwrap_or(0);
        exp = x_exp + 1;
    } else {
        // `ddd.ddd` or `0.000ddd`: the point after the integer digits,
        // less one for each leading zero dropped after it.
        let dot = s.iter().position(|&b| b == b'.').unwrap_or(s.len());
        exp = dot as i32;
        for &b in s.iter().filter(|&&b| b != b'.') {
            if !push(b, &mut nd) {
                exp -= 1;
            }
        }
    }
    while nd > 1 && digits[nd - 1] == b'0' {
        nd -= 1;
    }
    let d = &digits[..nd];
    // A value exactly halfway between two decimals of nd digits: Ryu takes
    // the even last digit, `{}` may take the other; `{}` writes it.
    if is_tie(x, d, exp) {
        let _ = write!(buf, "{x}");
        return;
    }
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

/// Whether |x| is exactly the midpoint (10 D + 5) × 10^(exp − nd − 1)
/// next to the decimal 0.D × 10^exp of `digits` D (nd of them): x = m ·
/// 2^q with m = m' · 2^t, m' odd, is that odd-times-power-of-two number
/// when the powers of two and the odd parts agree. An odd part too large
/// for 128 bits counts as a tie (then `{}` writes the value anyway).
fn is_tie(x: f64, digits: &[u8], exp: i32) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, q) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    let t = m.trailing_zeros() as i32;
    let odd = u128::from(m >> t);
    let two = q + t;
    let d = digits
        .iter()
        .fold(0u128, |a, &c| a * 10 + u128::from(c - b'0'));
    let n = d * 10 + 5;
    let e = exp - digits.len() as i32 - 1;
    // x = odd · 2^two; the midpoint is n · 10^e = n · 5^e · 2^e.
    let pow5 = |k: i32| 5u128.checked_pow(k as u32);
    if e >= 0 {
        match pow5(e).and_then(|p| n.checked_mul(p)) {
            Some(rhs) => two == e && odd == rhs,
            None => true,
        }
    } else {
        match pow5(-e).and_then(|p| odd.checked_mul(p)) {
            Some(lhs) => two - e == 0 && lhs == n,
            None => true,
        }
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
            1149636667324797.25,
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
