//! Evaluates `recon::reconstruct` on a synthetic town with exact truth.
//!
//! ```text
//! cargo run --release --example recon_synth_eval -- [buildings] [seed] [pts_per_m2] [noise_m] [--stock real|legacy]
//! ```
//!
//! Generates a town with `tetto::synth` (default 150 buildings, seed 1, 8 pts/m2,
//! 4 cm noise, trees, gaps, wall points; the real building stock unless
//! `--stock legacy` asks for the original mix, which `TownParams::default()` still
//! draws), takes its DTM as the ground, crops the points per footprint (0.5 m buffer)
//! and reconstructs single-threaded. Prints the LoD counts, validity, the roof-height
//! RMSE against the truth roof (0.25 m grid inside the footprint; chimneys, dormers
//! and roof boxes are not part of the truth), the same against the LoD2.2 roof (with
//! dormers) and against the surface (with every superstructure), the share of buildings under 0.30 m,
//! roof type accuracy for single-wing buildings, a table per kind, per 3D BAG roof
//! class and per wing combination (count, median, mean, share under 0.30 m), and the
//! time per building. Open yards (a footprint that includes open ground) count their
//! yard in the RMSE with the terrain as the truth (a roof over it is an error, no
//! roof is none) and take their built part as the footprint IoU's truth; their open
//! area is printed against the reconstruction's. `RECON_PARAMS` overrides parameters
//! (`examples/common`); `RECON_REGULARIZATION=qp`
//! regularizes the planes as one quadratic program instead of snapping them
//! (`recon::regularize`). `RECON_LIST=gable+shed` lists every building of that wing
//! combination with its RMSE; `RECON_DUMP=synth-000123` prints one building's faces,
//! wings and worst grid misses.

mod common;

use std::collections::BTreeMap;
use std::time::Instant;

use anyhow::{bail, Result};
use geo::BoundingRect;
use tetto::geom::{
    validate::{quantized, validate},
    SurfaceKind,
};
use tetto::recon::{reconstruct, BuildingInput, Lod};
use tetto::synth::score::{
    by_combination, by_label, footprint_iou, model_roof_height_nearest, quantile, score_roof,
    summarize, Summary, TownPoints,
};
use tetto::synth::{generate_town, Stock, SynthBuilding, TownParams};
use tetto::terrain::DtmMosaic;

/// The positional arguments and the stock (`--stock NAME`, anywhere).
fn parse_args() -> Result<(Vec<String>, Stock)> {
    let mut positional = Vec::new();
    let mut stock = Stock::Real;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--stock" {
            let name = args.next().unwrap_or_default();
            match Stock::parse(&name) {
                Some(s) => stock = s,
                None => bail!("--stock {name:?}: expected real or legacy"),
            }
        } else {
            positional.push(a);
        }
    }
    Ok((positional, stock))
}

fn print_table(title: &str, rows: &BTreeMap<String, Summary>) {
    let width = rows
        .keys()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max(title.len());
    println!("  {title:<width$}  count  median m   mean m    max m   under 0.30 m");
    for (label, s) in rows {
        println!(
            "  {label:<width$}  {:>5}  {:>8.4}  {:>7.4}  {:>7.3}  {:>6.1}%",
            s.count,
            s.median,
            s.mean,
            s.max,
            100.0 * s.under
        );
    }
}

