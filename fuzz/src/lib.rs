//! The fuzz harnesses, one `fn(&[u8])` per target. The fuzz targets in
//! `fuzz_targets/` call them, and the stable test `tests/fuzz_regressions.rs` includes
//! this file (`#[path]`) to replay every stored crashing input through the very same
//! function. Only `tetto`, `geo`, `nalgebra` and `std` are used, so it builds in both.
//!
//! A harness panics only on a finding: a panic inside tetto, or a broken round trip.
//! Errors from tetto are the expected outcome for garbage: the fuzz targets ignore
//! them, and the `*_errors` form of each harness returns them for the regression test,
//! which checks that a stored input fails with the error its fix gives.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use geo::{Coord, LineString, MultiPolygon, Polygon};
use nalgebra::Point3;

use tetto::geom::wkb;
use tetto::geom::{Face, FlatGround, LidarPoint, Solid, SurfaceKind};

/// Longest a `recon` input may take before it counts as a hang.
pub const RECON_HANG: Duration = Duration::from_secs(5);

/// Largest number of points a `las` input decodes (bounded work per input).
const LAS_MAX_POINTS: u64 = 30_000;

/// The parsers take paths: the input goes to a per-process file in RAM (/dev/shm
/// where there is one), named with `ext` because the footprint reader dispatches on
/// the extension.
fn temp_file(tag: &str, ext: &str, data: &[u8]) -> PathBuf {
    let dir = if std::path::Path::new("/dev/shm").is_dir() {
        PathBuf::from("/dev/shm")
    } else {
        std::env::temp_dir()
    };
    let p = dir.join(format!(
        "tetto-fuzz-{}-{tag}-{:?}.{ext}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&p, data).expect("writing the fuzz input to a temp file");
    p
}

/// For the `las` target: panics raised inside the `las`/`laz` crates are not
/// findings, because tetto runs their decoders under `catch_unwind` and turns a panic
/// into `LasError::Corrupt` (libFuzzer's panic hook would abort on them first). Any
/// other panic still goes to libFuzzer's hook and aborts; a decoder panic that tetto
/// failed to catch still aborts too, in libfuzzer-sys's own `catch_unwind`.
pub fn tolerate_caught_decoder_panics() {
    let fuzzer_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let in_decoder = info.location().is_some_and(|l| {
            let f = l.file();
            f.contains("/laz-") || f.contains("/las-")
        });
        if !in_decoder {
            fuzzer_hook(info);
        }
    }));
}

/// The errors tetto returned while a harness ran, each as its message followed by its
/// causes (`message: cause: cause`), in the order the calls were made.
pub type Errors = Vec<String>;

fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        // Many of tetto's messages already quote their cause.
        let text = c.to_string();
        if !s.contains(&text) {
            s.push_str(": ");
            s.push_str(&text);
        }
        cause = c.source();
    }
    s
}

/// (a) LAS/LAZ: `open`, then `next_chunk` until the end (at most
/// [`LAS_MAX_POINTS`]), sequential and parallel LAZ decoding, and `read_chunks`.
pub fn las(data: &[u8]) {
    las_errors(data);
}

/// [`las`], returning the errors.
pub fn las_errors(data: &[u8]) -> Errors {
    let mut errors = Errors::new();
    let p = temp_file("las", "laz", data);
    for parallel in [false, true] {
        let mut src = match tetto::io::las::open_with(&p, parallel) {
            Ok(src) => src,
            Err(e) => {
                errors.push(chain(&e));
                continue;
            }
        };
        let declared = src.point_count;
        let mut n = 0u64;
        while n < LAS_MAX_POINTS {
            match src.next_chunk(4096) {
                Ok(Some(pts)) => {
                    assert!(
                        !pts.is_empty() && pts.len() <= 4096,
                        "chunk of {}",
                        pts.len()
                    );
                    n += pts.len() as u64;
                }
                Ok(None) => {
                    assert_eq!(n, declared, "the stream ended before the header's count");
                    break;
                }
                Err(e) => {
                    errors.push(chain(&e));
                    break;
                }
            }
        }
        assert_eq!(src.points_read(), n);
    }
    // `read_chunks` on a file small enough to read to the end.
    if let Ok(mut src) = tetto::io::las::open_with(&p, false) {
        if src.point_count <= LAS_MAX_POINTS {
            let mut seen = 0u64;
            let r = src.read_chunks(1000, |pts| {
                seen += pts.len() as u64;
                Ok::<(), tetto::io::las::LasError>(())
            });
            match r {
                Ok(total) => {
                    assert_eq!(total, seen);
                    assert_eq!(total, src.point_count);
                }
                Err(e) => errors.push(chain(&e)),
            }
        }
    }
    let _ = std::fs::remove_file(&p);
    errors
}

