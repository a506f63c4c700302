//! Measures LAS/LAZ read throughput of `tetto::io::las` (points per second).
//!
//! `cargo run --release --example las_throughput -- [--sequential] FILE...`
//! Reads every file `--repeat N` times (default 3) in 100,000-point chunks and prints
//! the best wall time per file and the total. On a shared machine, compare with the
//! process CPU time (`/usr/bin/time`) too.

use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut parallel = true;
    let mut repeat = 3;
    let mut files = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--sequential" => parallel = false,
            "--repeat" => repeat = args.next().ok_or("--repeat needs a number")?.parse()?,
            _ => files.push(a),
        }
    }
    if files.is_empty() {
        return Err("usage: las_throughput [--sequential] [--repeat N] FILE...".into());
    }
    let mut total_points = 0u64;
    let mut total_secs = 0f64;
    for f in &files {
        let mut best = f64::INFINITY;
        let mut n = 0;
        let mut checksum = 0f64;
        for _ in 0..repeat {
            checksum = 0.0;
            let t = Instant::now();
            let mut src = tetto::io::las::open_with(f, parallel)?;
            n = src.read_chunks(100_000, |pts| {
                checksum += pts.iter().map(|p| p.z).sum::<f64>();
                Ok::<(), tetto::io::las::LasError>(())
            })?;
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "{f}: {n} points, best {best:.3} s, {:.2} M points/s (z sum {checksum:.0})",
            n as f64 / best / 1e6
        );
        total_points += n;
        total_secs += best;
    }
    println!(
        "total: {total_points} points in {total_secs:.3} s = {:.2} M points/s ({})",
        total_points as f64 / total_secs / 1e6,
        if parallel {
            "parallel LAZ"
        } else {
            "sequential LAZ"
        }
    );
    Ok(())
}
