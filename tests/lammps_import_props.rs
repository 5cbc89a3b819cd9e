//! Property: for random `units nano` decks of the supported subset (a
//! block of atoms, peri/pmb with random c, δ, s00 and α, density and
//! volume, a uniform velocity, an optional held bottom layer, thermo and
//! dump intervals, a time step and a run), import → export → import is
//! the identity on the scene: the second import's scene equals the
//! first's (names aside: the scene's and the held group's, which the
//! exporter renames; Young's modulus to 1e-15, as E → c → E rounds) and
//! its data file holds the same atoms (ids, types, volumes and positions
//! bit for bit, densities to 1e-15).
//! The export of other unit systems (`[lammps] units`) is the dumpout
//! branch's; this test covers nano. The exporter writes no `fix indent`
//! (it drops an `indenter` boundary without a word) and writes α = 0 in
//! `pair_coeff` whatever `bonds.critical_stretch_alpha` is, so neither
//! indenters nor α ≠ 0 are drawn (both found by this test). The run is
//! a multiple of the dump interval: the exporter dumps at the greatest
//! common divisor of `dump_every` and perinet's frame steps, which hold
//! the last step.
use perinet::input::scene::Scene;
use perinet::interop::lammps::import::{import_file, ImportOptions};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// One random deck's parameters.
#[derive(Clone, Debug)]
struct Deck {
    counts: [u32; 3],
    spacing: f64,
    density: f64,
    volume: f64,
    c: f64,
    horizon: f64,
    s00: f64,
    alpha: f64,
    vel: [f64; 3],
    held: bool,
    dt: f64,
    steps: u64,
    thermo: u64,
    dump: u64,
}

impl Deck {
    fn text(&self) -> String {
        let [nx, ny, nz] = self
            .counts
            .map(|n| n as f64 * self.spacing - 0.5 * self.spacing);
        let a = self.spacing;
        let held = if self.held {
            format!(
                "region bottom block INF INF INF INF {} {} units box\ngroup bottom region bottom\nfix hold bottom setforce 0.0 0.0 0.0\n",
                -0.5 * a,
                0.5 * a
            )
        } else {
            String::new()
        };
        format!(
            "units nano\ndimension 3\nboundary m m m\natom_style peri\natom_modify map array\nlattice sc {a:?}\nregion box block {lo} {hi} {lo} {hi} {lo} {hi} units box\ncreate_box 1 box\nregion body block {m} {nx:?} {m} {ny:?} {m} {nz:?} units box\ncreate_atoms 1 region body\nset group all volume {:?}\nset group all density {:?}\npair_style peri/pmb\npair_coeff 1 1 {:?} {:?} {:?} {:?}\nvelocity all set {:?} {:?} {:?} units box\n{held}compute dmg all damage/atom\ntimestep {:?}\nfix nve all nve\nthermo {}\ndump out all custom {} dump.lammpstrj id type x y z vx vy vz fx fy fz c_dmg\ndump_modify out format float %.17g sort id\nrun {}\n",
            self.volume,
            self.density,
            self.c,
            self.horizon * a,
            self.s00,
            self.alpha,
            self.vel[0],
            self.vel[1],
            self.vel[2],
            self.dt,
            self.thermo,
            self.dump,
            self.steps,
            lo = -4.0 * a,
            hi = 12.0 * a,
            m = -0.5 * a,
        )
    }
}

fn decks() -> impl Strategy<Value = Deck> {
    (
        [2u32..5, 2u32..5, 2u32..4],
        prop_oneof![Just(0.5), Just(1.0), Just(1.5)],
        (1e-4f64..1e-2, 0.1f64..2.0, 1.0f64..200.0),
        prop_oneof![Just(2.015), Just(3.015)],
        (0.001f64..0.1, Just(0.0)),
        [-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0],
        any::<bool>(),
        (1e-5f64..1e-4, 2u64..8, 1u64..10, 1u64..10),
    )
        .prop_map(
            |(counts, spacing, (density, volume, c), horizon, (s00, alpha), vel, held, t)| Deck {
                counts,
                spacing,
                density,
                volume,
                c,
                horizon,
                s00,
                alpha,
                vel,
                held,
                dt: t.0,
                steps: t.1 * t.3,
                thermo: t.2,
                dump: t.3,
            },
        )
}

fn temp(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("perinet_rt_{tag}_{}_{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The import of the deck at `deck` into `out/scene.toml`: its scene,
/// with the names the exporter does not keep set to fixed ones, and its
/// data file's atom lines.
fn import(deck: &Path, out: &Path) -> (Scene, Vec<String>) {
    import_file(deck, &out.join("scene.toml"), ImportOptions::default()).unwrap();
    let mut scene = Scene::from_file(&out.join("scene.toml"), &[]).unwrap();
    scene.name = "rt".into();
    scene.base_dir = PathBuf::new();
    for (k, b) in scene.boundary.iter_mut().enumerate() {
        b.name = format!("b{k}");
    }
    let data = std::fs::read_to_string(out.join("scene.data")).unwrap();
    let atoms = data
        .split("Atoms # peri")
        .nth(1)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    (scene, atoms)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn import_export_import_is_the_identity(d in decks()) {
        let dir = temp("deck");
        std::fs::write(dir.join("in.lammps"), d.text()).unwrap();
        let first = dir.join("first");
        let (s1, a1) = import(&dir.join("in.lammps"), &first);
        let sim = perinet::sim::Simulation::from_scene(
            &Scene::from_file(&first.join("scene.toml"), &[]).unwrap(),
        )
        .unwrap();
        let ex = perinet::interop::lammps::export(&s1, &sim, false).unwrap();
        let exported = dir.join("exported");
        std::fs::create_dir_all(&exported).unwrap();
        std::fs::write(exported.join("in.lammps"), &ex.deck).unwrap();
        std::fs::write(exported.join("data.peri"), &ex.data).unwrap();
        let (mut s2, a2) = import(&exported.join("in.lammps"), &dir.join("second"));
        prop_assert!(!a1.is_empty());
        // E → c (the export's 12E/(πδ⁴)) → E (the import's cπδ⁴/12) is
        // exact to an ulp or two, not bit for bit.
        prop_assert_eq!(s1.materials.len(), s2.materials.len());
        for (m1, m2) in s1.materials.iter().zip(s2.materials.iter_mut()) {
            let (e1, e2) = (m1.youngs_modulus_gpa, m2.youngs_modulus_gpa);
            prop_assert!((e1 - e2).abs() <= 1e-15 * e1, "E {} vs {}", e1, e2);
            m2.youngs_modulus_gpa = e1;
        }
        prop_assert_eq!(a1.len(), a2.len());
        for (l1, l2) in a1.iter().zip(&a2) {
            let n = |l: &str| -> Vec<f64> {
                l.split_whitespace().map(|w| w.parse().unwrap()).collect()
            };
            let (r1, r2) = (n(l1), n(l2));
            prop_assert_eq!(r1.len(), r2.len());
            // Positions, ids, types and volumes bit for bit; the density
            // (ag/nm³ → kg/m³ in the scene → ag/nm³) to an ulp or two.
            for (k, (x, y)) in r1.iter().zip(&r2).enumerate() {
                let tol = if k == 3 { 1e-15 * x.abs() } else { 0.0 };
                prop_assert!((x - y).abs() <= tol, "{} vs {}", l1, l2);
            }
        }
        prop_assert_eq!(s1, s2);
        let _ = std::fs::remove_dir_all(dir);
    }
}
