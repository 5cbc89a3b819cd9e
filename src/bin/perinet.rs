//! The `perinet` command line.

use anyhow::Context;
use clap::{Parser, Subcommand};
use perinet::{network, output, scene::Scene};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "perinet", version, about = "Peridynamic 3-D nanofiber networks and CNT composites")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a scene's fiber network and write nodes.csv, fibers.vtk,
    /// stats.json and preview.png into DIR.
    Generate {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Seed (overrides the scene's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Override a scene value by dotted path, e.g. families.0.sigma=0.3 (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<String>,
    },
}

fn load_scene(path: &PathBuf, seed: Option<u64>, set: &[String]) -> anyhow::Result<Scene> {
    let mut sets = set.to_vec();
    if let Some(s) = seed {
        sets.push(format!("seed={s}"));
    }
    Ok(Scene::from_file(path, &sets)?)
}

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Generate { scene, out, seed, set } => {
            let sc = load_scene(&scene, seed, &set)?;
            let net = network::generate(&sc).with_context(|| format!("generating {}", scene.display()))?;
            output::write_network(&out, &net)?;
            let s = &net.stats;
            println!(
                "{}: {} nodes, {} fibers ({} cut short), {} CNTs -> {}",
                sc.name,
                s.nodes,
                s.fibers,
                s.fibers_cut_short,
                s.cnts,
                out.display()
            );
            if let Some(v) = s.volume_fraction {
                println!("fiber volume fraction {:.3}", v);
            }
        }
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