/// (b) Footprint files: a GeoPackage when the bytes are an SQLite database, else
/// GeoJSON; read with the default options and with features indexed by position.
pub fn footprints(data: &[u8]) {
    footprints_errors(data);
}

/// [`footprints`], returning the errors (reading; validation problems are not errors).
pub fn footprints_errors(data: &[u8]) -> Errors {
    let mut errors = Errors::new();
    let ext = if data.starts_with(b"SQLite format 3\0") {
        "gpkg"
    } else {
        "geojson"
    };
    let p = temp_file("footprints", ext, data);
    let indexed = tetto::io::footprints::ReadOptions {
        index_as_ref: true,
        ..Default::default()
    };
    for opts in [tetto::io::footprints::ReadOptions::default(), indexed] {
        match tetto::io::footprints::read(&p, &opts) {
            Ok(file) => {
                for f in &file.features {
                    // Validation runs on every imported feature: it must not panic either.
                    let _ = tetto::io::footprints::validate(f);
                }
            }
            Err(e) => errors.push(chain(&e)),
        }
    }
    let _ = std::fs::remove_file(&p);
    errors
}

/// (c) GeoTIFF DTMs.
pub fn geotiff(data: &[u8]) {
    geotiff_errors(data);
}

/// [`geotiff`], returning the error.
pub fn geotiff_errors(data: &[u8]) -> Errors {
    let p = temp_file("geotiff", "tif", data);
    let errors = tetto::io::geotiff::read(&p)
        .err()
        .map(|e| chain(&e))
        .into_iter()
        .collect();
    let _ = std::fs::remove_file(&p);
    errors
}

/// Reads numbers off the fuzz input; zeros once it runs out.
pub struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    pub fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }

    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// Any finite f64 (non-finite bit patterns become 0).
    pub fn f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        let v = f64::from_le_bytes(b);
        if v.is_finite() {
            v
        } else {
            0.0
        }
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

fn ring3(b: &mut Bytes, max: u8) -> Vec<Point3<f64>> {
    let n = b.u8() % (max + 1);
    let mut ring: Vec<Point3<f64>> = (0..n)
        .map(|_| Point3::new(b.f64(), b.f64(), b.f64()))
        .collect();
    // Sometimes already closed, to check the writer does not close it twice.
    if b.u8() & 1 == 1 {
        if let Some(&first) = ring.first() {
            ring.push(first);
        }
    }
    ring
}

/// What the writer promises to write for a ring: closed, the first vertex repeated
/// at the end unless it already is (rings of 0 or 1 vertex stay as they are).
fn closed3(ring: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let mut r = ring.to_vec();
    if r.len() > 1 && r.first() != r.last() {
        r.push(r[0]);
    }
    r
}

fn srid(b: &mut Bytes) -> Option<i32> {
    match b.u8() % 3 {
        0 => None,
        1 => Some(28992),
        _ => Some(b.u32() as i32),
    }
}

/// (d) WKB/EWKB. The first byte picks the mode:
/// - 0: the input bytes go straight into both readers, which must not panic;
/// - 1: a solid (or one face) is built from the bytes, written as EWKB and read back
///   with `read_polygons_z` (exact, bit for bit) and `read_multipolygon` (x, y);
/// - 2: a 2D multipolygon (or polygon) likewise with `read_multipolygon`.
pub fn wkb(data: &[u8]) {
    wkb_errors(data);
}

