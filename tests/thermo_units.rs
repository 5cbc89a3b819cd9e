//! `perinet run`'s thermo-like output in a deck's units (issue 28): the
//! `--log` file (whose rows are the progress rows') of a LAMMPS deck is in
//! the deck's system, named in its column line; `energy.csv` stays in
//! perinet's units for every run. A scene of perinet's own logs ns and aJ
//! as before, byte for byte (tests/cli_flags.rs, the log's test). The decks are `lammps_inputs/units_si`
//! and `units_nano`: one physical deck in two systems (tests/lammps_units.rs).

mod common;

use std::path::{Path, PathBuf};

/// The column line of an si deck's log.
const SI_COLUMNS: &str = "step time_s dt_s kinetic_J potential_J residual_J broken_bonds";
/// The column line of a nano deck's log: LAMMPS nano energy is
/// ag·nm²/ns² = 1e-21 J, a zJ (perinet's aJ is 1e-18 J).
const NANO_COLUMNS: &str = "step time_ns dt_ns kinetic_zJ potential_zJ residual_zJ broken_bonds";

/// A `--log` file: its title line, column line and rows (`#` lines left
/// out).
struct Log {
    title: String,
    columns: String,
    rows: Vec<Vec<f64>>,
}

fn read_log(path: &Path) -> Log {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let title = lines.next().expect("a title line").to_string();
    let columns = lines.next().expect("a column line").to_string();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(' ').map(|w| w.parse().expect("a number")).collect())
        .collect();
    for r in &rows {
        assert_eq!(r.len(), 7, "{r:?}");
    }
    Log {
        title,
        columns,
        rows,
    }
}

