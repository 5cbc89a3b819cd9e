//! `lattice` (none, sc, bcc, fcc, hcp, diamond, custom, with `origin`,
//! `orient`, `spacing`, `a1 a2 a3 basis`) and `boundary` (f, s, m), as
//! LAMMPS src/lattice.cpp and src/domain.cpp set them. Lengths are in
//! the deck's own length unit (the lattice scale is one for every unit
//! style but lj, where it is a reduced density: refused).

use super::{invalid, show, value, Deck, Refusal, Step};

/// A LAMMPS lattice: LAMMPS src/lattice.cpp, its basis, primitive vectors,
/// orientation and spacings (box units = the deck's length unit).
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    /// The style as written (`none`, `sc`, `bcc`, ...).
    pub style: String,
    /// The scale: the lattice constant, deck length units.
    pub scale: f64,
    /// Basis atoms, fractional coordinates in the unit cell (none: empty).
    pub basis: Vec<[f64; 3]>,
    /// `origin`, fractions of the spacings.
    pub origin: [f64; 3],
    /// Primitive vectors a1, a2, a3 as columns, units of the scale.
    pub primitive: [[f64; 3]; 3],
    /// The normalised `orient` vectors as rows.
    pub rotaterow: [[f64; 3]; 3],
    /// xlattice, ylattice, zlattice: deck length units.
    pub spacing: [f64; 3],
}

impl Default for Lattice {
    /// LAMMPS's default lattice, `none 1.0` (src/domain.cpp).
    fn default() -> Lattice {
        Lattice::none(1.0)
    }
}

/// Lattices LAMMPS builds in 2-D only (perinet is 3-D).
const TWO_D: [&str; 3] = ["sq", "sq2", "hex"];

impl Lattice {
    /// `lattice none SCALE`: only spacings, no basis.
    pub fn none(scale: f64) -> Lattice {
        Lattice {
            style: "none".into(),
            scale,
            basis: Vec::new(),
            origin: [0.0; 3],
            primitive: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            rotaterow: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            spacing: [scale; 3],
        }
    }

    /// Lattice to box coordinates, in LAMMPS's operation order
    /// (Lattice::lattice2box: P·x, times the scale, rotated, plus the
    /// origin offset), so that points on a region's surface fall on the
    /// same side as in LAMMPS.
    pub fn lattice2box(&self, x: [f64; 3]) -> [f64; 3] {
        let p = &self.primitive;
        let r = &self.rotaterow;
        let mut x1 = [0.0; 3];
        for (k, v) in x1.iter_mut().enumerate() {
            *v = (p[k][0] * x[0] + p[k][1] * x[1] + p[k][2] * x[2]) * self.scale;
        }
        let mut out = [0.0; 3];
        for (k, v) in out.iter_mut().enumerate() {
            let n = r[k][0] * x1[0] + r[k][1] * x1[1] + r[k][2] * x1[2];
            *v = n + self.spacing[k] * self.origin[k];
        }
        out
    }

    /// Box to lattice coordinates (Lattice::box2lattice): the inverse of
    /// [`Self::lattice2box`], for the loop bounds of create_atoms.
    pub fn box2lattice(&self, x: [f64; 3]) -> [f64; 3] {
        let d: Vec<f64> = (0..3)
            .map(|k| x[k] - self.spacing[k] * self.origin[k])
            .collect();
        let r = &self.rotaterow;
        let mut x1 = [0.0; 3];
        for (k, v) in x1.iter_mut().enumerate() {
            // rotatecol = rotaterow transposed.
            *v = (r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2]) / self.scale;
        }
        let q = inverse(&self.primitive);
        let mut out = [0.0; 3];
        for (k, v) in out.iter_mut().enumerate() {
            *v = q[k][0] * x1[0] + q[k][1] * x1[1] + q[k][2] * x1[2];
        }
        out
    }

    /// Whether `units lattice` scales all three axes alike.
    pub fn isotropic(&self) -> bool {
        self.spacing[0] == self.spacing[1] && self.spacing[1] == self.spacing[2]
    }
}

