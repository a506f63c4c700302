//! Evaluates `tetto::detect` (footprints from classified points) against reference
//! footprints, with seed 001's and seed 004's measures.
//!
//! ```text
//! cargo run --release --example detect_eval -- CLOUD.laz... REFERENCE.{geojson,gpkg}
//! cargo run --release --example detect_eval -- synth [buildings] [seed] [pts_per_m2]
//! ```
//!
//! With files: reads the clouds with `tetto::io::las` and the reference with
//! `tetto::io::footprints` (features without a reference field are numbered), detects
//! the buildings of all clouds together, and scores the footprints (detected and
//! reference) whose centroid lies where both the clouds (their box less 2 m) and the
//! reference (its convex hull) are, so that buildings beyond either count neither way. With `synth`: a town of the real stock from `tetto::synth` (default
//! 150 buildings, seed 1, 8 pts/m2), its class-6 points, scored against the built
//! part of every truth footprint.
//!
//! Prints the by-area figures (completeness, correctness, branching factor,
//! quality), the references found per size class, the outline RMSE (median over the
//! correct footprints, and over all their vertices), the mean confidence of correct
//! and wrong footprints, and the time (points per second, detection only, all cores).
//! Measured (default parameters, 2 shared cores):
//!
//! | data | area completeness / correctness / quality | > 25 m2 found | outline RMSE median (all vertices) |
//! | --- | --- | --- | --- |
//! | Delft AHN3 vs BGT (160 footprints) | 95.8 / 90.1 / 86.7 % | 114 of 114 | 0.58 m (0.88 m) |
//! | IGN LiDAR HD village vs BD TOPO (6) | 69.9 / 72.3 / 55.1 % | 3 of 4 | 1.68 m (1.65 m) |
//! | synth 150 buildings, seed 1, 8 pts/m2 | 98.9 / 99.1 / 98.0 % | 150 of 150 | 0.084 m (0.76 m; 0.149 m with `DETECT_SPLIT=off`) |
//!
//! Detection alone runs at 2.9-3.2 M points/s on Delft (849 k points in 0.28 s) and
//! 1.3-3 M points/s on the generator's towns, depending on what else the cores run.
//!
//! Delft's 906 m2 of false positives are mostly a rim along the BGT's wall lines: 624
//! m2 lie within 0.5 m of a BGT 'pand' boundary and 773 m2 within 1 m, where the
//! detected boundary runs outside the BGT line along about 2000 of its 2530 m (by
//! more than 0.2 m along 1190 m, more than 0.5 m along 430 m). The roof returns
//! themselves reach past the wall lines (class 6 above 5 m, per 0.2 m band across the
//! BGT line: about 1100 inside, 823 at 0-0.2 m outside, 369 at 0.2-0.4 m, 140 at
//! 0.4-0.6 m): the BGT outlines the walls at the ground, the cloud sees the eaves. Of
//! the 134 m2 further than 1 m from any BGT footprint, 122 m2 lie in BGT
//! 'onbegroeidterreindeel' of type 'erf' (yards: annexes and sheds the BGT holds as
//! yard, none as 'overigbouwwerk'), and 80 m2 of the rim fill gaps under 1.5 m
//! between BGT footprints. Without the yard annexes correctness would be 91.4 %; the
//! rest is the eaves, which a uniform inward move does not remove (the outline's
//! offset to the BGT line spreads too widely: `DETECT_OUTWARD=-0.5` gives 93.9 / 92.8
//! / 87.5 %, `-1` 91.8 / 93.9 / 86.6 %; the generator, whose roofs end at the walls,
//! drops to 96.6 % at 0 and 91.9 % at -0.5). Missed are sheds under 25 m2 (35 of 46
//! found; the 11 missed hold 112 of the 366 m2 of false negatives). The IGN reference is BD TOPO, offset
//! by 1-2 m from the cloud, and its 168 m2 footprint without building returns is the
//! one reference not found. On the generator the party-wall split parts buildings
//! whose wings differ by more than 3 m in height (165 footprints for 150 buildings):
//! the split line's vertices are far from any truth boundary, hence the pooled RMSE.
//!
//! `DETECT_UNCLASSIFIED=1` forgets the classes (return numbers stay), classifies the
//! cloud with `tetto::detect::classify_buildings` and prints its time, its counts and
//! its agreement with the given class 6 before detecting; `DETECT_U_RADIUS`,
//! `DETECT_U_ROUGHNESS`, `DETECT_U_PLANARITY`, `DETECT_U_MULTI`, `DETECT_U_HEIGHT`,
//! `DETECT_U_WINDOW`, `DETECT_U_CORE`, `DETECT_U_LOW` (m), `DETECT_U_LOW_ROUGHNESS` and
//! `DETECT_U_LOW_MULTI` override its `UnclassifiedParams`. Measured
//! (defaults; completeness / correctness / quality by area, classified in brackets):
//!
//! | data | unclassified | > 25 m2 found | classifier |
//! | --- | --- | --- | --- |
//! | Delft AHN3 vs BGT | 92.4 / 90.7 / 84.4 % (95.8 / 90.1 / 86.7 %) | 113 of 114 | 0.84 M points/s |
//! | IGN LiDAR HD village vs BD TOPO | 95.4 / 72.1 / 69.7 % (69.9 / 72.3 / 55.1 %) | 4 of 4 | 0.8 M points/s |
//! | synth 150 buildings, seed 1, 8 pts/m2 | 98.6 / 99.0 / 97.7 % (98.9 / 99.1 / 98.0 %) | 150 of 150 | 0.84 M points/s |
//!
//! Delft loses the sheds and annexes lower than the 2.5 m height threshold (26 of 46
//! under 25 m2 found, 35 with the given classes); a threshold of 1.5 m finds them but
//! takes hedges and low crowns too (quality 83.5 %). In the IGN village the one
//! footprint without given building returns is found.
//!
//! `DETECT_LIST=1` lists the detected footprints with over 20 m2 outside the
//! reference; `DETECT_DUMP=FILE.geojson` writes the scored detected footprints.
//! `DETECT_SPACING`, `DETECT_OUTWARD` (spacings), `DETECT_CLOSING`, `DETECT_SIMPLIFY` (spacings), `DETECT_SPLIT` (metres or `off`),
//! `DETECT_SNAP` (degrees) and `DETECT_MIN_AREA` (m2) override `DetectParams`.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use geo::{Area, BooleanOps, Centroid, Contains, ConvexHull, MultiPolygon, Polygon, Rect};
use tetto::detect::score::{evaluate, Evaluation};
use tetto::detect::{
    classify_buildings, detect_footprints, DetectParams, DetectedFootprint, UnclassifiedParams,
};
use tetto::geom::LidarPoint;
use tetto::io::footprints::{self, ReadOptions};
use tetto::synth::{generate_town, Stock, TownParams};

