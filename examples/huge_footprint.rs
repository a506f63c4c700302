//! One huge building through `recon::reconstruct`: the time and memory of the cap.
//!
//! ```text
//! cargo run --release --example huge_footprint -- [side_m] [pts_per_m2]
//! ```
//!
//! Default: a 316 x 316 m footprint (100,000 m2) at 10 pts/m2, i.e. a million roof
//! points: a flat hall at 12 m with four raised 40 x 40 m blocks at 16 m and a 60 m
//! long gable, 3 cm noise. Prints the points reconstruction kept (the
//! `Params::max_points` cap), the LoD and validity, the roof RMSE, the time and the
//! process's peak resident memory (VmHWM), input included.

use std::time::Instant;

use geo::{LineString, MultiPolygon, Polygon};
use tetto::geom::{class, FlatGround, LidarPoint};
use tetto::recon::{reconstruct, BuildingInput, Params};

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The roof: a flat hall, four raised blocks and a gable.
fn roof(x: f64, y: f64) -> f64 {
    for (bx, by) in [(40.0, 40.0), (200.0, 60.0), (80.0, 220.0), (230.0, 230.0)] {
        if x >= bx && x < bx + 40.0 && y >= by && y < by + 40.0 {
            return 16.0;
        }
    }
    if (120.0..180.0).contains(&x) && (130.0..170.0).contains(&y) {
        return 14.0 + 0.3 * (20.0 - (y - 150.0).abs());
    }
    12.0
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let side: f64 = args.get(1).and_then(|v| v.parse().ok()).unwrap_or(316.0);
    let density: f64 = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(10.0);
    let (x0, y0) = (85_000.0, 447_000.0);
    let ring = LineString::from(vec![
        (x0, y0),
        (x0 + side, y0),
        (x0 + side, y0 + side),
        (x0, y0 + side),
        (x0, y0),
    ]);
    let footprint = MultiPolygon(vec![Polygon::new(ring, vec![])]);
    let step = (1.0 / density).sqrt();
    let n_side = (side / step) as usize;
    let mut points = Vec::with_capacity(n_side * n_side);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed as f64 / u64::MAX as f64 - 0.5) * 0.06
    };
    for i in 0..n_side {
        for j in 0..n_side {
            let (x, y) = ((i as f64 + 0.5) * step, (j as f64 + 0.5) * step);
            points.push(LidarPoint {
                x: x0 + x,
                y: y0 + y,
                z: roof(x, y) + noise(),
                class: class::BUILDING,
                return_number: 1,
                number_of_returns: 1,
            });
        }
    }
    let area = side * side;
    println!(
        "footprint {area:.0} m2, {} points ({density} pts/m2), input {:.0} MB",
        points.len(),
        (points.len() * std::mem::size_of::<LidarPoint>()) as f64 / 1e6
    );
    let params = Params::default();
    let t = Instant::now();
    let result = reconstruct(
        &BuildingInput {
            footprint: &footprint,
            points: &points,
            ground: &FlatGround(0.0),
        },
        &params,
    );
    let secs = t.elapsed().as_secs_f64();
    match result {
        Ok(r) => {
            let a = &r.attributes;
            println!(
                "LoD {} valid {} planes {} cells {} solver {} RMSE {:.3} m; points kept at most {} (max_points); {secs:.2} s; peak RSS {:.0} MB",
                r.best.as_str(),
                a.valid,
                a.roof_planes,
                a.cells,
                a.solver,
                a.rmse,
                params.max_points,
                peak_rss_mb()
            );
            println!(
                "stages: points {:.2} s, planes {:.2} s, lines {:.2} s, arrangement {:.2} s, select {:.2} s, repair {:.2} s, solid {:.2} s, attributes {:.2} s",
                a.timings.points.as_secs_f64(),
                a.timings.planes.as_secs_f64(),
                a.timings.lines.as_secs_f64(),
                a.timings.arrangement.as_secs_f64(),
                a.timings.select.as_secs_f64(),
                a.timings.repair.as_secs_f64(),
                a.timings.solid.as_secs_f64(),
                a.timings.attributes.as_secs_f64()
            );
        }
        Err(e) => println!(
            "refused: {e}; {secs:.2} s; peak RSS {:.0} MB",
            peak_rss_mb()
        ),
    }
}
