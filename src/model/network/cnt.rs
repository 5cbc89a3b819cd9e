//! Carbon nanotubes as tubes of nodes: rings along an axis.

use crate::base::geometry::Vec3;
use crate::input::scene::CntSpec;

/// Node positions (nm) of a CNT and the volume of each node (nm³).
///
/// Rings sit at `base + k·Δ·axis`, k = 0..=floor(L/Δ) (Δ the ring spacing);
/// node j of a ring at angle 2πj/n. The wall is a shell of thickness t, so a
/// node stands for π D t Δ / n of material.
pub fn cnt_nodes(c: &CntSpec) -> (Vec<Vec3>, f64) {
    let axis = Vec3::new(c.axis[0], c.axis[1], c.axis[2]).normalize();
    let base = Vec3::new(c.base_nm[0], c.base_nm[1], c.base_nm[2]);
    // Two unit vectors normal to the axis.
    let helper = if axis.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let e1 = axis.cross(&helper).normalize();
    let e2 = axis.cross(&e1);
    let rings = (c.length_nm / c.ring_spacing_nm + 1e-9).floor() as usize + 1;
    let r = c.diameter_nm / 2.0;
    let n = c.nodes_per_ring;
    let mut pts = Vec::with_capacity(rings * n);
    for k in 0..rings {
        let center = base + axis * (k as f64 * c.ring_spacing_nm);
        for j in 0..n {
            let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
            pts.push(center + (e1 * a.cos() + e2 * a.sin()) * r);
        }
    }
    let vol =
        std::f64::consts::PI * c.diameter_nm * c.wall_thickness_nm * c.ring_spacing_nm / n as f64;
    (pts, vol)
}
