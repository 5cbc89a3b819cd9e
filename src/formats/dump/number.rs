//! Numbers as the dump writes them: the shortest round-trip decimal of
//! an f64 exactly as Rust's `{}` writes it ([`write_shortest`]), and
//! C's `%.16g` for the frame's time as LAMMPS writes it ([`write_g16`]).

use std::io::Write;

/// Appends `x` as Rust's `{}` of f64 writes it (the shortest decimal
/// that reads back to `x`, never in exponent notation).
pub fn write_shortest(buf: &mut Vec<u8>, x: f64) {
    // Vec<u8>'s io::Write does not fail.
    let _ = write!(buf, "{x}");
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

    #[test]
    fn shortest_is_display() {
        let mut b = Vec::new();
        for x in [0.0, -0.0, 1.0, 1e-9, 1.2e-6, 6.02e23, -3.5] {
            b.clear();
            write_shortest(&mut b, x);
            assert_eq!(b, format!("{x}").as_bytes());
        }
    }
}
