//! `perinet study`: a grid of runs of one scene, measured and fitted
//! ([`perinet::io::study`]).

use crate::run_cmd::set_threads;
use perinet::io::study::{run_study, RunEvent, Study, StudyOptions};
use std::path::PathBuf;

/// The arguments of `perinet study`.
#[derive(clap::Args)]
#[command(
    after_help = "Runs the base scene of STUDY.toml for every setting of its grid of --set overrides and every seed, each into DIR/runs/sNNN_seedS (a finished run of the same scene there is reused; a partial one is rerun; a finished run of another scene is refused unless --force), measures each run's load-displacement record, and writes DIR/study.csv, summary.csv, fits.json, fits.csv and plots/*.png. Exit status: 0 done; 2 a bad study file or scene, a run that failed or cannot be measured, or an input/output error (no study tables are left then). docs/cli.md has the file format and the definitions."
)]
pub(crate) struct StudyArgs {
    /// Study file (TOML).
    study: PathBuf,
    /// The study's directory.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads of each run (default: all cores; at most 4 × the
    /// cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Rerun a finished run whose recorded scene differs from the one the
    /// study would run (refused otherwise).
    #[arg(long)]
    force: bool,
}

/// `perinet study`: the runs, a line per run on stdout, the tables.
pub(crate) fn study_cmd(a: StudyArgs) -> anyhow::Result<()> {
    if let Some(t) = a.threads {
        set_threads(t)?;
    }
    let study = Study::read(&a.study)?;
    let opts = StudyOptions {
        out: a.out.clone(),
        force: a.force,
    };
    let mut out = crate::Stdout::new();
    let mut failed = None;
    let rows = run_study(&study, &opts, &mut |e| {
        let line = match e {
            RunEvent::Reused { setting, seed, dir } => {
                format!("setting {setting} seed {seed}: reused {dir}")
            }
            RunEvent::Ran {
                setting,
                seed,
                dir,
                wall_seconds,
            } => {
                format!("setting {setting} seed {seed}: ran {dir} in {wall_seconds:.2} s")
            }
        };
        if let Err(e) = out.line(line) {
            failed.get_or_insert(e);
        }
    })?;
    if let Some(e) = failed {
        return Err(e);
    }
    out.line(format_args!(
        "{} runs; tables in {}",
        rows.len(),
        a.out.join("study.csv").display()
    ))?;
    Ok(())
}
