//! Bases that follow the DTM, through the database (issue 8's acceptance).
//!
//! A hillside with 15-30 % grades and undulation, written as a GeoTIFF with 1 m cells
//! and imported in 64 x 64 tiles, so tile edges run through the buildings (one stands
//! on a corner shared by four tiles, one has a courtyard). The footprints and a LAZ of
//! roof and ground points go through `tetto import` and `tetto work`; the stored
//! surfaces are then checked against a bilinear sampler written here, independently of
//! `tetto::terrain`:
//!
//! - every base vertex is on the bilinear DTM within 1 mm;
//! - sampled every 0.5 m along every footprint edge, the base is within 2 cm of the
//!   DTM (and of the true terrain);
//! - every solid is closed, outward and has vertical walls, and tetto calls it valid;
//! - the same DTM imported as one tile gives byte-identical surfaces (seams);
//! - a nodata hole under part of one footprint gives a valid model with the fill
//!   recorded on that building only.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{output_text, TestDb};
use tetto::geom::{class, wkb::read_polygons_z, LidarPoint, Raster};

const SRID: i32 = 28992;
const X0: f64 = 85_000.0;
const Y0: f64 = 447_000.0;
/// DTM size in 1 m cells.
const CELLS: usize = 192;
const NODATA: f64 = -9999.0;

/// The true terrain: a 22 % grade eastwards with hills of +-0.35 m; the steepest
/// descent ranges over about 15-30 %.
fn terrain(x: f64, y: f64) -> f64 {
    let (dx, dy) = (x - X0, y - Y0);
    let tau = std::f64::consts::TAU;
    40.0 + 0.22 * dx + 0.35 * (tau * dx / 37.0).sin() * (tau * dy / 53.0).cos()
}

/// The DTM raster: the terrain at cell centres, with nodata in `hole` (col, row ranges).
fn dtm(hole: Option<(std::ops::Range<usize>, std::ops::Range<usize>)>) -> Raster {
    let top = Y0 + CELLS as f64;
    let mut values = Vec::with_capacity(CELLS * CELLS);
    for row in 0..CELLS {
        for col in 0..CELLS {
            let in_hole = hole
                .as_ref()
                .is_some_and(|(c, r)| c.contains(&col) && r.contains(&row));
            values.push(if in_hole {
                NODATA
            } else {
                terrain(X0 + col as f64 + 0.5, top - row as f64 - 0.5)
            });
        }
    }
    Raster {
        origin_x: X0,
        origin_y: top,
        cell_x: 1.0,
        cell_y: 1.0,
        width: CELLS,
        height: CELLS,
        nodata: Some(NODATA),
        values,
    }
}

/// Bilinear between cell centres, constant beyond the outermost centres.
fn bilinear(r: &Raster, x: f64, y: f64) -> f64 {
    let u = ((x - r.origin_x) / r.cell_x - 0.5).clamp(0.0, (r.width - 1) as f64);
    let v = ((r.origin_y - y) / r.cell_y - 0.5).clamp(0.0, (r.height - 1) as f64);
    let (c, w) = (
        (u.floor() as usize).min(r.width - 2),
        (v.floor() as usize).min(r.height - 2),
    );
    let (fu, fv) = (u - c as f64, v - w as f64);
    let z = |c: usize, w: usize| r.values[w * r.width + c];
    let top = z(c, w) + fu * (z(c + 1, w) - z(c, w));
    let bottom = z(c, w + 1) + fu * (z(c + 1, w + 1) - z(c, w + 1));
    top + fv * (bottom - top)
}

/// A footprint: rings in world coordinates, exterior counter-clockwise first.
struct Footprint {
    name: &'static str,
    rings: Vec<Vec<[f64; 2]>>,
    /// Roof height at a point.
    roof: fn(&Footprint, f64, f64) -> f64,
}

fn rectangle(cx: f64, cy: f64, w: f64, h: f64, deg: f64) -> Vec<[f64; 2]> {
    let (s, c) = deg.to_radians().sin_cos();
    [(-w, -h), (w, -h), (w, h), (-w, h)]
        .iter()
        .map(|&(a, b)| {
            let (a, b) = (a / 2.0, b / 2.0);
            [X0 + cx + a * c - b * s, Y0 + cy + a * s + b * c]
        })
        .collect()
}