fn env_f64(name: &str) -> Result<Option<f64>> {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .map(Some)
            .with_context(|| format!("{name}={v:?}: not a number")),
        Err(_) => Ok(None),
    }
}

fn params() -> Result<DetectParams> {
    let mut p = DetectParams::default();
    if let Some(v) = env_f64("DETECT_SPACING")? {
        p.spacing_m = Some(v);
    }
    if let Some(v) = env_f64("DETECT_OUTWARD")? {
        p.outward_spacings = v;
    }
    if let Some(v) = env_f64("DETECT_CLOSING")? {
        p.closing_spacings = v;
    }
    if let Some(v) = env_f64("DETECT_SIMPLIFY")? {
        p.simplify_spacings = v;
    }
    if let Some(v) = env_f64("DETECT_SNAP")? {
        p.snap_tolerance_deg = v;
    }
    if let Some(v) = env_f64("DETECT_MIN_AREA")? {
        p.min_area_m2 = v;
    }
    match std::env::var("DETECT_SPLIT").as_deref() {
        Ok("off") => p.split_height_m = None,
        Ok(v) => {
            p.split_height_m = Some(
                v.parse()
                    .with_context(|| format!("DETECT_SPLIT={v:?}: metres or off"))?,
            )
        }
        Err(_) => {}
    }
    Ok(p)
}

/// The points of all clouds.
struct Cloud {
    pts: Vec<LidarPoint>,
    /// The box around them.
    extent: Rect<f64>,
}

/// Reads the points (with classes and return numbers) of all clouds.
fn read_clouds(paths: &[&Path]) -> Result<Cloud> {
    let mut pts = Vec::new();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for path in paths {
        let mut src = tetto::io::las::open(path)?;
        let b = src.bounds;
        x0 = x0.min(b.min[0]);
        y0 = y0.min(b.min[1]);
        x1 = x1.max(b.max[0]);
        y1 = y1.max(b.max[1]);
        src.read_chunks(1 << 20, |chunk| -> Result<()> {
            pts.extend_from_slice(chunk);
            Ok(())
        })?;
    }
    if x0 >= x1 || y0 >= y1 {
        bail!("the clouds hold no points");
    }
    Ok(Cloud {
        pts,
        extent: Rect::new((x0, y0), (x1, y1)),
    })
}

