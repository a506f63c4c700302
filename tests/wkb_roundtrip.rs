//! Our EWKB through PostGIS and back: a few hundred pseudo-random (fixed seed) solids,
//! faces, multipolygons and polygons are written with `tetto::geom::wkb`, parsed by
//! `ST_GeomFromEWKB($1)`, returned by `ST_AsEWKB`, and read with our reader. The
//! geometry must come back exactly (bit for bit, and PostGIS must send the very bytes
//! we wrote), and `ST_NPoints`/`ST_SRID` must agree with what we wrote.

mod common;

use geo::{Coord, LineString, MultiPolygon, Polygon};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use common::TestDb;
use tetto::geom::wkb;
use tetto::geom::{Face, Solid, SurfaceKind};

/// A coordinate: mostly ordinary values at map scale, sometimes awkward ones.
fn coord(rng: &mut ChaCha8Rng, origin: f64) -> f64 {
    match rng.random_range(0..20) {
        0 => -0.0,
        1 => 0.1,
        2 => 1e15 + 0.5,
        3 => -1e-300,
        4 => f64::from_bits(rng.random::<u64>() >> 12), // tiny, often subnormal
        _ => origin + rng.random_range(-500.0..500.0),
    }
}

fn srid(rng: &mut ChaCha8Rng) -> Option<i32> {
    match rng.random_range(0..4) {
        0 => None,
        1 => Some(4326),
        2 => Some(rng.random_range(1..999_999)),
        _ => Some(28992),
    }
}

/// An open ring of `n` vertices (PostGIS wants at least 3 distinct ones).
fn ring3(rng: &mut ChaCha8Rng, n: usize, o: [f64; 3]) -> Vec<Point3<f64>> {
    (0..n)
        .map(|_| Point3::new(coord(rng, o[0]), coord(rng, o[1]), coord(rng, o[2])))
        .collect()
}

fn random_face(rng: &mut ChaCha8Rng, o: [f64; 3]) -> Face {
    let n = rng.random_range(3..24);
    let mut exterior = ring3(rng, n, o);
    if rng.random_bool(0.3) {
        exterior.push(exterior[0]); // already closed: must not be closed twice
    }
    let interiors = (0..rng.random_range(0..3))
        .map(|_| {
            let m = rng.random_range(3..9);
            ring3(rng, m, o)
        })
        .collect();
    let kind = [SurfaceKind::Roof, SurfaceKind::Wall, SurfaceKind::Ground][rng.random_range(0..3)];
    Face {
        kind,
        exterior,
        interiors,
    }
}

fn ring2(rng: &mut ChaCha8Rng, n: usize, o: [f64; 2]) -> LineString<f64> {
    LineString(
        (0..n)
            .map(|_| Coord {
                x: coord(rng, o[0]),
                y: coord(rng, o[1]),
            })
            .collect(),
    )
}

fn random_polygon(rng: &mut ChaCha8Rng, o: [f64; 2]) -> Polygon<f64> {
    let n = rng.random_range(3..30);
    let ext = ring2(rng, n, o);
    let holes = (0..rng.random_range(0..3))
        .map(|_| ring2(rng, 4, o))
        .collect();
    Polygon::new(ext, holes)
}

/// Closed rings as the writer promises them.
fn closed(ring: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let mut r = ring.to_vec();
    if r.first() != r.last() {
        r.push(r[0]);
    }
    r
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

fn bits2(mp: &MultiPolygon<f64>) -> Vec<Vec<Vec<[u64; 2]>>> {
    mp.0.iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(|r| r.0.iter().map(|c| [c.x.to_bits(), c.y.to_bits()]).collect())
                .collect()
        })
        .collect()
}

/// What one geometry should come back as.
enum Want {
    Z(Vec<Vec<Vec<Point3<f64>>>>),
    Flat(MultiPolygon<f64>),
}

impl Want {
    fn npoints(&self) -> usize {
        match self {
            Want::Z(p) => p.iter().flatten().map(Vec::len).sum(),
            Want::Flat(mp) => mp
                .0
                .iter()
                .map(|p| {
                    p.exterior().0.len() + p.interiors().iter().map(|r| r.0.len()).sum::<usize>()
                })
                .sum(),
        }
    }
}

fn faces_want(faces: &[Face]) -> Want {
    Want::Z(
        faces
            .iter()
            .map(|f| {
                std::iter::once(&f.exterior)
                    .chain(&f.interiors)
                    .map(|r| closed(r))
                    .collect()
            })
            .collect(),
    )
}

#[tokio::test]
async fn our_ewkb_survives_postgis_exactly() {
    let db = TestDb::new().await;
    let client = db.connect().await;
    client
        .batch_execute("CREATE EXTENSION IF NOT EXISTS postgis")
        .await
        .unwrap();
    let stmt = client
        .prepare(
            "SELECT ST_AsEWKB(g), ST_NPoints(g), ST_SRID(g) \
             FROM (SELECT ST_GeomFromEWKB($1::bytea) AS g) s",
        )
        .await
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0x7e77_0f02);
    let mut counts = [0usize; 4];
    for i in 0..400 {
        let srid = srid(&mut rng);
        let o3 = [
            rng.random_range(-1e6..1e6),
            rng.random_range(-1e6..1e7),
            rng.random_range(-50.0..500.0),
        ];
        let kind = i % 4;
        counts[kind] += 1;
        let (bytes, want) = match kind {
            0 => {
                let solid = Solid {
                    faces: (0..rng.random_range(1..14))
                        .map(|_| random_face(&mut rng, o3))
                        .collect(),
                };
                let w = faces_want(&solid.faces);
                (wkb::solid_to_ewkb(&solid, srid), w)
            }
            1 => {
                let face = random_face(&mut rng, o3);
                let w = faces_want(std::slice::from_ref(&face));
                (wkb::face_to_ewkb(&face, srid), w)
            }
            2 => {
                let mp = MultiPolygon(
                    (0..rng.random_range(1..6))
                        .map(|_| random_polygon(&mut rng, [o3[0], o3[1]]))
                        .collect(),
                );
                (wkb::multipolygon_to_ewkb(&mp, srid), Want::Flat(mp))
            }
            _ => {
                let p = random_polygon(&mut rng, [o3[0], o3[1]]);
                (
                    wkb::polygon_to_ewkb(&p, srid),
                    Want::Flat(MultiPolygon(vec![p])),
                )
            }
        };
        let row = client
            .query_one(&stmt, &[&bytes])
            .await
            .unwrap_or_else(|e| panic!("geometry {i}: PostGIS refused our EWKB: {e}"));
        let back: Vec<u8> = row.get(0);
        let npoints: i32 = row.get(1);
        let srid_back: i32 = row.get(2);
        assert_eq!(srid_back, srid.unwrap_or(0), "geometry {i}: ST_SRID");
        assert_eq!(npoints as usize, want.npoints(), "geometry {i}: ST_NPoints");
        match &want {
            Want::Z(w) => {
                let got = wkb::read_polygons_z(&back).unwrap();
                assert_eq!(bits3(&got), bits3(w), "geometry {i}: 3D coordinates");
            }
            Want::Flat(mp) => {
                let (got, s) = wkb::read_multipolygon(&back).unwrap();
                assert_eq!(s, srid, "geometry {i}: EWKB SRID");
                assert_eq!(bits2(&got), bits2(mp), "geometry {i}: 2D coordinates");
            }
        }
        // The strongest form: PostGIS writes back the very bytes we wrote.
        assert_eq!(back, bytes, "geometry {i}: EWKB bytes differ");
    }
    assert!(counts.iter().all(|&c| c == 100));
}
