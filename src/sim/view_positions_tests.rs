//! The pair views' positions (`forces::pair_view`), tested here because
//! the model is built from a scene, a layer above the force terms.

use crate::base::geometry::Vec3;
use crate::base::neighbors::VerletList;
use crate::input::scene::Scene;
use crate::model::Model;
use crate::physics::forces::pair_view::{can_reach, PairView};

/// A view made at a list build keeps no positions: its refreshes, skins
/// and rows are those of a view that keeps a copy, through list
/// rebuilds and refreshes between them, on a membrane whose nodes move
/// at speeds that vary in time.
#[test]
fn a_view_on_the_lists_positions_refreshes_as_one_with_its_own_copy() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let sets = [
        "families.0.count=3".to_string(),
        "families.1.count=3".to_string(),
    ];
    let scene = Scene::from_file(&root.join("scenes/test1_stretch_vdw.toml"), &sets).unwrap();
    let model = Model::from_scene(&scene).unwrap();
    let x0 = model.nodes.position.clone();
    let mut list = VerletList::new(2.0, 1.0);
    let (mut shared, mut own) = (PairView::default(), PairView::owning_copy());
    let keep = |_: usize, _: usize, r2: f64, s: f64| can_reach(r2, 2.0, s);
    let (mut shared_makes, mut at_builds, mut builds) = (0, 0, 0);
    let mut pos = x0.clone();
    for step in 0..400 {
        // Slow at first (the views shrink), then a fast spell, then
        // slow again; each node along its own direction.
        let speed = if (150..220).contains(&step) {
            0.15
        } else {
            0.002
        };
        for (i, p) in pos.iter_mut().enumerate() {
            let a = i as f64 * 0.7;
            *p += Vec3::new(a.sin(), a.cos(), 0.3 * (2.0 * a).sin()) * speed;
        }
        let before = list.builds;
        list.update(&pos);
        builds += list.builds - before;
        let (id_s, id_o) = (shared.probe().1, own.probe().1);
        shared.refresh(&list, &model, &pos, keep);
        own.refresh(&list, &model, &pos, keep);
        let ((skin_s, evals_s, made_at_list, _), (skin_o, evals_o, own_shared, own_at)) =
            (shared.probe(), own.probe());
        assert_eq!(skin_s, skin_o, "step {step}: skin");
        assert_eq!(evals_s, evals_o, "step {step}: evaluations");
        if evals_s == 0 && id_s != 0 {
            shared_makes += 1;
            assert!(evals_o == 0 && id_o != 0);
            at_builds += usize::from(made_at_list);
        }
        assert_eq!(shared.len(), own.len(), "step {step}: pairs");
        for i in 0..pos.len() + 2 {
            let (a, b) = (shared.row(i), own.row(i));
            assert!(
                a.iter().map(|e| e.j).eq(b.iter().map(|e| e.j)),
                "step {step}, row {i}"
            );
        }
        assert!(own_at == pos.len() && !own_shared);
    }
    // Both kinds of making happened: at list builds (no copy) and
    // between them (a copy).
    assert!(builds >= 3, "{builds} list builds");
    assert!(at_builds >= 2, "{at_builds} views made at a list build");
    assert!(
        shared_makes > at_builds,
        "{shared_makes} makes, {at_builds} at builds"
    );
}
