//! The time to write one VTK frame of a scene in each `run.frame_format`,
//! on 1 and 2 threads: the best of `REPS` writes of the state at step 0
//! (`perinet::io::output::run_files::write_frame_vtk`, the writer a run
//! calls, with its atomic rename and fsync) into `DIR`, and the file's
//! size. For the 10⁶-node membrane, with `DIR` in memory (tmpfs) so that
//! the disk does not set the time:
//!
//! `cargo run --release --example frame_write -- scenes/membrane_1m.toml /dev/shm/frames`
use perinet::input::scene::{FrameFormat, Scene};
use perinet::io::output::run_files::write_frame_vtk;
use perinet::sim::Simulation;
use std::time::Instant;

/// Writes timed per format and thread count.
const REPS: usize = 5;

fn main() -> perinet::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(scene), Some(dir)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: frame_write SCENE.toml DIR");
        std::process::exit(2);
    };
    let scene = Scene::from_file(std::path::Path::new(scene), &[])?;
    let sim = Simulation::from_scene(&scene)?;
    let damage = sim.damage();
    let dir = std::path::Path::new(dir);
    std::fs::create_dir_all(dir).map_err(|e| perinet::Error::io(dir, e))?;
    println!("{} nodes; best of {REPS} writes", sim.model().len());
    for (name, format) in [
        ("ascii", FrameFormat::Ascii),
        ("binary", FrameFormat::Binary),
        ("vtp", FrameFormat::Vtp),
        ("vtu", FrameFormat::Vtu),
    ] {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool");
            let path = dir.join(format!("frame.{name}"));
            let mut best = f64::INFINITY;
            for _ in 0..REPS {
                let t = Instant::now();
                pool.install(|| write_frame_vtk(&path, &sim, &damage, format))?;
                best = best.min(t.elapsed().as_secs_f64());
            }
            let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            println!(
                "{name:7} {threads} thread(s): {best:.3} s, {:.1} MB, {:.0} MB/s",
                bytes as f64 / 1e6,
                bytes as f64 / 1e6 / best
            );
            std::fs::remove_file(&path).map_err(|e| perinet::Error::io(&path, e))?;
        }
    }
    Ok(())
}