/// The highest terrain under the outer ring plus 6 m.
fn eaves(f: &Footprint) -> f64 {
    f.rings[0]
        .iter()
        .map(|p| terrain(p[0], p[1]))
        .fold(f64::MIN, f64::max)
        + 6.0
}

fn flat_roof(f: &Footprint, _: f64, _: f64) -> f64 {
    eaves(f)
}

/// A gable along x through the footprint's centre: 3 m high, 6 m to the eaves.
fn gable_roof(f: &Footprint, _: f64, y: f64) -> f64 {
    let cy = f.rings[0].iter().map(|p| p[1]).sum::<f64>() / f.rings[0].len() as f64;
    eaves(f) + 3.0 - 0.5 * (y - cy).abs()
}

fn footprints() -> Vec<Footprint> {
    let mut court = vec![rectangle(150.0, 160.0, 26.0, 22.0, 0.0)];
    let mut inner = rectangle(150.0, 160.0, 9.0, 7.0, 0.0);
    inner.reverse();
    court.push(inner);
    vec![
        // Across the tile column edge at x = 64.
        Footprint {
            name: "seam-x",
            rings: vec![rectangle(64.0, 40.0, 20.0, 12.0, 0.0)],
            roof: gable_roof,
        },
        // Across the tile row edge at y = 64, rotated.
        Footprint {
            name: "seam-y",
            rings: vec![rectangle(100.0, 64.0, 14.0, 22.0, 30.0)],
            roof: flat_roof,
        },
        // On the corner of four tiles.
        Footprint {
            name: "corner4",
            rings: vec![rectangle(128.0, 128.0, 24.0, 18.0, 17.0)],
            roof: flat_roof,
        },
        // An L on another four-tile corner.
        Footprint {
            name: "ell",
            rings: vec![[
                [54.0, 118.0],
                [76.0, 118.0],
                [76.0, 128.0],
                [65.0, 128.0],
                [65.0, 139.0],
                [54.0, 139.0],
            ]
            .iter()
            .map(|p| [X0 + p[0], Y0 + p[1]])
            .collect()],
            roof: flat_roof,
        },
        // Long and diagonal on the steepest part.
        Footprint {
            name: "diagonal",
            rings: vec![rectangle(160.0, 40.0, 30.0, 10.0, 45.0)],
            roof: flat_roof,
        },
        Footprint {
            name: "courtyard",
            rings: court,
            roof: flat_roof,
        },
    ]
}

fn inside(rings: &[Vec<[f64; 2]>], x: f64, y: f64) -> bool {
    let mut c = false;
    for r in rings {
        for i in 0..r.len() {
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            if (a[1] > y) != (b[1] > y) && a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > x {
                c = !c;
            }
        }
    }
    c
}

/// A deterministic noise in [-1, 1].
fn noise(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0
}

