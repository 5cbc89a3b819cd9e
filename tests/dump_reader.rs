//! The dump reader refuses an atom count the file cannot hold before it
//! allocates for it (a count of 1e12 or 2^64 − 1 would otherwise abort
//! with "capacity overflow" or an allocation failure).

use perinet::formats::dump::parse_dump;
use std::process::Command;

fn header(n: &str) -> String {
    format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x\n1 0.5\n"
    )
}

#[test]
fn huge_atom_counts_are_refused_not_allocated() {
    for n in ["1000000000000", "18446744073709551615", "2"] {
        let e = parse_dump(&header(n), "huge.dump").expect_err(n);
        let msg = e.to_string();
        assert!(
            msg.contains("huge.dump")
                && msg.contains("line 4")
                && msg.contains(&format!("NUMBER OF ATOMS = {n}"))
                && msg.contains("only 1 lines left"),
            "{msg}"
        );
    }
    // The count that fits still reads.
    let ok = parse_dump(&header("1"), "ok.dump").unwrap();
    assert_eq!(ok[&0].rows, vec![vec![1.0, 0.5]]);
    // Beyond u64: not an integer.
    let e = parse_dump(&header("18446744073709551616"), "big.dump").unwrap_err();
    assert!(
        e.to_string()
            .contains("atom count is not an integer: `18446744073709551616`"),
        "{e}"
    );
    // A frame of another kind (a `dump local`'s entries): the line that is
    // not the header, with what it is.
    let local = header("1").replace("ATOMS", "ENTRIES");
    let e = parse_dump(&local, "local.dump").unwrap_err().to_string();
    assert!(
        e.contains("local.dump")
            && e.contains("line 3")
            && e.contains("expected `ITEM: NUMBER OF ATOMS`, found `ITEM: NUMBER OF ENTRIES`"),
        "{e}"
    );
}

#[test]
fn compare_exits_2_on_a_huge_atom_count() {
    let d = std::env::temp_dir().join(format!("perinet_dump_reader_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("huge.dump");
    std::fs::write(&p, header("18446744073709551615")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(&p)
        .arg(&p)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("huge.dump") && err.contains("NUMBER OF ATOMS"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

fn frame(step: u64, rows: &[&str]) -> String {
    let mut s = format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x\n",
        rows.len()
    );
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

#[test]
fn duplicate_ids_and_conflicting_steps_are_refused() {
    // Two rows of atom 1 are refused (read, a dump with the same rows would
    // compare equal).
    let e = parse_dump(&frame(5, &["1 0.5", "1 0.7"]), "dup.dump").unwrap_err();
    assert!(
        e.to_string()
            .contains("timestep 5: atom id 1 appears twice"),
        "{e}"
    );
    // The same step twice: the same frame is fine, another is refused.
    let same = frame(5, &["1 0.5", "2 0.7"]);
    let twice = parse_dump(&format!("{same}{same}"), "twice.dump").unwrap();
    assert_eq!(twice.len(), 1);
    let other = frame(5, &["1 0.5", "2 0.8"]);
    let e = parse_dump(&format!("{same}{other}"), "twice.dump").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("twice.dump")
            && msg.contains("line 12")
            && msg.contains("timestep 5 appears twice"),
        "{msg}"
    );
}

#[test]
fn a_non_finite_field_names_the_atom_by_its_own_dumps_id_column() {
    // The second dump puts `x` before `id`: the atom with the NaN is id 2,
    // which the first dump's id column index (0) would misread as 0.7.
    let a = frame(5, &["1 0.5", "2 0.7"]);
    let b = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS x id\n0.5 1\nnan 2\n";
    let (a, b) = (
        parse_dump(&a, "a.dump").unwrap(),
        parse_dump(b, "b.dump").unwrap(),
    );
    let c = perinet::interop::lammps::compare::compare(&a, &b);
    let msg = c.errors.join("\n");
    assert!(msg.contains("of atom id 2 is NaN"), "{msg}");
}