/// The inverse of a 3×3 matrix by cofactors, as Lattice::setup_transform
/// (the determinant is checked non-zero by the caller).
fn inverse(p: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = determinant(p);
    let mut q = [[0.0; 3]; 3];
    for (i, row) in q.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // cofactor of p[j][i] (the adjugate's (i, j) entry).
            let (a, b) = ((j + 1) % 3, (j + 2) % 3);
            let (c, d) = ((i + 1) % 3, (i + 2) % 3);
            *v = (p[a][c] * p[b][d] - p[a][d] * p[b][c]) / det;
        }
    }
    q
}

fn determinant(p: &[[f64; 3]; 3]) -> f64 {
    p[0][0] * p[1][1] * p[2][2] + p[0][1] * p[1][2] * p[2][0] + p[0][2] * p[1][0] * p[2][1]
        - p[0][0] * p[1][2] * p[2][1]
        - p[0][1] * p[1][0] * p[2][2]
        - p[0][2] * p[1][1] * p[2][0]
}

/// The basis of a named style and its primitive vectors' lengths (a1, a2,
/// a3 along x, y, z): LAMMPS src/lattice.cpp.
fn style_basis(style: &str) -> Option<(Vec<[f64; 3]>, [f64; 3])> {
    let cube = [1.0, 1.0, 1.0];
    Some(match style {
        "sc" => (vec![[0.0; 3]], cube),
        "bcc" => (vec![[0.0; 3], [0.5, 0.5, 0.5]], cube),
        "fcc" => (
            vec![[0.0; 3], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]],
            cube,
        ),
        "hcp" => (
            vec![
                [0.0; 3],
                [0.5, 0.5, 0.0],
                [0.5, 5.0 / 6.0, 0.5],
                [0.0, 1.0 / 3.0, 0.5],
            ],
            [1.0, 3.0_f64.sqrt(), (8.0_f64 / 3.0).sqrt()],
        ),
        "diamond" => (
            vec![
                [0.0; 3],
                [0.0, 0.5, 0.5],
                [0.5, 0.0, 0.5],
                [0.5, 0.5, 0.0],
                [0.25, 0.25, 0.25],
                [0.25, 0.75, 0.75],
                [0.75, 0.25, 0.75],
                [0.75, 0.75, 0.25],
            ],
            cube,
        ),
        "custom" => (Vec::new(), cube),
        _ => return None,
    })
}

/// Three numbers at `w[k..k + 3]`, naming the keyword.
fn triple(w: &[String], k: usize, what: &str) -> std::result::Result<[f64; 3], Refusal> {
    Ok([
        value(w, k, what)?,
        value(w, k + 1, what)?,
        value(w, k + 2, what)?,
    ])
}

/// Three integers at `w[k..k + 3]` (an `orient` vector).
fn int_triple(w: &[String], k: usize) -> std::result::Result<[i64; 3], Refusal> {
    let mut v = [0; 3];
    for (i, x) in v.iter_mut().enumerate() {
        let s = w
            .get(k + i)
            .ok_or("orient needs a direction and three integers")?;
        // LAMMPS reads an int (32 bits); products then fit in i64.
        let c: i32 = s.parse().map_err(|_| {
            Refusal::Invalid(format!("orient component `{s}` is not a 32-bit integer"))
        })?;
        *x = i64::from(c);
    }
    Ok(v)
}

/// The keywords of `lattice` as read: `w` from the first keyword.
struct Keywords {
    origin: [f64; 3],
    orient: [[i64; 3]; 3],
    spacing: Option<[f64; 3]>,
    a: [[f64; 3]; 3],
    basis: Vec<[f64; 3]>,
}

fn keywords(w: &[String], custom: bool, a: [[f64; 3]; 3]) -> Result<Keywords, Refusal> {
    let mut kw = Keywords {
        origin: [0.0; 3],
        orient: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        spacing: None,
        a,
        basis: Vec::new(),
    };
    let mut k = 0;
    while k < w.len() {
        let key = w[k].as_str();
        let need = match key {
            "orient" => 5,
            "origin" | "spacing" | "a1" | "a2" | "a3" | "basis" => 4,
            "triclinic/general" => {
                return Err("lattice `triclinic/general`: perinet has no triclinic box".into())
            }
            _ => return Err(format!("lattice keyword `{key}` is not imported").into()),
        };
        if k + need > w.len() {
            return invalid(format!("lattice `{key}` needs {} values", need - 1));
        }
        if matches!(key, "a1" | "a2" | "a3" | "basis") && !custom {
            return invalid(format!(
                "lattice `{key}` is only for style custom (LAMMPS refuses it too)"
            ));
        }
        match key {
            "origin" => kw.origin = triple(w, k + 1, "an origin fraction")?,
            "orient" => {
                let dim = super::axis_of(&w[k + 1]).map_err(Refusal::Invalid)?;
                kw.orient[dim] = int_triple(w, k + 2)?;
            }
            "spacing" => kw.spacing = Some(triple(w, k + 1, "a lattice spacing")?),
            "basis" => kw.basis.push(triple(w, k + 1, "a basis coordinate")?),
            _ => {
                let i = (key.as_bytes()[1] - b'1') as usize;
                kw.a[i] = triple(w, k + 1, "a primitive vector component")?;
            }
        }
        k += need;
    }
    Ok(kw)
}