/// Writes footprints (GeoJSON) and points (LAZ: roofs at 8 pts/m2 with 1 cm noise,
/// ground on a 1 m grid away from the buildings) into `dir`.
fn write_inputs(dir: &Path, fps: &[Footprint]) -> (String, String) {
    let features: Vec<serde_json::Value> = fps
        .iter()
        .map(|f| {
            let rings: Vec<Vec<[f64; 2]>> = f
                .rings
                .iter()
                .map(|r| r.iter().chain(r.first()).copied().collect())
                .collect();
            serde_json::json!({
                "type": "Feature",
                "properties": {"ref": f.name},
                "geometry": {"type": "Polygon", "coordinates": rings},
            })
        })
        .collect();
    let fc = serde_json::json!({
        "type": "FeatureCollection",
        "crs": {"type": "name", "properties": {"name": format!("urn:ogc:def:crs:EPSG::{SRID}")}},
        "features": features,
    });
    let fp_path = dir.join("footprints.geojson");
    std::fs::write(&fp_path, fc.to_string()).expect("writing footprints");

    let laz = dir.join("points.laz");
    let mut sink = tetto::synth::LazSink::create(&laz, SRID as u32, (X0, Y0)).expect("laz");
    let mut push = |x: f64, y: f64, z: f64, class: u8| {
        sink.push(&LidarPoint {
            x,
            y,
            z,
            class,
            return_number: 1,
            number_of_returns: 1,
        })
        .expect("writing a point");
    };
    let step = (1.0f64 / 8.0).sqrt();
    let mut n = 0u64;
    for f in fps {
        let xs = f.rings[0].iter().map(|p| p[0]);
        let ys = f.rings[0].iter().map(|p| p[1]);
        let (x0, x1) = (
            xs.clone().fold(f64::MAX, f64::min),
            xs.fold(f64::MIN, f64::max),
        );
        let (y0, y1) = (
            ys.clone().fold(f64::MAX, f64::min),
            ys.fold(f64::MIN, f64::max),
        );
        let mut y = y0 + step / 2.0;
        while y < y1 {
            let mut x = x0 + step / 2.0;
            while x < x1 {
                if inside(&f.rings, x, y) {
                    n += 1;
                    let z = (f.roof)(f, x, y) + 0.01 * noise(n);
                    push(x, y, z, class::BUILDING);
                }
                x += step;
            }
            y += step;
        }
    }
    for row in 0..CELLS {
        for col in 0..CELLS {
            let (x, y) = (X0 + col as f64 + 0.25, Y0 + row as f64 + 0.25);
            let near = fps.iter().any(|f| {
                [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0), (0.0, 0.0)]
                    .iter()
                    .any(|(dx, dy)| inside(&f.rings, x + dx, y + dy))
            });
            if !near {
                push(x, y, terrain(x, y), class::GROUND);
            }
        }
    }
    sink.finish().expect("closing the laz");
    (
        fp_path.to_string_lossy().into_owned(),
        laz.to_string_lossy().into_owned(),
    )
}

struct Stored {
    lod: String,
    valid: bool,
    codes: Vec<i32>,
    ground_source: Option<String>,
    base_mode: Option<String>,
    dtm_filled: Option<i32>,
    /// (kind, rings) per surface in face order.
    faces: Vec<(String, Vec<Vec<[f64; 3]>>)>,
    /// The surfaces as stored (WKB), for byte comparisons.
    wkb: Vec<Vec<u8>>,
}

/// Imports the inputs and `raster` (in `tile`-cell tiles), works every job, and reads
/// the results back by footprint name.
async fn run(dir: &Path, raster: &Raster, tile: &str) -> BTreeMap<String, Stored> {
    let db = TestDb::migrated(SRID).await;
    let fps = footprints();
    let (fp_path, laz) = write_inputs(dir, &fps);
    let tif = dir.join(format!("dtm-{tile}.tif"));
    tetto::io::geotiff::write(&tif, raster, SRID as u32).expect("writing the DTM");
    let tif = tif.to_string_lossy().into_owned();
    for args in [
        vec!["import", "footprints", &fp_path, "--ref-field", "ref"],
        vec!["import", "points", &laz],
        vec!["import", "dtm", &tif, "--tile", tile],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(
            out.status.success(),
            "tetto {args:?}: {}",
            output_text(&out)
        );
    }
    let client = db.connect().await;
    let mut out = BTreeMap::new();
    for row in client
        .query(
            "SELECT ref, lod, valid, val3dity_codes, ground_source, base_mode, dtm_filled, \
             footprint_id FROM tetto.building ORDER BY ref",
            &[],
        )
        .await
        .expect("reading buildings")
    {
        let id: i64 = row.get(7);
        let surfaces = client
            .query(
                "SELECT kind, ST_AsBinary(geom) FROM tetto.surface \
                 WHERE footprint_id = $1 ORDER BY face",
                &[&id],
            )
            .await
            .expect("reading surfaces");
        let mut faces = Vec::new();
        let mut wkb = Vec::new();
        for s in &surfaces {
            let bytes: Vec<u8> = s.get(1);
            let polys = read_polygons_z(&bytes).expect("surface WKB");
            assert_eq!(polys.len(), 1, "one polygon per surface row");
            let rings = polys[0]
                .iter()
                .map(|r| r.iter().map(|p| [p.x, p.y, p.z]).collect())
                .collect();
            faces.push((s.get::<_, String>(0), rings));
            wkb.push(bytes);
        }
        out.insert(
            row.get::<_, String>(0),
            Stored {
                lod: row.get(1),
                valid: row.get(2),
                codes: row.get(3),
                ground_source: row.get(4),
                base_mode: row.get(5),
                dtm_filled: row.get(6),
                faces,
                wkb,
            },
        );
    }
    let failed: i64 = client
        .query_one("SELECT count(*) FROM tetto.job WHERE state <> 'done'", &[])
        .await
        .expect("job states")
        .get(0);
    assert_eq!(failed, 0, "every job is done");
    out
}

