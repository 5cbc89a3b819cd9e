//! Scenes built in code (`Scene::builder`, src/input/scene/builder.rs) are the
//! scenes their TOML text parses to: the shipped scenes rebuilt in code
//! equal the parsed files, every constructor and `Default` of a section is
//! the scene format's default, and a bad value is refused by `build` with
//! the error the same value in a file gives.

use perinet::input::scene::{
    BlockSpec, BondsSpec, BoundarySpec, CntSpec, ContactSpec, Crossover, DirectionMode, FamilySpec,
    InitialVelocitySpec, LammpsDataSpec, MaterialSpec, RegionSpec, RunSpec, Scene, SceneBuilder,
    VdwSpec, WhenBlocked,
};
use serde::de::DeserializeOwned;
use std::path::Path;

mod common;

fn shipped(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scene::from_file(&path, &[]).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn parsed(text: &str) -> Scene {
    Scene::from_toml_str(text, "text", &[]).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A section as the scene format reads `text` (its keys, the rest at
/// their defaults).
fn section<T: DeserializeOwned>(text: &str) -> T {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn scenes_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

fn cylinder(base_nm: [f64; 3], radius_nm: f64, height_nm: f64) -> RegionSpec {
    RegionSpec::Cylinder {
        base_nm,
        axis: [0.0, 0.0, 1.0],
        radius_nm,
        height_nm,
    }
}

/// The two CNT holes of scenes/composite.toml cut from `base`.
fn minus_holes(base: RegionSpec) -> RegionSpec {
    RegionSpec::Difference {
        base: Box::new(base),
        minus: vec![
            cylinder([-9.0, 0.0, -1.0], 4.0, 22.0),
            cylinder([9.0, 0.0, -1.0], 4.0, 22.0),
        ],
    }
}

/// scenes/composite.toml in code.
fn composite() -> SceneBuilder {
    let chains = FamilySpec {
        count: 150,
        sigma: 0.4,
        direction_mode: DirectionMode::Previous,
        direction: None,
        when_blocked: WhenBlocked::RandomDirection,
        ..FamilySpec::straight("chains")
            .material("polymer")
            .nodes_per_fiber(175)
            .spacing_nm(1.0)
            .diameter_nm(1.0)
            .direction([0.0; 3])
            .seed_region(minus_holes(cylinder([0.0; 3], 20.0, 20.0)))
    };
    Scene::builder("composite")
        .description("150 polymer chains around two CNTs (paper figure 2)")
        .seed(2007)
        .domain(minus_holes(cylinder([0.0; 3], 24.0, 20.0)))
        .material(MaterialSpec::new("polymer", 1.5, 1200.0))
        .material(MaterialSpec::new("cnt", 40.5, 1300.0))
        .family(chains)
        .cnt(CntSpec::new(
            "left",
            "cnt",
            [-9.0, 0.0, 0.0],
            20.0,
            6.0,
            1.0,
            19,
        ))
        .cnt(CntSpec::new(
            "right",
            "cnt",
            [9.0, 0.0, 0.0],
            20.0,
            6.0,
            1.0,
            19,
        ))
}

#[test]
fn the_membrane_built_in_code_is_the_shipped_file() {
    let family = |name: &str, direction: [f64; 3], seed_max: [f64; 3]| FamilySpec {
        count: 40,
        sigma: 0.15,
        ..FamilySpec::straight(name)
            .material("polymer")
            .nodes_per_fiber(100)
            .spacing_nm(2.0)
            .diameter_nm(1.0)
            .direction(direction)
            .seed_region(RegionSpec::box_nm([-100.0, -100.0, -2.5], seed_max))
    };
    let built = Scene::builder("membrane")
        .description("Two orthogonal fiber families, sigma = 0.15 (paper figure 3a)")
        .domain(RegionSpec::box_nm(
            [-100.0, -100.0, -2.5],
            [100.0, 100.0, 2.5],
        ))
        .material(MaterialSpec::new("polymer", 1.5, 1200.0))
        .family(family("x", [1.0, 0.0, 0.0], [-95.0, 100.0, 2.5]))
        .family(family("y", [0.0, 1.0, 0.0], [100.0, -95.0, 2.5]))
        .base_dir(scenes_dir())
        .build()
        .unwrap();
    assert_eq!(built, shipped("membrane.toml"));
}

#[test]
fn the_composite_and_its_pullout_tests_built_in_code_are_the_shipped_files() {
    let built = composite().base_dir(scenes_dir()).build().unwrap();
    assert_eq!(built, shipped("composite.toml"));

    let outer = RegionSpec::Difference {
        base: Box::new(cylinder([0.0, 0.0, -1.0], 25.0, 22.0)),
        minus: vec![cylinder([0.0, 0.0, -2.0], 20.0, 24.0)],
    };
    let pull = RegionSpec::box_nm([-13.0, -4.0, 18.0], [-5.0, 4.0, 21.0]);
    let pullout = composite()
        .with(|s| s.name = "test3_pullout".into())
        .description("Test 3: CNT pull-out, no van der Waals")
        .bonds(BondsSpec {
            crossover: Crossover::Bonded,
            interface_distance_nm: 1.5,
            ..BondsSpec::default()
        })
        .contact(ContactSpec::default())
        .with_run(RunSpec {
            duration_ns: Some(0.67),
            energy_every: 50,
            frames_ns: vec![0.35],
            checkpoint_every: 20000,
            ..RunSpec::default()
        })
        .boundary(BoundarySpec {
            groups: vec!["chains".into()],
            ..BoundarySpec::fixed("outer", outer)
        })
        .boundary(BoundarySpec {
            groups: vec!["left".into()],
            ..BoundarySpec::velocity("pull", pull, [0.0, 0.0, 25.0])
        })
        .base_dir(scenes_dir());
    assert_eq!(
        pullout.clone().build().unwrap(),
        shipped("test3_pullout.toml")
    );
    // `extends`: a builder from a whole scene, changed and checked again.
    let vdw = SceneBuilder::from(pullout.build().unwrap())
        .with(|s| s.name = "test3_pullout_vdw".into())
        .description("Test 3: CNT pull-out with van der Waals (paper figure 5)")
        .vdw(VdwSpec {
            hamaker_aj: 0.065,
            ..VdwSpec::default()
        })
        .build()
        .unwrap();
    assert_eq!(vdw, shipped("test3_pullout_vdw.toml"));
}

/// `common::PULLED_BLOCK` in code.
fn pulled_block() -> SceneBuilder {
    Scene::builder("input")
        .material(MaterialSpec::new("m", 2.0, 1000.0))
        .block(BlockSpec::new("b", "m", [0.0; 3], [4, 3, 3], 1.0))
        .bonds(BondsSpec {
            horizon_factor: 2.0,
            ..BondsSpec::default()
        })
        .with_run(RunSpec {
            steps: Some(5),
            energy_every: 1,
            ..RunSpec::default()
        })
        .boundary(BoundarySpec::fixed(
            "left",
            RegionSpec::box_nm([-0.5; 3], [0.5, 2.5, 2.5]),
        ))
        .boundary(BoundarySpec::velocity(
            "right",
            RegionSpec::box_nm([2.5, -0.5, -0.5], [3.5, 2.5, 2.5]),
            [1.0, 0.0, 0.0],
        ))
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            3.0,
            [0.0; 3],
            [1.0, 0.0, 0.0],
        ))
}

#[test]
fn a_pulled_block_and_its_changes_are_their_text() {
    assert_eq!(
        pulled_block().build().unwrap(),
        parsed(common::PULLED_BLOCK)
    );
    let built = pulled_block()
        .with(|s| {
            s.materials[0].critical_stretch = f64::INFINITY;
            s.bonds.partial_volume = true;
            s.run.dt_ns = Some(1e-4);
            s.boundary[1] = BoundarySpec::body_force(
                "down",
                RegionSpec::box_nm([2.5, -0.5, -0.5], [3.5, 2.5, 2.5]),
                [0.0, 0.0, -1.0],
            );
        })
        .lammps_data(LammpsDataSpec::new("d", "block.data", &["m"], 1.0))
        .build()
        .unwrap();
    let sets = common::sets(&[
        "materials.0.critical_stretch=inf",
        "bonds.partial_volume=true",
        "run.dt_ns=1e-4",
        "boundary.1={ name = \"down\", kind = \"body_force\", body_force = [0.0, 0.0, -1.0], region = { shape = \"box\", min_nm = [2.5, -0.5, -0.5], max_nm = [3.5, 2.5, 2.5] } }",
        "lammps_data=[{ name = \"d\", path = \"block.data\", materials = [\"m\"], spacing_nm = 1.0 }]",
    ]);
    let read = Scene::from_toml_str(common::PULLED_BLOCK, "pulled", &sets).unwrap();
    assert_eq!(built, read);
}

/// A built scene as TOML (what a run writes to `scene.toml`) reads back
/// to the same scene.
#[test]
fn a_built_scene_as_toml_reads_back_to_itself() {
    for scene in [
        composite().build().unwrap(),
        pulled_block()
            .with(|s| s.materials[0].critical_stretch = f64::INFINITY)
            .vdw(VdwSpec::default())
            .build()
            .unwrap(),
    ] {
        let text = scene.to_toml().unwrap();
        assert_eq!(parsed(&text), scene, "{text}");
    }
}

#[test]
fn constructors_and_defaults_are_the_scene_formats() {
    // A scene of one block and nothing else: every other section at its
    // default; with nothing at all, the same refusal.
    assert_eq!(
        Scene::builder("s")
            .material(MaterialSpec::new("m", 2.0, 1000.0))
            .block(BlockSpec::new("b", "m", [0.0; 3], [2, 2, 2], 1.0))
            .build()
            .unwrap(),
        parsed("name = \"s\"\nmaterials = [{ name = \"m\", youngs_modulus_gpa = 2, density_kg_per_m3 = 1000 }]\nblocks = [{ name = \"b\", material = \"m\", origin_nm = [0, 0, 0], counts = [2, 2, 2], spacing_nm = 1 }]")
    );
    assert_eq!(
        Scene::builder("s").build().unwrap_err().to_string(),
        Scene::from_toml_str("name = \"s\"", "s.toml", &[])
            .unwrap_err()
            .to_string()
    );
    assert_eq!(ContactSpec::default(), section::<ContactSpec>(""));
    assert_eq!(VdwSpec::default(), section::<VdwSpec>(""));
    assert_eq!(RunSpec::default(), section::<RunSpec>(""));
    assert_eq!(BondsSpec::default(), section::<BondsSpec>(""));
    assert_eq!(
        MaterialSpec::new("m", 2.0, 1000.0),
        section("name = \"m\"\nyoungs_modulus_gpa = 2.0\ndensity_kg_per_m3 = 1000.0")
    );
    assert_eq!(
        FamilySpec::straight("f").material("m").nodes_per_fiber(7).spacing_nm(0.5).diameter_nm(1.5).direction([0.0, 1.0, 0.0]).seed_region(RegionSpec::box_nm([0.0; 3], [1.0; 3])),
        section(
            "name = \"f\"\nmaterial = \"m\"\ncount = 1\nnodes_per_fiber = 7\nspacing_nm = 0.5\ndiameter_nm = 1.5\nsigma = 0.0\ndirection = [0.0, 1.0, 0.0]\nseed_region = { shape = \"box\", min_nm = [0, 0, 0], max_nm = [1, 1, 1] }"
        )
    );
    assert_eq!(
        CntSpec::new("t", "m", [1.0, 2.0, 3.0], 10.0, 2.0, 0.5, 12),
        section(
            "name = \"t\"\nmaterial = \"m\"\nbase_nm = [1.0, 2.0, 3.0]\nlength_nm = 10.0\ndiameter_nm = 2.0\nring_spacing_nm = 0.5\nnodes_per_ring = 12"
        )
    );
    assert_eq!(
        BoundarySpec::velocity(
            "v",
            RegionSpec::around([1.0, 2.0, 3.0], 0.25),
            [1.0, 0.0, 0.0]
        ),
        section(
            "name = \"v\"\nkind = \"velocity\"\nvelocity_nm_per_ns = [1.0, 0.0, 0.0]\nregion = { shape = \"box\", min_nm = [0.75, 1.75, 2.75], max_nm = [1.25, 2.25, 3.25] }"
        )
    );
}

/// The error of `build` for a bad value is the error of the same value in
/// a scene file: the field's dotted path and the value.
#[test]
fn a_bad_value_is_the_same_error_naming_the_field() {
    let base = || {
        Scene::builder("bad")
            .material(MaterialSpec::new("m", 2.0, 1000.0))
            .block(BlockSpec::new("b", "m", [0.0; 3], [3, 3, 3], 1.0))
    };
    let text = |extra: &str| {
        format!(
            "name = \"bad\"\n[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 2.0\ndensity_kg_per_m3 = 1000.0\n[[blocks]]\nname = \"b\"\nmaterial = \"m\"\norigin_nm = [0.0, 0.0, 0.0]\ncounts = [3, 3, 3]\nspacing_nm = 1.0\n{extra}"
        )
    };
    let cases: Vec<(SceneBuilder, String, &str)> = vec![
        (
            base().with(|s| s.materials[0].density_kg_per_m3 = -1.0),
            text("").replace("1000.0", "-1.0"),
            "materials[0].density_kg_per_m3",
        ),
        (
            base().bonds(BondsSpec {
                horizon_factor: 0.5,
                ..BondsSpec::default()
            }),
            text("[bonds]\nhorizon_factor = 0.5"),
            "bonds.horizon_factor",
        ),
        (
            base().with_run(RunSpec {
                steps: Some(10),
                duration_ns: Some(1.0),
                ..RunSpec::default()
            }),
            text("[run]\nsteps = 10\nduration_ns = 1.0"),
            "run",
        ),
        (
            base().contact(ContactSpec {
                range_nm: -1.0,
                ..ContactSpec::default()
            }),
            text("[contact]\nrange_nm = -1.0"),
            "contact.range_nm",
        ),
        (
            base().block(BlockSpec::new("c", "steel", [9.0; 3], [2, 2, 2], 1.0)),
            text("[[blocks]]\nname = \"c\"\nmaterial = \"steel\"\norigin_nm = [9.0, 9.0, 9.0]\ncounts = [2, 2, 2]\nspacing_nm = 1.0"),
            "blocks[1].material",
        ),
    ];
    for (builder, text, field) in cases {
        let built = builder.build().expect_err(field).to_string();
        let read = Scene::from_toml_str(&text, "bad.toml", &[])
            .expect_err(field)
            .to_string();
        assert_eq!(built, read, "{field}");
        assert!(built.contains(field), "{field}: {built}");
    }
}
