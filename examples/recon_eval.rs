//! Evaluates `recon::reconstruct` on the Delft AHN3 + BGT test area.
//!
//! ```text
//! cargo run --release --example recon_eval -- /work/shared/data/delft-3dfier-ahn3-bgt
//! ```
//!
//! Reads the two LAZ tiles with `las` and the footprints with `serde_json` (a minimal
//! loader), crops the points per footprint with an R-tree (0.5 m buffer), takes the
//! ground as a flat plane at the 10th percentile of the class-2 points within 5 m of the
//! footprint, reconstructs single-threaded and prints the LoD counts, validity, the
//! point-to-model RMSE (every class-6 point inside the footprint to the nearest face,
//! walls included) and the time per building (the fastest of `RECON_REPEAT` runs,
//! default 1). `RECON_PARAMS` overrides parameters (`examples/common`);
//! `RECON_REGULARIZATION=qp` regularizes the planes as one quadratic
//! program instead of snapping them (`recon::regularize`).

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use geo::{
    BoundingRect, Contains, Coord, Distance, Euclidean, LineString, MultiPolygon, Point, Polygon,
};
use nalgebra::Point3;
use rstar::{primitives::GeomWithData, RTree, AABB};
use tetto::geom::{
    class,
    validate::{quantized, validate},
    FlatGround, LidarPoint,
};
use tetto::recon::{attributes, reconstruct, BuildingInput, Lod};

/// Upper ends of the point-to-model distance bands reported, m.
const BANDS_M: [f64; 4] = [0.1, 0.3, 1.0, 3.0];
/// Points closer than this to the footprint's edge are edge points (walls, eaves, a
/// neighbour's overhang), m.
const EDGE_M: f64 = 0.5;

fn read_laz(path: &Path) -> Result<Vec<LidarPoint>> {
    use las::Reader;
    let mut reader =
        Reader::from_path(path).with_context(|| format!("opening {}", path.display()))?;
    let pd = reader
        .read_all()
        .with_context(|| format!("reading {}", path.display()))?;
    let out = pd
        .x()
        .zip(pd.y())
        .zip(pd.z())
        .zip(pd.classification())
        .zip(pd.return_number().zip(pd.number_of_returns()))
        .map(
            |((((x, y), z), class), (return_number, number_of_returns))| LidarPoint {
                x,
                y,
                z,
                class,
                return_number,
                number_of_returns,
            },
        )
        .collect();
    Ok(out)
}

fn ring(v: &serde_json::Value) -> Option<LineString<f64>> {
    let coords: Option<Vec<Coord<f64>>> = v
        .as_array()?
        .iter()
        .map(|c| {
            let a = c.as_array()?;
            Some(Coord {
                x: a.first()?.as_f64()?,
                y: a.get(1)?.as_f64()?,
            })
        })
        .collect();
    Some(LineString(coords?))
}

fn polygon(v: &serde_json::Value) -> Option<Polygon<f64>> {
    let rings: Option<Vec<LineString<f64>>> = v.as_array()?.iter().map(ring).collect();
    let mut rings = rings?.into_iter();
    Some(Polygon::new(rings.next()?, rings.collect()))
}

/// The files of a data set directory: the Delft test area (`ahn3/*.laz`,
/// `footprints_bgt_pand.geojson`) or the Amsterdam-West tiles (`ahn/*.laz`,
/// `footprints_bag.geojson`; most of its buildings are cut by a tile edge, so its
/// figures compare runs rather than stand alone).
struct DataSet {
    laz: Vec<PathBuf>,
    footprints: PathBuf,
}

impl DataSet {
    fn find(dir: &Path) -> Result<DataSet> {
        for (points, footprints) in [
            ("ahn3", "footprints_bgt_pand.geojson"),
            ("ahn", "footprints_bag.geojson"),
        ] {
            let Ok(entries) = std::fs::read_dir(dir.join(points)) else {
                continue;
            };
            let mut laz: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("laz")))
                .collect();
            laz.sort();
            return Ok(DataSet {
                laz,
                footprints: dir.join(footprints),
            });
        }
        bail!(
            "{}: neither ahn3/ (Delft) nor ahn/ (Amsterdam-West) with LAZ files",
            dir.display()
        )
    }
}

fn read_footprints(path: &Path) -> Result<Vec<(String, MultiPolygon<f64>)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text).context("parsing footprints")?;
    let mut out = Vec::new();
    for f in json["features"].as_array().context("no features")? {
        // Amsterdam's footprints carry no id: they are numbered in file order.
        let id = f["properties"]["identificatiebagpnd"]
            .as_str()
            .map_or_else(|| format!("footprint-{}", out.len()), str::to_string);
        let g = &f["geometry"];
        let mp = match g["type"].as_str() {
            Some("Polygon") => polygon(&g["coordinates"]).map(|p| MultiPolygon(vec![p])),
            Some("MultiPolygon") => {
                let ps: Option<Vec<Polygon<f64>>> = g["coordinates"]
                    .as_array()
                    .context("coords")?
                    .iter()
                    .map(polygon)
                    .collect();
                ps.map(MultiPolygon)
            }
            _ => None,
        };
        match mp {
            Some(mp) => out.push((id, mp)),
            None => bail!("footprint {id}: unreadable geometry"),
        }
    }
    Ok(out)
}

fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

fn main() -> Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "/work/shared/data/delft-3dfier-ahn3-bgt".into()),
    );
    let t = Instant::now();
    let data = DataSet::find(&dir)?;
    let mut pts = Vec::new();
    for laz in &data.laz {
        pts.extend(read_laz(laz)?);
    }
    let fps = read_footprints(&data.footprints)?;
    println!(
        "read {} points, {} footprints in {:.1} s",
        pts.len(),
        fps.len(),
        t.elapsed().as_secs_f64()
    );
    let tree: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        pts.iter()
            .enumerate()
            .map(|(i, p)| GeomWithData::new([p.x, p.y], i))
            .collect(),
    );
    let params = common::recon_params_from_env()?;
    println!("plane regularization {:?}", params.plane_regularization);
    println!("params {}", &params.hash()[..12]);
    let repeat: usize = std::env::var("RECON_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
        .max(1);

    let mut counts = [0usize; 3];
    let mut invalid = Vec::new();
    let (mut fails_204, mut fails_204_mm): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
    let mut rmses: Vec<(f64, String, &'static str, usize, String)> = Vec::new();
    let mut times = Vec::new();
    let mut errors = Vec::new();
    let mut solvers: std::collections::BTreeMap<&'static str, usize> =
        std::collections::BTreeMap::new();
    let mut reasons = Vec::new();
    let mut open: Vec<String> = Vec::new();
    let mut ground_inside: Vec<(usize, String, f64)> = Vec::new();
    let mut stages: Vec<[f64; 9]> = Vec::new();
    // (total ms, id, points, planes, cells, index in `stages`) for the slowest line.
    let mut slow: Vec<(f64, String, usize, usize, usize, usize)> = Vec::new();
    // (points, summed squared distance) per distance band.
    let mut bands = [(0usize, 0.0f64); BANDS_M.len() + 1];
    // Summed squares of the points beyond 0.3 m: [inside, within EDGE_M of the edge].
    let mut far_squares = [0.0f64; 2];
    for (id, fp) in &fps {
        let Some(r) = fp.bounding_rect() else {
            continue;
        };
        let env = AABB::from_corners(
            [r.min().x - 0.5, r.min().y - 0.5],
            [r.max().x + 0.5, r.max().y + 0.5],
        );
        let crop: Vec<LidarPoint> = tree
            .locate_in_envelope(&env)
            .map(|g| pts[g.data])
            .filter(|p| {
                let q = Point::new(p.x, p.y);
                fp.contains(&q) || Euclidean.distance(&q, fp) <= 0.5
            })
            .collect();
        let genv = AABB::from_corners(
            [r.min().x - 5.0, r.min().y - 5.0],
            [r.max().x + 5.0, r.max().y + 5.0],
        );
        let gz: Vec<f64> = tree
            .locate_in_envelope(&genv)
            .map(|g| &pts[g.data])
            .filter(|p| p.class == class::GROUND)
            .map(|p| p.z)
            .collect();
        let ground = FlatGround(if gz.is_empty() {
            crop.iter().map(|p| p.z).fold(f64::MAX, f64::min) - 3.0
        } else {
            quantile(&gz, 0.1)
        });
        if std::env::var("RECON_DUMP").ok().as_deref() == Some(id.as_str()) {
            let text: String = crop
                .iter()
                .map(|p| format!("{} {} {} {}\n", p.x, p.y, p.z, p.class))
                .collect();
            std::fs::write(format!("/tmp/{id}.xyz"), text)?;
        }
        let input = BuildingInput {
            footprint: fp,
            points: &crop,
            ground: &ground,
        };
        // RECON_REPEAT=n reconstructs each building n times and keeps the fastest run,
        // which filters out the noise of a shared machine (the result is the same
        // every time: reconstruction is deterministic).
        let mut best: Option<(f64, _)> = None;
        for _ in 0..repeat {
            let t = Instant::now();
            let res = reconstruct(&input, &params);
            let dt = t.elapsed().as_secs_f64() * 1000.0;
            if best.as_ref().is_none_or(|(b, _)| dt < *b) {
                best = Some((dt, res));
            }
        }
        let Some((dt, res)) = best else { continue };
        match res {
            Err(e) => errors.push(format!("{id}: {e}")),
            Ok(rec) => {
                times.push(dt);
                counts[match rec.best {
                    Lod::Lod12 => 0,
                    Lod::Lod13 => 1,
                    Lod::Lod22 => 2,
                }] += 1;
                *solvers.entry(rec.attributes.solver).or_default() += 1;
                let e = &rec.attributes.timings;
                slow.push((
                    dt,
                    id.clone(),
                    crop.len(),
                    rec.attributes.planes_detected,
                    rec.attributes.cells,
                    stages.len(),
                ));
                stages.push(
                    [
                        e.points,
                        e.planes,
                        e.lines,
                        e.arrangement,
                        e.select,
                        e.repair,
                        e.solid,
                        e.attributes,
                        e.total,
                    ]
                    .map(|d| d.as_secs_f64() * 1000.0),
                );
                if let Some(reason) = &rec.lod_reason {
                    reasons.push(format!("{id} -> {}: {reason}", rec.best.as_str()));
                }
                // Footprints with no-roof cells (left open, or roofed after all), and
                // the ground returns inside footprints (the no-roof evidence).
                let a = &rec.attributes;
                let ground_in = crop
                    .iter()
                    .filter(|p| p.class == class::GROUND && fp.contains(&Coord { x: p.x, y: p.y }))
                    .count();
                if ground_in > 0 {
                    ground_inside.push((ground_in, id.clone(), geo::Area::unsigned_area(fp)));
                }
                if a.open_area > 0.0 || a.open_roofed_reason.is_some() {
                    let centre = r.center();
                    open.push(format!(
                        "{id} at ({:.1}, {:.1}): open {:.1} of {:.1} m2, {ground_in} ground points inside{}",
                        centre.x,
                        centre.y,
                        a.open_area,
                        geo::Area::unsigned_area(fp),
                        a.open_roofed_reason
                            .as_deref()
                            .map(|r| format!("; {r}"))
                            .unwrap_or_default()
                    ));
                }
                let s = rec.best_solid();
                if std::env::var("RECON_DUMP").ok().as_deref() == Some(id.as_str()) {
                    for (f, a) in s.faces.iter().zip(&rec.attributes.faces) {
                        let zs: Vec<String> = f
                            .exterior
                            .iter()
                            .map(|p| {
                                format!("({:.1},{:.1},{:.2})", p.x - 84900.0, p.y - 447500.0, p.z)
                            })
                            .collect();
                        println!(
                            "{:?} area {:.1} slope {:.0}: {}",
                            f.kind,
                            a.area,
                            a.slope_deg,
                            zs.join(" ")
                        );
                    }
                }
                let errs = validate(s);
                if !errs.is_empty() {
                    invalid.push(format!("{id}: {}", errs[0]));
                }
                let lods = [Some(&rec.lod12), rec.lod13.as_ref(), rec.lod22.as_ref()];
                let has_204 = |s: &tetto::geom::Solid| validate(s).iter().any(|e| e.code == 204);
                if lods.iter().flatten().any(|s| has_204(s)) {
                    fails_204.push(id.clone());
                }
                if lods.iter().flatten().any(|s| has_204(&quantized(s, 1e-3))) {
                    fails_204_mm.push(id.clone());
                }
                if std::env::var("RECON_DUMP").ok().as_deref() == Some(id.as_str()) {
                    for s in lods.iter().flatten() {
                        let q = quantized(s, 1e-3);
                        for e in validate(&q) {
                            let ring = e.face.map(|f| q.faces[f].exterior.clone());
                            println!("val3dity at mm: {e}: {ring:?}");
                        }
                    }
                }
                let b6: Vec<Point3<f64>> = crop
                    .iter()
                    .filter(|p| {
                        p.class == class::BUILDING && fp.contains(&Coord { x: p.x, y: p.y })
                    })
                    .map(|p| Point3::new(p.x, p.y, p.z))
                    .collect();
                if !b6.is_empty() {
                    let d = attributes::distances(s, &b6);
                    let rings: Vec<&LineString> =
                        fp.0.iter()
                            .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
                            .collect();
                    for (&x, p) in d.iter().zip(&b6) {
                        let band = BANDS_M.iter().take_while(|&&b| x > b).count();
                        bands[band].0 += 1;
                        bands[band].1 += x * x;
                        if x > BANDS_M[1] {
                            let q = Point::new(p.x, p.y);
                            let near_edge =
                                rings.iter().any(|r| Euclidean.distance(&q, *r) < EDGE_M);
                            far_squares[usize::from(near_edge)] += x * x;
                        }
                    }
                    let a = &rec.attributes;
                    let info = format!(
                        "planes {}/{} lines {} cells {} inliers {:.2} type {} area {:.0}",
                        a.roof_planes,
                        a.planes_detected,
                        a.roof_lines,
                        a.cells,
                        a.inlier_fraction,
                        a.roof_type.as_str(),
                        a.roof_area
                    );
                    rmses.push((
                        attributes::rms(&d),
                        id.clone(),
                        rec.best.as_str(),
                        b6.len(),
                        info,
                    ));
                }
            }
        }
    }
    println!(
        "best LoD: 1.2 {}  1.3 {}  2.2 {}  errors {}",
        counts[0],
        counts[1],
        counts[2],
        errors.len()
    );
    for e in &errors {
        println!("  error {e}");
    }
    println!("solvers: {solvers:?}");
    println!("valid: {}/{}", times.len() - invalid.len(), times.len());
    for e in &invalid {
        println!("  invalid {e}");
    }
    for r in reasons.iter().take(10) {
        println!("  fallback {r}");
    }
    ground_inside.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    println!(
        "ground returns inside the footprint: {} buildings, most: {}",
        ground_inside.len(),
        ground_inside
            .iter()
            .take(5)
            .map(|(n, id, a)| format!("{id} {n} in {a:.0} m2"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!("no-roof cells: {} buildings", open.len());
    for o in &open {
        println!("  open {o}");
    }
    let (n_all, ss_all) = bands
        .iter()
        .fold((0, 0.0), |(n, ss), b| (n + b.0, ss + b.1));
    let mut lo = 0.0;
    let shares: Vec<String> = bands
        .iter()
        .enumerate()
        .map(|(i, &(n, ss))| {
            let band = match BANDS_M.get(i) {
                Some(&hi) => format!("{lo}-{hi} m"),
                None => format!("> {lo} m"),
            };
            lo = BANDS_M.get(i).copied().unwrap_or(lo);
            format!(
                "{band} {:.1} % of points, {:.1} % of the squares",
                100.0 * n as f64 / n_all.max(1) as f64,
                100.0 * ss / ss_all.max(f64::MIN_POSITIVE)
            )
        })
        .collect();
    println!(
        "distance bands (all buildings' points): {}",
        shares.join("; ")
    );
    println!(
        "points beyond {} m: {:.1} % of their squares within {EDGE_M} m of the footprint edge",
        BANDS_M[1],
        100.0 * far_squares[1] / (far_squares[0] + far_squares[1]).max(f64::MIN_POSITIVE)
    );
    let v: Vec<f64> = rmses.iter().map(|r| r.0).collect();
    println!(
        "rmse (class 6 in footprint -> nearest face), {} buildings: median {:.3} m  p90 {:.3} m  mean {:.3} m",
        v.len(),
        quantile(&v, 0.5),
        quantile(&v, 0.9),
        v.iter().sum::<f64>() / v.len().max(1) as f64
    );
    rmses.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!(
        "val3dity 204 at any LoD: {} buildings {:?}; at mm coordinates: {} {:?}",
        fails_204.len(),
        fails_204,
        fails_204_mm.len(),
        fails_204_mm
    );
    println!("worst ten:");
    for (r, id, lod, n, info) in rmses.iter().take(10) {
        println!("  {id}  rmse {r:.3} m  lod {lod}  {n} pts  {info}");
    }
    println!(
        "time per building: median {:.2} ms  p95 {:.2} ms  max {:.2} ms  total {:.2} s",
        quantile(&times, 0.5),
        quantile(&times, 0.95),
        times.iter().cloned().fold(0.0, f64::max),
        times.iter().sum::<f64>() / 1000.0
    );
    let names = [
        "points",
        "planes",
        "lines",
        "arrangement",
        "select",
        "repair",
        "solid",
        "attributes",
        "total",
    ];
    let per: Vec<String> = (0..9)
        .map(|k| {
            let v: Vec<f64> = stages.iter().map(|s| s[k]).collect();
            format!(
                "{} {:.2}/{:.2}",
                names[k],
                quantile(&v, 0.5),
                v.iter().sum::<f64>() / v.len().max(1) as f64
            )
        })
        .collect();
    println!("stage ms median/mean: {}", per.join("  "));
    slow.sort_by(|a, b| b.0.total_cmp(&a.0));
    let slowest: Vec<String> = slow
        .iter()
        .take(3)
        .map(|(ms, id, n, planes, cells, k)| {
            let mut by_stage: Vec<(f64, &str)> =
                stages[*k][..8].iter().copied().zip(names).collect();
            by_stage.sort_by(|a, b| b.0.total_cmp(&a.0));
            let top: Vec<String> = by_stage
                .iter()
                .take(2)
                .map(|(t, name)| format!("{name} {t:.1}"))
                .collect();
            format!(
                "{id} {ms:.1} ms ({n} pts, {planes} planes, {cells} cells; {})",
                top.join(", ")
            )
        })
        .collect();
    println!("slowest: {}", slowest.join(", "));
    Ok(())
}