/// The normalised orient vectors as rows, after LAMMPS's checks
/// (orthogonal, right-handed, none of zero length).
fn rotation(o: &[[i64; 3]; 3]) -> Result<[[f64; 3]; 3], Refusal> {
    // In i128: 32-bit components, their triple product needs 96 bits.
    let o = o.map(|v| v.map(i128::from));
    let dot = |a: &[i128; 3], b: &[i128; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    if dot(&o[0], &o[1]) != 0 || dot(&o[1], &o[2]) != 0 || dot(&o[0], &o[2]) != 0 {
        return invalid(
            "the lattice orient vectors are not orthogonal (LAMMPS refuses it too)".into(),
        );
    }
    let x = [
        o[0][1] * o[1][2] - o[0][2] * o[1][1],
        o[0][2] * o[1][0] - o[0][0] * o[1][2],
        o[0][0] * o[1][1] - o[0][1] * o[1][0],
    ];
    if dot(&x, &o[2]) <= 0 {
        return invalid(
            "the lattice orient vectors are not right-handed (LAMMPS refuses it too)".into(),
        );
    }
    let mut r = [[0.0; 3]; 3];
    for (row, v) in r.iter_mut().zip(&o) {
        let len = (dot(v, v) as f64).sqrt();
        for k in 0..3 {
            row[k] = v[k] as f64 / len;
        }
    }
    Ok(r)
}

/// Checks of the basis and primitive vectors (LAMMPS src/lattice.cpp):
/// basis and origin fractions in [0, 1), some basis atom, vectors not
/// collinear.
fn check_cell(kw: &Keywords, basis: &[[f64; 3]]) -> Step {
    let unit = |v: &[f64; 3]| v.iter().all(|x| (0.0..1.0).contains(x));
    if !unit(&kw.origin) {
        return invalid(
            "lattice origin fractions must be in [0, 1) (LAMMPS refuses it too)".into(),
        );
    }
    if !kw.basis.iter().all(unit) {
        return invalid("lattice basis fractions must be in [0, 1) (LAMMPS refuses it too)".into());
    }
    if basis.is_empty() {
        return invalid("lattice custom without basis atoms (LAMMPS refuses it too)".into());
    }
    let cross = |a: &[f64; 3], b: &[f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let a = &kw.a;
    for (p, q) in [(0, 1), (1, 2), (0, 2)] {
        let c = cross(&a[p], &a[q]);
        if c[0] * c[0] + c[1] * c[1] + c[2] * c[2] == 0.0 {
            return invalid(
                "the lattice primitive vectors are collinear (LAMMPS refuses it too)".into(),
            );
        }
    }
    if let Some(s) = kw.spacing {
        if !s.iter().all(|x| *x > 0.0) {
            return invalid("lattice spacings must be positive (LAMMPS refuses it too)".into());
        }
    }
    Ok(())
}

impl Deck {
    /// `lattice STYLE SCALE [keywords]`: LAMMPS src/lattice.cpp.
    pub(super) fn lattice_cmd(&mut self, w: &[String]) -> Step {
        let style = w.get(1).map(String::as_str).unwrap_or("");
        if TWO_D.contains(&style) {
            return Err(format!("lattice {style} is 2-D (perinet is 3-D)").into());
        }
        let Some((style_basis, lengths)) = style_basis(style).or(match style {
            "none" => Some((Vec::new(), [1.0; 3])),
            _ => None,
        }) else {
            return Err(format!(
                "lattice style `{style}`: none, sc, bcc, fcc, hcp, diamond and custom are imported"
            )
            .into());
        };
        let scale = value(w, 2, "the lattice scale")?;
        if scale <= 0.0 {
            return invalid(format!(
                "the lattice scale {} must be positive",
                show(scale)
            ));
        }
        if style == "none" {
            if w.len() != 3 {
                return invalid(
                    "lattice none takes only its scale (LAMMPS refuses keywords)".into(),
                );
            }
            self.lattice_spec = Lattice::none(scale);
            self.lattice = scale;
            return Ok(());
        }
        let diag = [
            [lengths[0], 0.0, 0.0],
            [0.0, lengths[1], 0.0],
            [0.0, 0.0, lengths[2]],
        ];
        let kw = keywords(&w[3..], style == "custom", diag)?;
        let mut basis = style_basis;
        basis.extend(kw.basis.iter().copied());
        check_cell(&kw, &basis)?;
        self.lattice_spec = build(style, scale, basis, &kw)?;
        self.lattice = self.lattice_spec.spacing[0];
        // The lattice is kept (as a length) so that the commands after it
        // give no follow-on errors; the deck is refused here and by units.
        if self.units.as_deref() == Some("lj") {
            return Err("a lattice scale in units lj is a reduced density, not a length (units lj is not imported)".into());
        }
        Ok(())
    }

    /// `boundary X Y Z`: f, s, m (one or two letters each) accepted; s
    /// faces are kept to widen the box at `create_box` as LAMMPS does
    /// (src/domain.cpp set_initial_box). Shrink-wrapping moves only the
    /// box faces, never an atom: it changes no bond and no force in
    /// perinet (whose box is only the extent of its atoms). p is refused:
    /// perinet has no periodic bonds.
    pub(super) fn boundary(&mut self, w: &[String]) -> Step {
        if self.sim_box.is_some() {
            return invalid("boundary after the box exists (LAMMPS refuses it too)".into());
        }
        if w.len() != 4 {
            return invalid("boundary needs three styles, one per axis".into());
        }
        let mut shrink = [[false; 2]; 3];
        for (k, b) in w[1..].iter().enumerate() {
            let c: Vec<char> = b.chars().collect();
            let (lo, hi) = match c.as_slice() {
                [a] => (*a, *a),
                [a, b] => (*a, *b),
                _ => return invalid(format!("boundary `{b}`: one or two of p, f, s, m")),
            };
            for f in [lo, hi] {
                match f {
                    'f' | 's' | 'm' => {}
                    'p' => {
                        return Err(format!(
                            "boundary `{b}`: perinet has no periodic boundaries (no periodic bonds; f, s and m are imported)"
                        )
                        .into())
                    }
                    _ => return invalid(format!("boundary `{b}`: `{f}` is not p, f, s or m")),
                }
            }
            shrink[k] = [lo == 's', hi == 's'];
        }
        self.shrink = shrink;
        Ok(())
    }
}

/// The lattice of checked keywords, its spacings the extent of the unit
/// cell's 8 corners in box space unless `spacing` gives them (×scale):
/// LAMMPS src/lattice.cpp.
fn build(style: &str, scale: f64, basis: Vec<[f64; 3]>, kw: &Keywords) -> Result<Lattice, Refusal> {
    let mut primitive = [[0.0; 3]; 3];
    for (col, a) in kw.a.iter().enumerate() {
        for row in 0..3 {
            primitive[row][col] = a[row];
        }
    }
    if determinant(&primitive) == 0.0 {
        return invalid("degenerate lattice primitive vectors (LAMMPS refuses them too)".into());
    }
    let mut l = Lattice {
        style: style.to_string(),
        scale,
        basis,
        origin: kw.origin,
        primitive,
        rotaterow: rotation(&kw.orient)?,
        spacing: [0.0; 3],
    };
    l.spacing = match kw.spacing {
        Some(s) => [s[0] * scale, s[1] * scale, s[2] * scale],
        None => {
            let (mut lo, mut hi) = ([1e30_f64; 3], [-1e30_f64; 3]);
            for c in 0..8 {
                let p = [(c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64];
                let b = l.lattice2box(p);
                for k in 0..3 {
                    lo[k] = lo[k].min(b[k]);
                    hi[k] = hi[k].max(b[k]);
                }
            }
            [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]
        }
    };
    Ok(l)
}