fn main() -> Result<()> {
    let (args, stock) = parse_args()?;
    let n: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(150);
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let defaults = TownParams::default();
    let density: f64 = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(defaults.density_pts_m2);
    let noise: f64 = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(defaults.noise_m);
    println!(
        "town: {n} buildings, seed {seed}, {density} pts/m2, noise {noise} m, stock {}",
        stock.as_str()
    );
    let town = generate_town(&TownParams {
        buildings: n,
        seed,
        density_pts_m2: density,
        noise_m: noise,
        stock,
        ..defaults
    });
    let ground = DtmMosaic::new(vec![town.dtm.clone()])?;
    let town_points = TownPoints::new(&town);
    let params = common::recon_params_from_env()?;
    println!("plane regularization {:?}", params.plane_regularization);
    let mut counts = [0usize; 3];
    let mut invalid = 0;
    let (mut fails_204, mut fails_204_mm): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
    let mut rmses: Vec<(f64, String, String, String)> = Vec::new();
    let (mut single, mut single_right) = (0, 0);
    let (mut all_right, mut errors) = (0, 0);
    let mut times = Vec::new();
    let mut surface_rmses: Vec<f64> = Vec::new();
    let mut ious: Vec<f64> = Vec::new();
    let mut scored: Vec<(&SynthBuilding, f64)> = Vec::new();
    let mut scored_lod22: Vec<(&SynthBuilding, f64)> = Vec::new();
    let list = std::env::var("RECON_LIST").ok();
    for b in &town.buildings {
        let Some(r) = b.footprint.bounding_rect() else {
            continue;
        };
        let crop = town_points.crop(b, 0.5);
        let input = BuildingInput {
            footprint: &b.footprint,
            points: &crop,
            ground: &ground,
        };
        let t = Instant::now();
        let res = reconstruct(&input, &params);
        times.push(t.elapsed().as_secs_f64() * 1000.0);
        let rec = match res {
            Ok(r) => r,
            Err(e) => {
                println!("  {}: {e}", b.reference);
                errors += 1;
                continue;
            }
        };
        counts[match rec.best {
            Lod::Lod12 => 0,
            Lod::Lod13 => 1,
            Lod::Lod22 => 2,
        }] += 1;
        let s = rec.best_solid();
        if std::env::var("RECON_DUMP").ok().as_deref() == Some(b.reference.as_str()) {
            for (f, a) in s.faces.iter().zip(&rec.attributes.faces) {
                if f.kind == SurfaceKind::Roof {
                    let zs: Vec<String> = f
                        .exterior
                        .iter()
                        .map(|p| {
                            format!("({:.4},{:.4},{:.2})", p.x - r.min().x, p.y - r.min().y, p.z)
                        })
                        .collect();
                    println!(
                        "roof area {:.1} slope {:.0} az {:?}: {}",
                        a.area,
                        a.slope_deg,
                        a.azimuth_deg.map(|x| x.round()),
                        zs.join(" ")
                    );
                }
            }
            for poly in &b.footprint.0 {
                let ring: Vec<String> = poly
                    .exterior()
                    .coords()
                    .map(|c| format!("({:.4},{:.4})", c.x - r.min().x, c.y - r.min().y))
                    .collect();
                println!("footprint {}", ring.join(" "));
            }
            for d in &b.details {
                println!(
                    "detail {} {:?} top {:.2}",
                    d.kind.as_str(),
                    d.rect.center,
                    d.top_z
                );
            }
            for w in &b.wings {
                println!(
                    "wing {} eave {:.2} ridge {:.2} rect {:?}",
                    w.roof.as_str(),
                    w.eave_z,
                    w.ridge_z,
                    w.rect
                );
            }
            if let Some(g) = &b.gap {
                println!(
                    "gap at ({:.1},{:.1}) radius {:.1}",
                    g.center[0] - r.min().x,
                    g.center[1] - r.min().y,
                    g.radius_m
                );
            }
            println!("bbox min {:?}", r.min());
        }
        if !validate(s).is_empty() {
            invalid += 1;
        }
        let lods = [Some(&rec.lod12), rec.lod13.as_ref(), rec.lod22.as_ref()];
        let has_204 = |s: &tetto::geom::Solid| validate(s).iter().any(|e| e.code == 204);
        if lods.iter().flatten().any(|s| has_204(s)) {
            fails_204.push(b.reference.clone());
        }
        if lods.iter().flatten().any(|s| has_204(&quantized(s, 1e-3))) {
            fails_204_mm.push(b.reference.clone());
        }
        ious.push(footprint_iou(s, &b.built_footprint()));
        if let Some(open) = &b.open {
            println!(
                "  open yard {}: open {:.1} m2, reconstructed open {:.1} m2, lod {}{}",
                b.reference,
                open.length_m * open.width_m,
                rec.attributes.open_area,
                rec.best.as_str(),
                rec.attributes
                    .open_roofed_reason
                    .as_deref()
                    .map(|r| format!(" ({r})"))
                    .unwrap_or_default()
            );
        }
        if std::env::var("RECON_DUMP").ok().as_deref() == Some(b.reference.as_str()) {
            let mut y = r.min().y + 0.125;
            while y < r.max().y {
                let mut x = r.min().x + 0.125;
                while x < r.max().x {
                    if let Some(truth) = b.roof_height(x, y) {
                        let m = model_roof_height_nearest(s, x, y, truth);
                        if m.is_none_or(|m| (m - truth).abs() > 1.0) {
                            println!(
                                "miss ({:.2},{:.2}) truth {truth:.2} model {m:?}",
                                x - r.min().x,
                                y - r.min().y
                            );
                        }
                    }
                    x += 0.25;
                }
                y += 0.25;
            }
        }
        let score = score_roof(b, s, &|x, y| town.terrain_height(x, y));
        let rmse = score.rmse;
        scored.push((b, rmse));
        scored_lod22.push((b, score.lod22_rmse));
        surface_rmses.push(score.surface_rmse);
        let got = rec.attributes.roof_type.as_str();
        let want = b.roof_type.as_str();
        if got == want {
            all_right += 1;
        }
        if b.wings.len() == 1 {
            single += 1;
            if got == want {
                single_right += 1;
            } else {
                println!(
                    "  type {}: truth {} {} got {got} (planes {}/{}, faces {})",
                    b.reference,
                    b.kind.as_str(),
                    want,
                    rec.attributes.roof_planes,
                    rec.attributes.planes_detected,
                    rec.attributes
                        .faces
                        .iter()
                        .filter(|f| f.kind == SurfaceKind::Roof)
                        .count()
                );
            }
        }
        if list.as_deref() == Some(b.wing_combination().as_str()) {
            println!(
                "  {} {}: rmse {rmse:.3}, {} roof planes",
                b.wing_combination(),
                b.reference,
                rec.attributes.roof_planes
            );
        }
        rmses.push((
            rmse,
            b.reference.clone(),
            format!("{} {}", b.kind.as_str(), want),
            format!(
                "{} lod {} {:?}  LoD2.2 rmse {:.3}, surface rmse {:.3} ({} superstructures)",
                got,
                rec.best.as_str(),
                rec.lod_reason,
                score.lod22_rmse,
                score.surface_rmse,
                b.details.len()
            ),
        ));
    }
    let v: Vec<f64> = rmses.iter().map(|r| r.0).collect();
    println!(
        "buildings {}  best LoD: 1.2 {}  1.3 {}  2.2 {}  errors {errors}  invalid {invalid}",
        town.buildings.len(),
        counts[0],
        counts[1],
        counts[2]
    );
    let all = summarize(&v);
    println!(
        "val3dity 204 at any LoD: {} buildings {:?}; at mm coordinates: {} {:?}",
        fails_204.len(),
        fails_204,
        fails_204_mm.len(),
        fails_204_mm
    );
    println!(
        "roof height rmse vs truth: median {:.4} m  mean {:.4} m  p90 {:.4} m  under 0.30 m {:.1}%",
        all.median,
        all.mean,
        all.p90,
        100.0 * all.under
    );
    let w = summarize(&surface_rmses);
    println!(
        "surface (roof with chimneys, dormers and roof boxes) rmse: median {:.4} m  mean {:.4} m  p90 {:.4} m  under 0.30 m {:.1}%",
        w.median,
        w.mean,
        w.p90,
        100.0 * w.under
    );
    let lod22_rmses: Vec<f64> = scored_lod22.iter().map(|s| s.1).collect();
    let l = summarize(&lod22_rmses);
    println!(
        "LoD2.2 roof (with dormers; chimneys and roof boxes are not LoD2.2) rmse: median {:.4} m  mean {:.4} m  p90 {:.4} m  under 0.30 m {:.1}%",
        l.median,
        l.mean,
        l.p90,
        100.0 * l.under
    );
    let mixed: Vec<f64> = scored
        .iter()
        .filter(|(b, _)| b.has_mixed_wings())
        .map(|s| s.1)
        .collect();
    let m = summarize(&mixed);
    println!(
        "mixed wings (roof type or eave height differ): {} buildings, median {:.4} m  mean {:.4} m  under 0.30 m {:.1}%",
        m.count,
        m.median,
        m.mean,
        100.0 * m.under
    );
    println!(
        "roof type right: single-wing {single_right}/{single} ({:.1}%), all {all_right}/{}",
        100.0 * single_right as f64 / single.max(1) as f64,
        v.len()
    );
    println!(
        "footprint IoU (ground faces vs truth): median {:.4}  min {:.4}",
        quantile(&ious, 0.5),
        ious.iter().cloned().fold(f64::INFINITY, f64::min)
    );
    // Per kind: a terrace unit that took its neighbour's roof shows as a large RMSE.
    let kinds = by_label(scored.iter().copied(), |b| b.kind.as_str().to_string());
    println!("per kind:");
    print_table("kind", &kinds);
    let classes = by_label(scored.iter().copied(), |b| {
        b.roof_class().as_str().to_string()
    });
    println!("per 3D BAG roof class:");
    print_table("class", &classes);
    println!("per wing combination:");
    print_table("wings", &by_combination(scored.iter().copied()));
    println!("per wing combination, against the LoD2.2 roof (with dormers):");
    print_table("wings", &by_combination(scored_lod22.iter().copied()));
    rmses.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("worst ten:");
    for (r, id, truth, got) in rmses.iter().take(10) {
        println!("  {id}  rmse {r:.3}  truth {truth}  got {got}");
    }
    println!(
        "time per building: median {:.2} ms  p95 {:.2} ms  max {:.2} ms",
        quantile(&times, 0.5),
        quantile(&times, 0.95),
        times.iter().cloned().fold(0.0, f64::max)
    );
    Ok(())
}
