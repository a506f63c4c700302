//! Evaluates the terrain module on a directory of LAS/LAZ files with a ground class.
//!
//! Run: `cargo run --release --example dtm_eval -- /work/shared/data/delft-3dfier-ahn3-bgt/ahn3`
//!
//! - builds a 0.5 m DTM from every other ground point (class 2) and prints the RMSE on the
//!   held-back half, and the throughput of `dtm_from_points`;
//! - times base sampling (vertex heights + crossings + heights at the crossings) for a
//!   40-vertex, 15 m footprint, and prints how far straight edges leave the surface;
//! - runs `classify_ground` on the whole cloud and compares it with the file's classes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use tetto::geom::{class, Ground, LidarPoint};
use tetto::terrain::{classify_ground, dtm_from_points, DtmMosaic, DtmOptions, GroundFilterConfig};

fn read_dir(dir: &Path) -> anyhow::Result<Vec<LidarPoint>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("laz") || e.eq_ignore_ascii_case("las"))
        })
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in &files {
        let mut reader = las::Reader::from_path(f)?;
        let data = reader.read_all()?;
        for p in data.points() {
            let p = p?;
            out.push(LidarPoint {
                x: p.x,
                y: p.y,
                z: p.z,
                class: u8::from(p.classification),
                return_number: p.return_number,
                number_of_returns: p.number_of_returns,
            });
        }
    }
    anyhow::ensure!(!out.is_empty(), "no points in {}", dir.display());
    Ok(out)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * p / 100.0).round() as usize;
    sorted[i]
}

