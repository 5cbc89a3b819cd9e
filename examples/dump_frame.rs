//! The time and memory of one dump frame of N nodes (validation/PERF.md,
//! "Dump frame"): `cargo run --release --example dump_frame -- MODE N
//! FILE`, MODE `stream` (perinet's writer, [`write_frame`]: chunks of rows
//! formatted in parallel into reused buffers, streamed to FILE, flushed
//! to disk unless it is `/dev/null`) or
//! `string` (the same bytes built as one String of the whole frame and an
//! allocation per row, as the writer was before it streamed; its box
//! lines are fixed, the rest the same bytes). The nodes
//! hold full-precision doubles of a membrane's magnitudes (positions up
//! to 2000 nm, velocities of a few nm/ns, force densities of 1e-4
//! nN/nm³), from a fixed sequence; the threads are rayon's
//! (`RAYON_NUM_THREADS`). Prints the wall and CPU seconds of the write
//! (the file flushed) and the bytes; `/usr/bin/time -v` gives the peak
//! memory. On a loaded machine the CPU seconds are the figure to trust.
//! `dump_frame check N` compares the dump's number formatting with Rust's
//! `{}` on 2N random values.

use perinet::base::geometry::Vec3;
use perinet::base::units::{to_nano, LammpsUnits, Quantity};
use perinet::formats::dump::{write_frame, write_shortest, DumpAtoms, DumpLayout};
use std::io::Write;
use std::time::Instant;

/// The frame as one String, a `format!` per row: the writer's bytes
/// before it streamed (its nano columns `id type x y z vx vy vz fx fy fz
/// c_damage`, the time item first).
fn as_string(a: &DumpAtoms) -> String {
    let n = a.pos.len();
    let mut s = String::with_capacity(64 + n * 160);
    s.push_str(&format!(
        "ITEM: TIME\n{}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n",
        a.time_ns, a.step
    ));
    for _ in 0..3 {
        s.push_str("0 2000\n");
    }
    s.push_str("ITEM: ATOMS id type x y z vx vy vz fx fy fz c_damage\n");
    for i in 0..n {
        let (p, v) = (a.pos[i], a.vel[i]);
        let f = a.force[i].map(|x| to_nano(Quantity::ForceDensity, x));
        s.push_str(&format!(
            "{} {} {} {} {} {} {} {} {} {} {} {}\n",
            i + 1,
            a.material[i] + 1,
            p.x,
            p.y,
            p.z,
            v.x,
            v.y,
            v.z,
            f.x,
            f.y,
            f.z,
            a.damage[i]
        ));
    }
    s
}

/// `write_shortest` against `{}` on `n` random bit patterns and `n`
/// random values in ±1000: the count of differences (0 expected).
fn check(n: usize) {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut b = Vec::new();
    let mut bad = 0usize;
    for _ in 0..n {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        for x in [
            f64::from_bits(s),
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2000.0 - 1000.0,
        ] {
            b.clear();
            write_shortest(&mut b, x);
            if b != format!("{x}").as_bytes() {
                bad += 1;
                eprintln!("{x:e}: {} against {x}", String::from_utf8_lossy(&b));
            }
        }
    }
    println!("check: {} values, {bad} differ from {{}}", 2 * n);
}

/// The process's user + system CPU time so far, s (/proc/self/stat
/// fields 14 and 15, in clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = after
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: dump_frame stream|string N FILE, or dump_frame check N";
    let mode = args.get(1).expect(usage).clone();
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).expect(usage);
    if mode == "check" {
        return check(n);
    }
    let path = args.get(3).expect(usage).clone();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut v3 = |s: f64| Vec3::new(next() * s, next() * s, next() * s);
    let pos: Vec<Vec3> = (0..n).map(|_| v3(2000.0)).collect();
    let vel: Vec<Vec3> = (0..n).map(|_| v3(3.0)).collect();
    let force: Vec<Vec3> = (0..n).map(|_| v3(1e-4)).collect();
    let material: Vec<u32> = (0..n).map(|i| (i % 2) as u32).collect();
    let body: Vec<u32> = (0..n).map(|i| (i / 1000) as u32).collect();
    let damage: Vec<f64> = (0..n)
        .map(|i| if i % 97 == 0 { 0.125 } else { 0.0 })
        .collect();
    let a = DumpAtoms {
        step: 1000,
        time_ns: 0.5,
        pos: &pos,
        vel: &vel,
        force: &force,
        material: &material,
        body: &body,
        damage: &damage,
        nbond: None,
    };
    let names = DumpLayout::default_columns("c_damage", false);
    let layout = DumpLayout::new(&names, "c_damage", LammpsUnits::Nano, false).expect("layout");
    let mut file = std::fs::File::create(&path).expect("the file");
    let cpu0 = cpu_seconds();
    let t = Instant::now();
    match mode.as_str() {
        "stream" => write_frame(&mut file, &a, &layout, true).expect("written"),
        "string" => file.write_all(as_string(&a).as_bytes()).expect("written"),
        _ => panic!("{usage}"),
    }
    if path != "/dev/null" {
        file.sync_data().expect("flushed");
    }
    let secs = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let bytes = match mode.as_str() {
        _ if path != "/dev/null" => std::fs::metadata(&path).expect("the file").len(),
        _ => 0,
    };
    println!(
        "{mode}: {n} nodes, {bytes} bytes in {secs:.3} s wall, {cpu:.2} s CPU, on {} threads",
        rayon::current_num_threads()
    );
}
