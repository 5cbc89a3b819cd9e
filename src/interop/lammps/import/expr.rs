//! LAMMPS equal-style variable formulas (`variable z equal 12.0-10*step*dt`),
//! as far as the import needs them: numbers, + − * / ^, parentheses, unary
//! minus, the thermo keywords `step`, `elapsed`, `elaplong`, `dt` and
//! `time`, and `v_name` of another equal-style variable. The import
//! evaluates a formula at a few steps to read off an indenter centre that
//! moves linearly in time ([`linear_in_time`]).

use std::cell::Cell;
use std::collections::BTreeMap;

/// Most numbers, names and parentheses one evaluation reads, counting
/// those of the variables it refers to (a formula that names another
/// many times, which names a third many times, grows as a power).
pub const MAX_EVAL_STEPS: u64 = 1_000_000;

/// Deepest nesting of parentheses and unary minus signs read.
pub const MAX_NESTING: usize = 200;

/// Characters of a formula quoted in a message.
const QUOTED: usize = 100;

/// `s`, cut to [`QUOTED`] characters (with `...` when cut).
fn quoted(s: &str) -> String {
    match s.char_indices().nth(QUOTED) {
        Some((at, _)) => format!("{}...", &s[..at]),
        None => s.to_string(),
    }
}

/// What a formula is evaluated at: the step and the time step.
#[derive(Clone, Copy, Debug)]
pub struct At {
    /// Step (`step`, `elapsed`, `elaplong`: the import runs from step 0).
    pub step: f64,
    /// Time step (`dt`), ns.
    pub dt: f64,
}

/// Evaluates `formula`; `vars` holds the other equal-style variables'
/// formulas. An error says what it could not read.
pub fn eval(
    formula: &str,
    at: At,
    vars: &BTreeMap<String, String>,
) -> std::result::Result<f64, String> {
    let steps = Cell::new(0);
    let mut p = Parser {
        s: formula.as_bytes(),
        i: 0,
        at,
        vars,
        depth: 0,
        nesting: 0,
        steps: &steps,
    };
    let v = p.sum()?;
    p.skip_ws();
    if p.i != p.s.len() {
        return Err(format!(
            "`{}`: cannot read it from `{}`",
            quoted(formula),
            quoted(&String::from_utf8_lossy(&p.s[p.i..]))
        ));
    }
    Ok(v)
}

