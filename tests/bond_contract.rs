//! The safety contract of the vectorised bond loop (`forces/bond_avx2.rs`
//! gathers partner positions and parameters without bounds checks): the
//! public API cannot hand it an out-of-range index. A bond family's
//! partners are below its node count by construction
//! ([`BondFamily::new`] refuses others; the fields are private), and the
//! bond term asserts that the positions it is given cover that count.

mod common;

use perinet::base::geometry::Vec3;
use perinet::input::scene::BreakRule;
use perinet::model::{BondEntry, BondFamily, BondKind, Model};
use perinet::physics::forces::{BondForce, EvalCtx, ForceTerm};

fn entry(partner: u32) -> BondEntry {
    BondEntry {
        partner,
        r0: 1.0,
        len: 1.0,
        coef: 1.0,
        s0: 0.1,
    }
}

#[test]
fn a_family_with_a_partner_outside_its_nodes_is_refused() {
    // Three nodes: partners 0..=2 are accepted, 3 is not.
    let ok = BondFamily::new(
        BondKind::Fiber,
        vec![vec![entry(1)], vec![entry(0), entry(2)], vec![entry(1)]],
    )
    .expect("a consistent family");
    assert_eq!(ok.node_count(), 3);
    assert_eq!(ok.entries(), 4);
    assert_eq!(ok.partners(), &[1, 0, 2, 1]);
    let err = BondFamily::new(
        BondKind::Fiber,
        vec![vec![entry(1)], vec![entry(0), entry(3)], vec![entry(1)]],
    )
    .expect_err("partner 3 of a 3-node family");
    let msg = err.to_string();
    assert!(msg.contains("node 1") && msg.contains("= 3"), "{msg}");
    let err = BondFamily::new(BondKind::Fiber, vec![vec![entry(u32::MAX)]]).unwrap_err();
    assert!(err.to_string().contains("4294967295"), "{err}");
}

fn chain_model(n: usize) -> Model {
    common::model(common::chain(n))
}

fn eval_with(model: &Model, pos: &[Vec3]) {
    let mut f = vec![Vec3::zeros(); pos.len()];
    let mut e = vec![0.0; pos.len()];
    let ctx = EvalCtx {
        allow_breaking: true,
        rule: BreakRule::Perinet,
        want_energy: true,
        pairs: None,
    };
    let mut states = perinet::physics::forces::bond_states(model, false);
    BondForce.add_forces((model, &mut states), pos, &mut f, &mut e, &ctx);
}

#[test]
fn the_bond_term_takes_positions_of_its_model() {
    let model = chain_model(20);
    eval_with(&model, &model.nodes.position);
}

#[test]
#[should_panic(expected = "bond families cover")]
fn the_bond_term_refuses_fewer_positions_than_nodes() {
    let model = chain_model(20);
    eval_with(&model, &model.nodes.position[..10]);
}

#[test]
#[should_panic(expected = "bond families cover")]
fn the_bond_term_refuses_more_positions_than_nodes() {
    let model = chain_model(20);
    let mut pos = model.nodes.position.clone();
    pos.extend_from_slice(&model.nodes.position);
    eval_with(&model, &pos);
}