/// `energy.csv`: its header and its rows as numbers.
fn energy_csv(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(dir.join("energy.csv")).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// Column `name` of `energy.csv`'s rows.
fn csv_col(csv: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let i = csv.0.iter().position(|h| h == name).expect(name);
    csv.1.iter().map(|r| r[i]).collect()
}

/// Whether `got` is `want` within `tol` relative; a `want` of 0 only by
/// 0 itself. NaN is never close.
fn close(got: f64, want: f64, tol: f64) -> bool {
    if want == 0.0 {
        got == 0.0
    } else {
        ((got - want) / want).abs() <= tol
    }
}

/// A scratch directory `name` holding the `units_<system>` deck as
/// `in.lammps`.
fn deck_dir(name: &str, system: &str) -> PathBuf {
    let d = common::tmp_dir(name);
    let deck = common::manifest(&format!("lammps_inputs/units_{system}/in.lammps"));
    std::fs::copy(deck, d.join("in.lammps")).unwrap();
    d
}

/// Runs `perinet ARGS` in `d`, which must exit 0.
fn ok(d: &Path, args: &[&str]) {
    let o = common::perinet(args, d);
    assert_eq!(
        o.status.code(),
        Some(0),
        "perinet {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Runs the `units_<system>` deck into `name/o` with `--log run.log`
/// (and `extra`): the directory.
fn run_deck(name: &str, system: &str, extra: &[&str]) -> PathBuf {
    let d = deck_dir(name, system);
    let args = [
        &[
            "run",
            "in.lammps",
            "--out",
            "o",
            "--quiet",
            "--log",
            "run.log",
        ][..],
        extra,
    ]
    .concat();
    ok(&d, &args);
    d
}

/// The deck's `timestep`, in its time unit.
fn deck_timestep(d: &Path) -> f64 {
    let text = std::fs::read_to_string(d.join("in.lammps")).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("timestep "))
        .expect("a timestep line");
    line["timestep ".len()..].trim().parse().unwrap()
}

/// An si deck's log is in s and J: its time is step × the deck's
/// timestep (s), its kinetic and potential energies the nano deck's
/// perinet energies (aJ) × 1e-18, each to 1e-12 relative; a factor of 10
/// off fails the same checks. The rows come at the deck's `thermo 50`,
/// and `energy.csv` keeps perinet's units and schema.
#[test]
fn an_si_deck_logs_seconds_and_joules() {
    let si = run_deck("si", "si", &[]);
    let nano = run_deck("si_nano", "nano", &[]);
    let log = read_log(&si.join("run.log"));
    assert_eq!(log.title, "# perinet run log: in.lammps -> o");
    assert_eq!(log.columns, SI_COLUMNS);
    let dt_s = deck_timestep(&si);
    assert_eq!(dt_s, 5e-14, "the si deck's timestep");
    let steps: Vec<u64> = log.rows.iter().map(|r| r[0] as u64).collect();
    assert_eq!(
        steps,
        (0..=400).step_by(50).collect::<Vec<u64>>(),
        "thermo 50"
    );
    let csv = energy_csv(&nano.join("o"));
    let (kin_aj, tot_aj) = (csv_col(&csv, "kinetic"), csv_col(&csv, "total"));
    assert_eq!(kin_aj.len(), log.rows.len(), "one row per energy.csv row");
    for (i, r) in log.rows.iter().enumerate() {
        let t_want = r[0] * dt_s;
        let (ke_want, pe_want) = (kin_aj[i] * 1e-18, (tot_aj[i] - kin_aj[i]) * 1e-18);
        assert!(close(r[1], t_want, 1e-12), "time {r:?} vs {t_want}");
        assert!(close(r[2], dt_s, 1e-12), "dt {r:?}");
        assert!(close(r[3], ke_want, 1e-12), "kinetic {r:?} vs {ke_want}");
        assert!(close(r[4], pe_want, 1e-12), "potential {r:?} vs {pe_want}");
        // Negative control: the same checks catch a factor of 10.
        assert!(ke_want > 0.0, "a moving block: {r:?}");
        assert!(!close(r[3], 10.0 * ke_want, 1e-12) && !close(r[3], ke_want / 10.0, 1e-12));
        assert!(!close(r[2], 10.0 * dt_s, 1e-12) && !close(r[2], dt_s / 10.0, 1e-12));
        if r[0] > 0.0 {
            assert!(!close(r[1], 10.0 * t_want, 1e-12));
        }
    }
    assert!(log.rows.iter().any(|r| r[4] != 0.0), "some strain energy");
    // energy.csv: perinet's units (aJ) and one schema in both systems.
    let csv_si = energy_csv(&si.join("o"));
    assert_eq!(csv_si.0, csv.0, "one energy.csv schema");
    for (a, b) in csv_col(&csv_si, "kinetic").iter().zip(&kin_aj) {
        assert!(close(*a, *b, 1e-12), "energy.csv kinetic in aJ: {a} vs {b}");
    }
    let units: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(si.join("o/units.json")).unwrap()).unwrap();
    assert_eq!(units["energy.csv"]["kinetic"], "aJ");
    assert_eq!(units["energy.csv"]["time"], "ns");
}

/// A units-nano deck logs LAMMPS nano units: time in ns (perinet's
/// number), energies in zJ = 1e-21 J, 1000 × perinet's aJ of its own
/// `energy.csv`, not the aJ number.
#[test]
fn a_nano_deck_logs_zeptojoules_not_attojoules() {
    let d = run_deck("nano", "nano", &[]);
    let log = read_log(&d.join("run.log"));
    assert_eq!(log.columns, NANO_COLUMNS);
    let csv = energy_csv(&d.join("o"));
    let (time, kin, res) = (
        csv_col(&csv, "time"),
        csv_col(&csv, "kinetic"),
        csv_col(&csv, "residual"),
    );
    assert_eq!(time.len(), log.rows.len());
    assert!(log.rows.len() >= 9);
    for (i, r) in log.rows.iter().enumerate() {
        assert_eq!(r[1].to_bits(), time[i].to_bits(), "time in ns: {r:?}");
        assert_eq!(
            r[3].to_bits(),
            (kin[i] * 1000.0).to_bits(),
            "kinetic: {r:?}"
        );
        assert_eq!(
            r[5].to_bits(),
            (res[i] * 1000.0).to_bits(),
            "residual: {r:?}"
        );
        assert!(kin[i] > 0.0 && !close(r[3], kin[i], 1e-3), "not aJ: {r:?}");
    }
}

/// A deck's log is the same bytes on 1 and 2 threads, and a resumed
/// deck run logs in the deck's units the rows the whole run logs.
#[test]
fn deck_logs_are_thread_independent_and_resume_in_the_decks_units() {
    let one = run_deck("threads1", "si", &["--threads", "1"]);
    let two = run_deck("threads2", "si", &["--threads", "2"]);
    let text = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(text(&one, "run.log"), text(&two, "run.log"));
    let d = run_deck("resumed", "si", &["--steps", "200"]);
    ok(
        &d,
        &[
            "run", "--resume", "o", "--steps", "400", "--quiet", "--log", "more.log",
        ],
    );
    let (first, more) = (read_log(&d.join("run.log")), read_log(&d.join("more.log")));
    assert_eq!(
        more.columns, SI_COLUMNS,
        "the resume logs in the deck's units"
    );
    let whole = read_log(&one.join("run.log"));
    let joined: Vec<&Vec<f64>> = first.rows.iter().chain(&more.rows).collect();
    let last = |rows: &[&Vec<f64>]| rows.last().map(|r| r[0]);
    assert_eq!(last(&joined), Some(400.0));
    for r in &joined {
        let w = whole
            .rows
            .iter()
            .find(|w| w[0] == r[0])
            .expect("a step of the whole run");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(r), bits(w), "step {}", r[0]);
    }
    assert!(
        more.rows.iter().any(|r| r[0] > 200.0),
        "the resume logged rows"
    );
}