/// Each directed edge once and its reverse once (rings closed by repetition), and a
/// positive volume (outward normals).
fn assert_closed_and_outward(name: &str, faces: &[(String, Vec<Vec<[f64; 3]>>)]) {
    let key = |p: &[f64; 3]| p.map(|v| (v * 1e4).round() as i64);
    let mut edges: BTreeMap<([i64; 3], [i64; 3]), i32> = BTreeMap::new();
    for r in faces.iter().flat_map(|(_, rings)| rings) {
        for w in r.windows(2) {
            *edges.entry((key(&w[0]), key(&w[1]))).or_default() += 1;
        }
    }
    for ((a, b), n) in &edges {
        assert_eq!(*n, 1, "{name}: directed edge {a:?}->{b:?} used {n} times");
        assert_eq!(
            edges.get(&(*b, *a)),
            Some(&1),
            "{name}: edge {a:?}->{b:?} has no reverse (not closed)"
        );
    }
    // Signed volume by the divergence theorem, relative to one vertex for precision.
    let o = faces[0].1[0][0];
    let rel = |p: [f64; 3]| [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let mut volume = 0.0;
    for r in faces.iter().flat_map(|(_, rings)| rings) {
        let p0 = rel(r[0]);
        for w in r[1..].windows(2) {
            let (a, b) = (rel(w[0]), rel(w[1]));
            volume += (p0[0] * (a[1] * b[2] - a[2] * b[1]) - p0[1] * (a[0] * b[2] - a[2] * b[0])
                + p0[2] * (a[0] * b[1] - a[1] * b[0]))
                / 6.0;
        }
    }
    assert!(volume > 1.0, "{name}: volume {volume} (normals inward?)");
}

fn newell(r: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for w in r.windows(2) {
        let (a, b) = (w[0], w[1]);
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    n
}

/// The base height at `(x, y)` on the boundary of the ground faces, if a boundary edge
/// passes within 1 mm.
fn base_height_at(grounds: &[&Vec<Vec<[f64; 3]>>], x: f64, y: f64) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None;
    for rings in grounds {
        for r in rings.iter() {
            for w in r.windows(2) {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let l2 = dx * dx + dy * dy;
                if l2 < 1e-12 {
                    continue;
                }
                let t = (((x - a[0]) * dx + (y - a[1]) * dy) / l2).clamp(0.0, 1.0);
                let d = (a[0] + t * dx - x).hypot(a[1] + t * dy - y);
                if d < 1e-3 && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, a[2] + t * (b[2] - a[2])));
                }
            }
        }
    }
    best.map(|(_, z)| z)
}

