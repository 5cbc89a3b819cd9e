//! Fiber bending (issue 31 item 2; validation/NETWORKS.md "Fiber
//! bending"): a single fiber as a cantilever, relaxed quasi-statically
//! under a small tip load, against Euler–Bernoulli δ = P L³/(3EI):
//! straight, a planar sine and wavy (Eq. 1, σ = 0.15), with and without
//! `[bending]`,
//! and the convergence of the straight one in the node count.
//!
//! `cargo run --release --example fiber_bending`

use perinet::verify::analytic::bending::{discrete_tip_deflection, measure_cantilever, Cantilever};

fn row(what: &str, c: &Cantilever) -> perinet::Result<()> {
    let d = measure_cantilever(c)?;
    println!(
        "{what:<34} N = {:>3}  converged {:<5}  iterations {:>8}  residual {:.2e}  tip ({:+.4e}, {:+.4e}, {:+.4e}) nm  EI_measured/EI_beam {:.6e}",
        c.nodes,
        d.converged,
        d.iterations,
        d.residual,
        d.tip_nm.x,
        d.tip_nm.y,
        d.tip_nm.z,
        d.ei_measured / c.ei_beam()
    );
    Ok(())
}

fn main() -> perinet::Result<()> {
    let base = Cantilever::straight(50);
    println!(
        "P = {:e} nN, d = 1 nm, E = 2 GPa, EI_beam = {:.6e} nN nm^2, m = 3",
        base.load_nn,
        base.ei_beam()
    );
    row(
        "straight, no bending term",
        &Cantilever {
            bending: false,
            max_iterations: 200_000,
            ..base
        },
    )?;
    row("straight, bending term", &base)?;
    for bending in [false, true] {
        let sine = Cantilever {
            sine_nm: Some((2.0, 20.0)),
            bending,
            ..base
        };
        row(&format!("sine a=2 nm l=20 nm, bending {bending}"), &sine)?;
    }
    for seed in [1, 2, 3] {
        let wavy = Cantilever {
            sigma: 0.15,
            seed,
            ..base
        };
        row(
            &format!("wavy s=0.15 seed {seed}, no bending"),
            &Cantilever {
                bending: false,
                ..wavy
            },
        )?;
        row(&format!("wavy s=0.15 seed {seed}, bending"), &wavy)?;
    }
    println!("convergence (straight, bending term, fixed L = 47.5 nm):");
    for n in [6, 9, 15, 27, 51, 99] {
        let ell = 47.5 / (n as f64 - 2.5);
        let c = Cantilever {
            spacing_nm: ell,
            diameter_nm: 1.0,
            ..Cantilever::straight(n)
        };
        let d = measure_cantilever(&c)?;
        let beam = c.load_nn * d.length_nm.powi(3) / (3.0 * c.ei_beam());
        let exact = discrete_tip_deflection(&c);
        println!(
            "  N = {n:>3}  l = {ell:.4} nm  delta = {:.9e} nm  delta/beam - 1 = {:+.3e}  delta/discrete - 1 = {:+.3e}  iterations {}",
            d.tip_nm.y,
            d.tip_nm.y / beam - 1.0,
            d.tip_nm.y / exact - 1.0,
            d.iterations
        );
    }
    Ok(())
}