/// [`wkb`], returning the errors of mode 0 (in the round trips an error is a finding).
pub fn wkb_errors(data: &[u8]) -> Errors {
    let mut b = Bytes(data);
    let mut errors = Errors::new();
    match b.u8() % 3 {
        0 => {
            if let Err(e) = wkb::read_polygons_z(b.0) {
                errors.push(chain(&e));
            }
            if let Err(e) = wkb::read_multipolygon(b.0) {
                errors.push(chain(&e));
            }
        }
        1 => wkb_solid(&mut b),
        _ => wkb_2d(&mut b),
    }
    errors
}

fn wkb_solid(b: &mut Bytes) {
    let srid = srid(b);
    let one_face = b.u8() & 1 == 1;
    let n_faces = if one_face { 1 } else { b.u8() % 17 };
    let faces: Vec<Face> = (0..n_faces)
        .map(|_| {
            let kind = match b.u8() % 3 {
                0 => SurfaceKind::Roof,
                1 => SurfaceKind::Wall,
                _ => SurfaceKind::Ground,
            };
            let exterior = ring3(b, 32);
            let n_holes = b.u8() % 4;
            let interiors = (0..n_holes).map(|_| ring3(b, 16)).collect();
            Face {
                kind,
                exterior,
                interiors,
            }
        })
        .collect();
    let bytes = if one_face {
        wkb::face_to_ewkb(&faces[0], srid)
    } else {
        wkb::solid_to_ewkb(
            &Solid {
                faces: faces.clone(),
            },
            srid,
        )
    };
    let back = wkb::read_polygons_z(&bytes).expect("our EWKB reads back in 3D");
    let want: Vec<Vec<Vec<Point3<f64>>>> = faces
        .iter()
        .map(|f| {
            std::iter::once(&f.exterior)
                .chain(&f.interiors)
                .map(|r| closed3(r))
                .collect()
        })
        .collect();
    assert_eq!(bits3(&back), bits3(&want), "3D round trip");

    let (flat, srid_back) = wkb::read_multipolygon(&bytes).expect("our EWKB reads back in 2D");
    assert_eq!(srid_back, srid);
    assert_eq!(flat.0.len(), want.len());
    for (p, w) in flat.0.iter().zip(&want) {
        let rings: Vec<&LineString<f64>> =
            std::iter::once(p.exterior()).chain(p.interiors()).collect();
        assert_eq!(rings.len(), w.len().max(1));
        for (r, wr) in rings.iter().zip(w) {
            let got: Vec<(u64, u64)> = r.0.iter().map(|c| (c.x.to_bits(), c.y.to_bits())).collect();
            let carried: Vec<(u64, u64)> =
                wr.iter().map(|q| (q.x.to_bits(), q.y.to_bits())).collect();
            assert_eq!(got, carried, "2D view of a 3D ring");
        }
    }
}

fn bits3(p: &[Vec<Vec<Point3<f64>>>]) -> Vec<Vec<Vec<[u64; 3]>>> {
    p.iter()
        .map(|poly| {
            poly.iter()
                .map(|r| {
                    r.iter()
                        .map(|q| [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()])
                        .collect()
                })
                .collect()
        })
        .collect()
}

fn ring2(b: &mut Bytes, max: u8) -> LineString<f64> {
    let n = b.u8() % (max + 1);
    LineString(
        (0..n)
            .map(|_| Coord {
                x: b.f64(),
                y: b.f64(),
            })
            .collect(),
    )
}