#[tokio::test(flavor = "multi_thread")]
async fn bases_follow_a_steep_dtm_split_into_tiles() {
    let dir = tempfile::tempdir().expect("tempdir");
    let raster = dtm(None);
    let tiled = run(dir.path(), &raster, "64x64").await;
    let fps = footprints();
    assert_eq!(tiled.len(), fps.len(), "every footprint has a model");

    for f in &fps {
        let s = &tiled[f.name];
        let name = f.name;
        assert_eq!(s.lod, "2.2", "{name}");
        assert!(
            s.valid && s.codes.is_empty(),
            "{name}: val3dity {:?}",
            s.codes
        );
        assert_eq!(s.ground_source.as_deref(), Some("dtm"), "{name}");
        assert_eq!(s.base_mode.as_deref(), Some("terrain"), "{name}");
        assert_eq!(s.dtm_filled, Some(0), "{name}");
        assert_closed_and_outward(name, &s.faces);

        let grounds: Vec<&Vec<Vec<[f64; 3]>>> = s
            .faces
            .iter()
            .filter(|(k, _)| k == "GroundSurface")
            .map(|(_, r)| r)
            .collect();
        assert!(!grounds.is_empty(), "{name}: no GroundSurface");
        // Every base vertex on the bilinear DTM.
        let mut worst_vertex: f64 = 0.0;
        for rings in &grounds {
            for p in rings.iter().flatten() {
                worst_vertex = worst_vertex.max((p[2] - bilinear(&raster, p[0], p[1])).abs());
            }
        }
        assert!(
            worst_vertex <= 1e-3,
            "{name}: base vertex {worst_vertex:.4} m off the DTM"
        );
        // Walls vertical.
        for (kind, rings) in &s.faces {
            if kind == "WallSurface" {
                let n = newell(&rings[0]);
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                assert!(
                    n[2].abs() <= 1e-6 * len,
                    "{name}: a wall is not vertical: {n:?}"
                );
            }
        }
        // Every 0.5 m along every footprint edge, the base on the terrain.
        let (mut worst_dtm, mut worst_true, mut samples): (f64, f64, usize) = (0.0, 0.0, 0);
        for r in &f.rings {
            for i in 0..r.len() {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                let steps = (len / 0.5).ceil() as usize;
                for k in 0..=steps {
                    let t = k as f64 / steps as f64;
                    let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
                    let z = base_height_at(&grounds, x, y).unwrap_or_else(|| {
                        panic!("{name}: no base edge at ({x:.3}, {y:.3}) on the footprint")
                    });
                    worst_dtm = worst_dtm.max((z - bilinear(&raster, x, y)).abs());
                    worst_true = worst_true.max((z - terrain(x, y)).abs());
                    samples += 1;
                }
            }
        }
        eprintln!(
            "{name}: {samples} edge samples, base vs DTM max {:.1} mm, vs true terrain max {:.1} mm, vertices max {:.2} mm",
            worst_dtm * 1e3,
            worst_true * 1e3,
            worst_vertex * 1e3
        );
        assert!(
            worst_dtm <= 0.02,
            "{name}: base {worst_dtm:.3} m off the DTM along an edge"
        );
        assert!(
            worst_true <= 0.02,
            "{name}: base {worst_true:.3} m off the terrain"
        );
    }

    // Seams: one tile gives the same surfaces, byte for byte.
    let dir1 = tempfile::tempdir().expect("tempdir");
    let whole = run(dir1.path(), &raster, "192x192").await;
    for f in &fps {
        assert_eq!(
            tiled[f.name].wkb, whole[f.name].wkb,
            "{}: the base differs between 64x64 tiles and one tile",
            f.name
        );
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn a_nodata_hole_under_a_footprint_is_filled_and_recorded() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 8 x 6 cells of nodata under the south-west part of "corner4" (centre 128, 128),
    // crossing its outline.
    let hole = (114..122, (CELLS - 128)..(CELLS - 122));
    let raster = dtm(Some(hole));
    let stored = run(dir.path(), &raster, "64x64").await;
    for f in footprints() {
        let s = &stored[f.name];
        assert_eq!(s.lod, "2.2", "{}", f.name);
        assert!(s.valid, "{}: val3dity {:?}", f.name, s.codes);
        let filled = s.dtm_filled.unwrap_or(-1);
        if f.name == "corner4" {
            assert!(filled >= 48, "corner4 records {filled} filled cells");
            // The filled surface stays close to the smooth terrain it replaced.
            for (kind, rings) in &s.faces {
                if kind == "GroundSurface" {
                    for p in rings.iter().flatten() {
                        let d = (p[2] - terrain(p[0], p[1])).abs();
                        assert!(d < 0.05, "corner4: base {d:.3} m off the terrain at a fill");
                    }
                }
            }
        } else {
            assert_eq!(filled, 0, "{}: records another building's hole", f.name);
        }
    }
}