fn main() -> anyhow::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/work/shared/data/delft-3dfier-ahn3-bgt/ahn3".to_string());
    let t = Instant::now();
    let all = read_dir(Path::new(&dir))?;
    let ground: Vec<LidarPoint> = all
        .iter()
        .filter(|p| p.class == class::GROUND)
        .copied()
        .collect();
    println!(
        "read {} points, {} ground, in {:.2} s",
        all.len(),
        ground.len(),
        t.elapsed().as_secs_f64()
    );

    // 1. DTM from half the ground points, RMSE on the other half.
    let build: Vec<LidarPoint> = ground.iter().step_by(2).copied().collect();
    let held: Vec<LidarPoint> = ground.iter().skip(1).step_by(2).copied().collect();
    let runs = 5;
    let mut times = Vec::new();
    let mut dtm = None;
    for _ in 0..runs {
        let t = Instant::now();
        dtm = Some(dtm_from_points(&build, 0.5, &DtmOptions::default())?);
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let dtm = dtm.ok_or_else(|| anyhow::anyhow!("no dtm"))?;
    let secs = times[runs / 2];
    let empty = dtm.values.iter().filter(|v| v.is_nan()).count();
    println!(
        "dtm_from_points: {} points -> {}x{} cells of 0.5 m ({} outside the hull) in {:.3} s (median of {runs}): {:.0} points/s",
        build.len(),
        dtm.width,
        dtm.height,
        empty,
        secs,
        build.len() as f64 / secs
    );
    let mosaic = DtmMosaic::new(vec![dtm.clone()])?;
    println!("mosaic fill: {:?}", mosaic.fill_report());
    let mut err: Vec<f64> = held.iter().map(|p| mosaic.height(p.x, p.y) - p.z).collect();
    let rmse = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
    let bias = err.iter().sum::<f64>() / err.len() as f64;
    err.iter_mut().for_each(|e| *e = e.abs());
    err.sort_by(f64::total_cmp);
    println!(
        "held-back half: {} points, RMSE {:.4} m (goal <= 0.10), bias {:+.4} m, |err| p50 {:.4} p95 {:.4} p99 {:.4} max {:.3} m",
        held.len(),
        rmse,
        bias,
        percentile(&err, 50.0),
        percentile(&err, 95.0),
        percentile(&err, 99.0),
        err[err.len() - 1]
    );

    // 2. Chord deviation of straight edges between grid-line crossings: |twist| / 4 per patch.
    let full = DtmMosaic::new(vec![dtm_from_points(&ground, 0.5, &DtmOptions::default())?])?;
    let g = full.grid();
    let mut dev = Vec::new();
    for r in 0..g.height - 1 {
        for c in 0..g.width - 1 {
            let z = |c: usize, r: usize| g.values[r * g.width + c];
            dev.push((z(c, r) - z(c + 1, r) - z(c, r + 1) + z(c + 1, r + 1)).abs() / 4.0);
        }
    }
    dev.sort_by(f64::total_cmp);
    println!(
        "chord bound |twist|/4 on the full 0.5 m DTM: p50 {:.4} p95 {:.4} p99 {:.4} max {:.3} m; {:.1}% of patches over 2 cm",
        percentile(&dev, 50.0),
        percentile(&dev, 95.0),
        percentile(&dev, 99.0),
        dev[dev.len() - 1],
        100.0 * dev.iter().filter(|&&d| d > 0.02).count() as f64 / dev.len() as f64
    );

    // 3. Base sampling for a 40-vertex polygon 15 m across, at 200 places.
    let exact = full.clone().with_chord_tolerance(None);
    for (name, m) in [
        ("grid crossings only", &exact),
        ("2 cm chord tolerance", &full),
    ] {
        let mut per = Vec::new();
        let mut vertices = 0usize;
        let mut checksum = 0.0;
        for k in 0..200 {
            let cx =
                g.origin_x + 20.0 + (k % 20) as f64 * (g.width as f64 * g.cell_x - 40.0) / 20.0;
            let cy =
                g.origin_y - 20.0 - (k / 20) as f64 * (g.height as f64 * g.cell_y - 40.0) / 10.0;
            let ring: Vec<[f64; 2]> = (0..40)
                .map(|i| {
                    let a = i as f64 / 40.0 * std::f64::consts::TAU;
                    let r = 7.5 * (1.0 + 0.1 * (3.0 * a).sin());
                    [cx + r * a.cos(), cy + r * a.sin()]
                })
                .collect();
            let t = Instant::now();
            for rep in 0..20 {
                let mut n = 0;
                for i in 0..ring.len() {
                    let (a, b) = (ring[i], ring[(i + 1) % ring.len()]);
                    checksum += m.height(a[0], a[1]);
                    n += 1;
                    for t in m.crossings(a, b) {
                        checksum += m.height(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
                        n += 1;
                    }
                }
                if rep == 0 {
                    vertices += n;
                }
            }
            per.push(t.elapsed().as_secs_f64() / 20.0);
        }
        per.sort_by(f64::total_cmp);
        println!(
            "footprint base ({name}): median {:.1} us per 40-vertex 15 m polygon, {:.0} base vertices on average (checksum {:.1})",
            per[per.len() / 2] * 1e6,
            vertices as f64 / 200.0,
            checksum
        );
    }

    // 4. Ground filter on the whole cloud vs the file's classes.
    let mut pts = all.clone();
    let truth: Vec<bool> = pts.iter().map(|p| p.class == class::GROUND).collect();
    for p in &mut pts {
        p.class = class::NEVER_CLASSIFIED;
    }
    let t = Instant::now();
    let n = classify_ground(&mut pts, &GroundFilterConfig::default())?;
    let secs = t.elapsed().as_secs_f64();
    let (mut tp, mut fp, mut fnn) = (0usize, 0usize, 0usize);
    for (p, &g) in pts.iter().zip(&truth) {
        match (p.class == class::GROUND, g) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, true) => fnn += 1,
            _ => {}
        }
    }
    println!(
        "classify_ground: {n} ground of {} in {:.2} s ({:.0} points/s); vs file class 2: recall {:.3}, precision {:.3}",
        pts.len(),
        secs,
        pts.len() as f64 / secs,
        tp as f64 / (tp + fnn) as f64,
        tp as f64 / (tp + fp) as f64
    );
    let pmf_ground: Vec<LidarPoint> = pts
        .iter()
        .filter(|p| p.class == class::GROUND)
        .copied()
        .collect();
    let pmf_dtm = DtmMosaic::new(vec![dtm_from_points(
        &pmf_ground,
        0.5,
        &DtmOptions::default(),
    )?])?;
    let e: Vec<f64> = held
        .iter()
        .map(|p| pmf_dtm.height(p.x, p.y) - p.z)
        .collect();
    println!(
        "DTM from filter's ground vs held-back file ground points: RMSE {:.4} m",
        (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt()
    );
    Ok(())
}