fn print_eval(e: &Evaluation, conf: &[f64]) {
    println!("{e}");
    let mean = |want: bool| {
        let v: Vec<f64> = e
            .detected
            .iter()
            .zip(conf)
            .filter(|(d, _)| d.correct == want)
            .map(|(_, &c)| c)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let fc = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    println!(
        "confidence: mean {} for correct footprints, {} for wrong ones",
        fc(mean(true)),
        fc(mean(false))
    );
}

/// With `DETECT_UNCLASSIFIED=1`, forgets every class (return numbers stay) and
/// classifies the cloud with `classify_buildings`, printing its time and counts.
fn maybe_reclassify(points: &mut [LidarPoint]) -> Result<()> {
    if std::env::var("DETECT_UNCLASSIFIED").as_deref() != Ok("1") {
        return Ok(());
    }
    let mut cfg = UnclassifiedParams::default();
    if let Some(v) = env_f64("DETECT_U_LOW")? {
        cfg.low_height_m = Some(v);
    }
    if let Some(v) = env_f64("DETECT_U_LOW_ROUGHNESS")? {
        cfg.low_max_roughness_m = v;
    }
    if let Some(v) = env_f64("DETECT_U_LOW_MULTI")? {
        cfg.low_max_multi_return_share = v;
    }
    if let Some(v) = env_f64("DETECT_U_RADIUS")? {
        cfg.radius_m = v;
    }
    if let Some(v) = env_f64("DETECT_U_ROUGHNESS")? {
        cfg.max_roughness_m = v;
    }
    if let Some(v) = env_f64("DETECT_U_PLANARITY")? {
        cfg.min_planarity = v;
    }
    if let Some(v) = env_f64("DETECT_U_MULTI")? {
        cfg.max_multi_return_share = v;
    }
    if let Some(v) = env_f64("DETECT_U_HEIGHT")? {
        cfg.min_height_m = v;
    }
    if let Some(v) = env_f64("DETECT_U_WINDOW")? {
        cfg.ground.max_window_m = v;
    }
    if let Some(v) = env_f64("DETECT_U_CORE")? {
        cfg.min_core_share = v;
    }
    let given: Vec<u8> = points.iter().map(|p| p.class).collect();
    for p in points.iter_mut() {
        p.class = 1;
    }
    let t = Instant::now();
    let r = classify_buildings(points, &cfg)?;
    let secs = t.elapsed().as_secs_f64();
    // Agreement with the cloud's own building class, where it has one.
    let (mut both, mut given_only, mut ours_only) = (0usize, 0usize, 0usize);
    for (p, &g) in points.iter().zip(&given) {
        match (g == 6, p.class == 6) {
            (true, true) => both += 1,
            (true, false) => given_only += 1,
            (false, true) => ours_only += 1,
            _ => {}
        }
    }
    println!(
        "against the given class 6: {both} both, {given_only} given only, {ours_only} ours only"
    );
    println!(
        "classified {} points in {:.2} s ({:.2} M points/s): {} ground, {} candidates ({} planar), {} building, {} vegetation; {} regions kept, {} dropped",
        points.len(),
        secs,
        points.len() as f64 / secs / 1e6,
        r.ground,
        r.candidates,
        r.planar,
        r.building,
        r.vegetation,
        r.regions_kept,
        r.regions_dropped
    );
    Ok(())
}

/// Detects and scores; with `clip`, only the footprints (detected and reference)
/// whose centroid lies inside it count.
fn run(
    mut points: Vec<LidarPoint>,
    reference: Vec<MultiPolygon<f64>>,
    clip: Option<MultiPolygon<f64>>,
) -> Result<()> {
    let p = params()?;
    maybe_reclassify(&mut points)?;
    let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let cls: Vec<u8> = points.iter().map(|p| p.class).collect();
    let (pts, cls) = (&pts[..], &cls[..]);
    let t = Instant::now();
    let d = detect_footprints(pts, cls, &p)?;
    let secs = t.elapsed().as_secs_f64();
    let building = cls.iter().filter(|&&c| c == 6).count();
    println!(
        "{} points ({} building), spacing {:.3} m, {} footprints ({} not regularised) in {:.2} s: {:.2} M points/s",
        pts.len(),
        building,
        d.spacing_m,
        d.footprints.len(),
        d.footprints.iter().filter(|f| !f.regularized).count(),
        secs,
        pts.len() as f64 / secs / 1e6
    );
    let invalid = d
        .footprints
        .iter()
        .filter(|f| !geo::Validation::is_valid(&f.polygon))
        .count();
    println!("invalid polygons: {invalid}");
    let (detected, conf, reference): (Vec<Polygon<f64>>, Vec<f64>, Vec<MultiPolygon<f64>>) =
        match clip {
            None => (
                d.footprints.iter().map(|f| f.polygon.clone()).collect(),
                d.footprints.iter().map(|f| f.confidence).collect(),
                reference,
            ),
            Some(r) => {
                let inside = |p: &Polygon<f64>| p.centroid().is_some_and(|c| r.contains(&c));
                let keep: Vec<&DetectedFootprint> =
                    d.footprints.iter().filter(|f| inside(&f.polygon)).collect();
                let refs: Vec<MultiPolygon<f64>> = reference
                    .into_iter()
                    .filter(|m| m.iter().any(inside))
                    .collect();
                (
                    keep.iter().map(|f| f.polygon.clone()).collect(),
                    keep.iter().map(|f| f.confidence).collect(),
                    refs,
                )
            }
        };
    println!(
        "scored: {} detected, {} reference footprints",
        detected.len(),
        reference.len()
    );
    let e = evaluate(&detected, &reference);
    print_eval(&e, &conf);
    if std::env::var_os("DETECT_LIST").is_some() {
        println!("detected footprints with more than 20 m2 outside the reference:");
        for (p, s) in detected.iter().zip(&e.detected) {
            let outside = s.area_m2 * (1.0 - s.inside);
            if outside > 20.0 {
                let c = p
                    .centroid()
                    .map_or((f64::NAN, f64::NAN), |c| (c.x(), c.y()));
                println!(
                    "  at {:.1} {:.1}: {:.0} m2, {:.0} % inside, rmse {:?}",
                    c.0,
                    c.1,
                    s.area_m2,
                    100.0 * s.inside,
                    s.rmse_m
                );
            }
        }
    }
    if let Some(path) = std::env::var_os("DETECT_DUMP") {
        let features: Vec<serde_json::Value> = detected
            .iter()
            .zip(&conf)
            .map(|(p, c)| {
                let ring = |r: &geo::LineString<f64>| -> Vec<[f64; 2]> {
                    r.0.iter().map(|c| [c.x, c.y]).collect()
                };
                let rings: Vec<Vec<[f64; 2]>> = std::iter::once(p.exterior())
                    .chain(p.interiors())
                    .map(ring)
                    .collect();
                serde_json::json!({
                    "type": "Feature",
                    "properties": {"confidence": c},
                    "geometry": {"type": "Polygon", "coordinates": rings},
                })
            })
            .collect();
        let fc = serde_json::json!({"type": "FeatureCollection", "features": features});
        std::fs::write(&path, fc.to_string()).context("writing DETECT_DUMP")?;
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("synth") {
        let num = |k: usize, d: f64| -> Result<f64> {
            args.get(k)
                .map_or(Ok(d), |v| v.parse().with_context(|| format!("{v:?}")))
        };
        let town = generate_town(&TownParams {
            buildings: num(1, 150.0)? as usize,
            seed: num(2, 1.0)? as u64,
            density_pts_m2: num(3, 8.0)?,
            stock: Stock::Real,
            ..TownParams::default()
        });
        println!(
            "synth: {} buildings, seed {}, {} pts/m2",
            town.buildings.len(),
            town.params.seed,
            town.params.density_pts_m2
        );
        let reference = town.buildings.iter().map(|b| b.built_footprint()).collect();
        return run(town.points, reference, None);
    }
    let (clouds, refs): (Vec<&Path>, Vec<&Path>) = args.iter().map(Path::new).partition(|p| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("laz") || e.eq_ignore_ascii_case("las"))
    });
    let [reference_path] = refs[..] else {
        bail!("usage: detect_eval CLOUD.laz... REFERENCE.geojson | detect_eval synth [buildings] [seed] [pts_per_m2]");
    };
    if clouds.is_empty() {
        bail!("no LAS/LAZ file given");
    }
    let Cloud { pts, extent } = read_clouds(&clouds)?;
    let file = footprints::read(
        reference_path,
        &ReadOptions {
            index_as_ref: true,
            ..ReadOptions::default()
        },
    )?;
    let reference: Vec<MultiPolygon<f64>> = file.features.into_iter().map(|f| f.geom).collect();
    // Where both the cloud (its box less 2 m) and the reference (its convex hull: a
    // test area's register lists every building inside, none beyond) are.
    let hull = MultiPolygon(reference.iter().flat_map(|m| m.0.clone()).collect()).convex_hull();
    let cloud = MultiPolygon(vec![Rect::new(
        (extent.min().x + 2.0, extent.min().y + 2.0),
        (extent.max().x - 2.0, extent.max().y - 2.0),
    )
    .to_polygon()]);
    let clip = cloud.intersection(&MultiPolygon(vec![hull]));
    println!(
        "scored where the cloud and the reference's hull are: {:.0} m2",
        clip.unsigned_area()
    );
    run(pts, reference, Some(clip))
}