/// The formula as c0 + v t (t = step × dt, ns) if it is linear in time:
/// (c0, v). Checked at steps 0, 1000 and 2000 (relative 1e-12).
pub fn linear_in_time(
    formula: &str,
    dt: f64,
    vars: &BTreeMap<String, String>,
) -> std::result::Result<(f64, f64), String> {
    let f = |n: f64| eval(formula, At { step: n, dt }, vars);
    let (a, b, c) = (f(0.0)?, f(1000.0)?, f(2000.0)?);
    let scale = a.abs().max(b.abs()).max(c.abs()).max(1e-300);
    if ((c - b) - (b - a)).abs() > 1e-12 * scale {
        return Err(format!(
            "`{}` is not linear in time ({a}, {b}, {c} at steps 0, 1000, 2000)",
            quoted(formula)
        ));
    }
    Ok((a, (c - a) / (2000.0 * dt)))
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    at: At,
    vars: &'a BTreeMap<String, String>,
    /// Variables deep.
    depth: usize,
    /// Parentheses and unary minus signs deep.
    nesting: usize,
    /// Numbers, names and parentheses read so far, by this evaluation
    /// and the variables' it called.
    steps: &'a Cell<u64>,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.s.get(self.i).copied()
    }

    /// sum := product (('+' | '-') product)*
    fn sum(&mut self) -> std::result::Result<f64, String> {
        let mut v = self.product()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.product()?;
            v = if op == b'+' { v + r } else { v - r };
        }
        Ok(v)
    }

    /// product := power (('*' | '/') power)*
    fn product(&mut self) -> std::result::Result<f64, String> {
        let mut v = self.power()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.power()?;
            v = if op == b'*' { v * r } else { v / r };
        }
        Ok(v)
    }

    /// power := unary ('^' unary)*, left to right (LAMMPS: unary minus
    /// binds tighter than ^, operators of one precedence go left to right).
    fn power(&mut self) -> std::result::Result<f64, String> {
        let mut v = self.unary()?;
        while self.peek() == Some(b'^') {
            self.i += 1;
            v = v.powf(self.unary()?);
        }
        Ok(v)
    }

    /// Enters one more level of nesting, refusing past [`MAX_NESTING`].
    fn nest(&mut self) -> std::result::Result<(), String> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(format!(
                "parentheses or minus signs nested more than {MAX_NESTING} deep"
            ));
        }
        Ok(())
    }

    /// unary := '-' unary | atom
    fn unary(&mut self) -> std::result::Result<f64, String> {
        if self.peek() == Some(b'-') {
            self.i += 1;
            self.nest()?;
            let v = -self.unary()?;
            self.nesting -= 1;
            return Ok(v);
        }
        self.atom()
    }

    /// atom := number | '(' sum ')' | keyword | v_name
    fn atom(&mut self) -> std::result::Result<f64, String> {
        self.steps.set(self.steps.get() + 1);
        if self.steps.get() > MAX_EVAL_STEPS {
            return Err(format!(
                "the formula takes more than {MAX_EVAL_STEPS} numbers and names to evaluate (with the variables it names)"
            ));
        }
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                self.nest()?;
                let v = self.sum()?;
                if self.peek() != Some(b')') {
                    return Err("a `(` without its `)`".into());
                }
                self.i += 1;
                self.nesting -= 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() => self.name(),
            _ => Err(format!(
                "expected a number, a name or `(` at `{}`",
                quoted(&String::from_utf8_lossy(&self.s[self.i..]))
            )),
        }
    }

    fn number(&mut self) -> std::result::Result<f64, String> {
        let start = self.i;
        while self.i < self.s.len() {
            let c = self.s[self.i];
            let exp_sign = (c == b'+' || c == b'-')
                && self.i > start
                && matches!(self.s[self.i - 1], b'e' | b'E');
            if c.is_ascii_digit() || c == b'.' || c == b'e' || c == b'E' || exp_sign {
                self.i += 1;
            } else {
                break;
            }
        }
        let t = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        t.parse()
            .map_err(|_| format!("`{}` is not a number", quoted(t)))
    }

    fn name(&mut self) -> std::result::Result<f64, String> {
        let start = self.i;
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
        {
            self.i += 1;
        }
        let n = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
        let At { step, dt } = self.at;
        match n {
            "step" | "elapsed" | "elaplong" => Ok(step),
            "dt" => Ok(dt),
            "time" => Ok(step * dt),
            _ => match n.strip_prefix("v_") {
                Some(v) => {
                    let f = self
                        .vars
                        .get(v)
                        .ok_or(format!("no equal-style variable `{v}`"))?;
                    if self.depth > 16 {
                        return Err(format!("variable `{v}` refers to itself"));
                    }
                    let mut p = Parser {
                        s: f.as_bytes(),
                        i: 0,
                        at: self.at,
                        vars: self.vars,
                        depth: self.depth + 1,
                        nesting: 0,
                        steps: self.steps,
                    };
                    p.sum()
                }
                None => Err(format!(
                    "`{n}` (the import reads step, elapsed, elaplong, dt, time and v_ names)"
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formulas_and_linearity() {
        let vars = BTreeMap::from([("h".to_string(), "2*3".to_string())]);
        let at = At {
            step: 10.0,
            dt: 0.5,
        };
        assert_eq!(eval("12.0-10*step*dt", at, &vars).unwrap(), -38.0);
        assert_eq!(eval("-(v_h+1)^2/7", at, &vars).unwrap(), 7.0);
        assert_eq!(eval("2^3^2", at, &vars).unwrap(), 64.0);
        assert_eq!(eval("1e-3*time", at, &vars).unwrap(), 5e-3);
        let (c0, v) = linear_in_time("12.0-10*elapsed*dt", 0.5, &vars).unwrap();
        assert_eq!((c0, v), (12.0, -10.0));
        assert!(linear_in_time("step^2", 0.5, &vars)
            .unwrap_err()
            .contains("not linear"));
        assert!(eval("sqrt(2)", at, &vars).is_err());
    }

    #[test]
    fn deep_and_explosive_formulas_are_refused_quickly() {
        let at = At { step: 0.0, dt: 1.0 };
        let none = BTreeMap::new();
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(eval(&deep, at, &none)
            .unwrap_err()
            .contains("nested more than 200"));
        let minus = format!("{}1", "-".repeat(100_000));
        assert!(eval(&minus, at, &none)
            .unwrap_err()
            .contains("nested more than 200"));
        // Each variable names the next 100 times: 100^16 evaluations.
        let terms = |v: &str| vec![format!("v_{v}"); 100].join("+");
        let mut vars = BTreeMap::new();
        for k in 0..16 {
            vars.insert(format!("x{k}"), terms(&format!("x{}", k + 1)));
        }
        vars.insert("x16".to_string(), "1".to_string());
        let e = eval("v_x0", at, &vars).unwrap_err();
        assert!(e.contains("more than 1000000"), "{e}");
        let long = format!("1+{}", "2 ".repeat(10_000));
        assert!(eval(&long, at, &none).unwrap_err().len() < 400);
    }
}
