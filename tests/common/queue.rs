//! Queue and worker test helpers: seeded footprints with packed points, waiting for a
//! condition, job counts, and running `tetto work` processes.
#![allow(dead_code)]

use std::future::Future;
use std::time::{Duration, Instant};

use nalgebra::Point3;
use tetto::db::points::ChunkBuilder;
use tetto::geom::{class, Face, LidarPoint, Solid, SurfaceKind};
use tokio_postgres::Client;

/// The roof height the seeded points give (70th percentile of class 6).
pub const ROOF_Z: f64 = 12.0;
/// The ground height the seeded points give (5th percentile of class 2).
pub const GROUND_Z: f64 = 2.0;

/// Inserts `n` rectangular footprints (10 x 8 m on a 20 m grid, refs `B<i>`) with
/// `attrs`, returning their ids in order. Each gets ground points at GROUND_Z and roof
/// points at ROOF_Z (pass `points = false` for footprints without points).
pub async fn seed(client: &Client, n: usize, attrs: &str, points: bool) -> Vec<i64> {
    let start: i64 = client
        .query_one("SELECT count(*) FROM tetto.footprint", &[])
        .await
        .unwrap()
        .get(0);
    let rows = client
        .query(
            "INSERT INTO tetto.footprint (ref, geom, attrs)
             SELECT 'B' || i, ST_Multi(ST_MakeEnvelope(85000 + (i % 100) * 20, 447000 + (i / 100) * 20,
                    85010 + (i % 100) * 20, 447008 + (i / 100) * 20, 28992)), $3::text::jsonb
             FROM generate_series($1::bigint, $2::bigint) AS i
             RETURNING id",
            &[&start, &(start + n as i64 - 1), &attrs],
        )
        .await
        .unwrap();
    let mut ids: Vec<i64> = rows.iter().map(|r| r.get(0)).collect();
    ids.sort_unstable();
    if points {
        add_points(client, &ids).await;
    }
    ids
}

/// Stores points for these footprints (one chunk each) in a new point_file.
pub async fn add_points(client: &Client, ids: &[i64]) {
    let file: i32 = client
        .query_one(
            "INSERT INTO tetto.point_file (path, size_bytes, point_count, points_kept)
             VALUES ('test-' || gen_random_uuid(), 0, 0, 0) RETURNING id",
            &[],
        )
        .await
        .unwrap()
        .get(0);
    let geoms = client
        .query(
            "SELECT id, ST_XMin(geom), ST_YMin(geom) FROM tetto.footprint WHERE id = ANY($1) ORDER BY id",
            &[&ids.to_vec()],
        )
        .await
        .unwrap();
    let (mut fid, mut ox, mut oy, mut oz, mut np, mut data) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for r in &geoms {
        let (id, x0, y0): (i64, f64, f64) = (r.get(0), r.get(1), r.get(2));
        let mut b = ChunkBuilder::new();
        for k in 0..40 {
            let (x, y) = (x0 + 1.0 + (k % 8) as f64, y0 + 1.0 + (k / 8) as f64);
            let ground = k % 4 == 0;
            b.push(&LidarPoint {
                x,
                y,
                z: if ground { GROUND_Z } else { ROOF_Z },
                class: if ground {
                    class::GROUND
                } else {
                    class::BUILDING
                },
                return_number: 1,
                number_of_returns: 1,
            });
        }
        let c = b.take().unwrap();
        fid.push(id);
        ox.push(c.origin[0]);
        oy.push(c.origin[1]);
        oz.push(c.origin[2]);
        np.push(c.npoints as i32);
        data.push(c.data);
    }
    client
        .execute(
            "INSERT INTO tetto.footprint_points (footprint_id, file_id, chunk, npoints, ox, oy, oz, data)
             SELECT f, $2, 0, n, x, y, z, d
             FROM unnest($1::bigint[], $3::int[], $4::float8[], $5::float8[], $6::float8[], $7::bytea[])
                  AS u(f, n, x, y, z, d)",
            &[&fid, &file, &np, &ox, &oy, &oz, &data],
        )
        .await
        .unwrap();
}

/// A closed unit-less box solid (6 faces), for storing without a reconstructor.
pub fn box_solid(x0: f64, y0: f64, z0: f64, x1: f64, y1: f64, z1: f64) -> Solid {
    let p = |x, y, z| Point3::new(x, y, z);
    let f = |kind, pts: Vec<Point3<f64>>| Face {
        kind,
        exterior: pts,
        interiors: vec![],
    };
    Solid {
        faces: vec![
            f(
                SurfaceKind::Ground,
                vec![p(x0, y0, z0), p(x0, y1, z0), p(x1, y1, z0), p(x1, y0, z0)],
            ),
            f(
                SurfaceKind::Roof,
                vec![p(x0, y0, z1), p(x1, y0, z1), p(x1, y1, z1), p(x0, y1, z1)],
            ),
            f(
                SurfaceKind::Wall,
                vec![p(x0, y0, z0), p(x1, y0, z0), p(x1, y0, z1), p(x0, y0, z1)],
            ),
            f(
                SurfaceKind::Wall,
                vec![p(x1, y0, z0), p(x1, y1, z0), p(x1, y1, z1), p(x1, y0, z1)],
            ),
            f(
                SurfaceKind::Wall,
                vec![p(x1, y1, z0), p(x0, y1, z0), p(x0, y1, z1), p(x1, y1, z1)],
            ),
            f(
                SurfaceKind::Wall,
                vec![p(x0, y1, z0), p(x0, y0, z0), p(x0, y0, z1), p(x0, y1, z1)],
            ),
        ],
    }
}

/// Polls `cond` every 20 ms until it holds; panics with `what` after `timeout`.
pub async fn wait_until<F, Fut>(timeout: Duration, what: &str, mut cond: F) -> Duration
where
    F: FnMut() -> Fut,
    Fut: Future<Output = bool>,
{
    let start = Instant::now();
    loop {
        if cond().await {
            return start.elapsed();
        }
        assert!(
            start.elapsed() < timeout,
            "timed out after {timeout:?} waiting for {what}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Jobs per state: (pending, running, done, failed).
pub async fn counts(client: &Client) -> (i64, i64, i64, i64) {
    let r = client
        .query_one(
            "SELECT count(*) FILTER (WHERE state = 'pending'), count(*) FILTER (WHERE state = 'running'),
                    count(*) FILTER (WHERE state = 'done'), count(*) FILTER (WHERE state = 'failed')
             FROM tetto.job",
            &[],
        )
        .await
        .unwrap();
    (r.get(0), r.get(1), r.get(2), r.get(3))
}

/// Sum of job.finishes and the number of building rows.
pub async fn finishes_and_buildings(client: &Client) -> (i64, i64) {
    let r = client
        .query_one(
            "SELECT (SELECT coalesce(sum(finishes), 0)::bigint FROM tetto.job),
                    (SELECT count(*) FROM tetto.building)",
            &[],
        )
        .await
        .unwrap();
    (r.get(0), r.get(1))
}