fn wkb_2d(b: &mut Bytes) {
    let srid = srid(b);
    let one = b.u8() & 1 == 1;
    let n = if one { 1 } else { b.u8() % 9 };
    let mp = MultiPolygon(
        (0..n)
            .map(|_| {
                let ext = ring2(b, 32);
                let holes = (0..b.u8() % 4).map(|_| ring2(b, 16)).collect();
                Polygon::new(ext, holes)
            })
            .collect(),
    );
    let bytes = if one {
        wkb::polygon_to_ewkb(&mp.0[0], srid)
    } else {
        wkb::multipolygon_to_ewkb(&mp, srid)
    };
    let (back, srid_back) = wkb::read_multipolygon(&bytes).expect("our EWKB reads back");
    assert_eq!(srid_back, srid);
    assert_eq!(bits2(&back), bits2(&mp), "2D round trip");
}

fn bits2(mp: &MultiPolygon<f64>) -> Vec<Vec<Vec<(u64, u64)>>> {
    mp.0.iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                // The writer leaves out empty rings; an empty polygon has no rings.
                .filter(|r| !r.0.is_empty())
                .map(|r| r.0.iter().map(|c| (c.x.to_bits(), c.y.to_bits())).collect())
                .collect()
        })
        .collect()
}

/// (e) Reconstruction on a footprint of 3-64 vertices (plus maybe a hole) within
/// +-327 m of an origin, and up to 2000 points over its box, on flat ground.
/// `reconstruct` must return a solid with faces or an error; never panic. Returns the
/// time it took (the fuzz target treats more than [`RECON_HANG`] as a hang).
pub fn recon(data: &[u8]) -> Duration {
    recon_errors(data).0
}

/// [`recon`], returning the time and the error.
pub fn recon_errors(data: &[u8]) -> (Duration, Errors) {
    let mut b = Bytes(data);
    let (ox, oy) = if b.u8() & 1 == 1 {
        (85_000.0, 447_000.0)
    } else {
        (0.0, 0.0)
    };
    let coord = |b: &mut Bytes| f64::from(b.u16() as i16) / 100.0;
    let ring = |b: &mut Bytes, n: usize| -> LineString<f64> {
        LineString(
            (0..n)
                .map(|_| Coord {
                    x: ox + coord(b),
                    y: oy + coord(b),
                })
                .collect(),
        )
    };
    let n = 3 + usize::from(b.u8()) % 62;
    let exterior = ring(&mut b, n);
    let holes = if b.u8() % 4 == 0 {
        let m = 3 + usize::from(b.u8()) % 8;
        vec![ring(&mut b, m)]
    } else {
        vec![]
    };
    let footprint = MultiPolygon(vec![Polygon::new(exterior, holes)]);
    let ground_z = f64::from(b.u8()) / 10.0 - 5.0;
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for c in footprint.0[0].exterior().0.iter() {
        x0 = x0.min(c.x);
        y0 = y0.min(c.y);
        x1 = x1.max(c.x);
        y1 = y1.max(c.y);
    }
    let n_points = usize::from(b.u16()) % 2001;
    let mut points = Vec::with_capacity(n_points);
    for _ in 0..n_points {
        if b.is_empty() {
            break;
        }
        let fx = f64::from(b.u16()) / 65535.0;
        let fy = f64::from(b.u16()) / 65535.0;
        let z = ground_z + f64::from(b.u16()) / 1000.0; // up to ~65 m above ground
        let class = [1, 2, 6, 6, 6, 0, 3, 9][usize::from(b.u8() % 8)];
        let r = b.u8();
        points.push(LidarPoint {
            x: x0 - 1.0 + fx * (x1 - x0 + 2.0),
            y: y0 - 1.0 + fy * (y1 - y0 + 2.0),
            z,
            class,
            return_number: 1 + (r & 3),
            number_of_returns: 1 + ((r >> 2) & 3).max(r & 3),
        });
    }
    let ground = FlatGround(ground_z);
    let input = tetto::recon::BuildingInput {
        footprint: &footprint,
        points: &points,
        ground: &ground,
    };
    let t0 = Instant::now();
    let errors = match tetto::recon::reconstruct(&input, &tetto::recon::Params::default()) {
        Ok(r) => {
            assert!(!r.best_solid().faces.is_empty(), "Ok without a solid");
            Errors::new()
        }
        Err(e) => vec![chain(&e)],
    };
    (t0.elapsed(), errors)
}
