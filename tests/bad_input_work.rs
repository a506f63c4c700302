//! Bad input that reaches `tetto work`: rows written straight into the tables (as a
//! QGIS edit or a hand-written INSERT would, past the importer's checks). Each case
//! ends as a failed job whose `last_error` says what is wrong with which footprint, or
//! as a model that records how the worker coped; a failed job leaves no building row;
//! the good footprint next to them is built; the worker exits 0.
//!
//! The cases (all EPSG:28992, 10 x 8 m unless said otherwise):
//!
//! - `bowtie`: a self-intersecting ring;
//! - `spike`: a ring that runs out 12 m and back along the same line;
//! - `zero-area`: a 10 m x 10 nm sliver;
//! - `nan`: a vertex with a NaN coordinate;
//! - `vertices-100k`: a valid circle of 100,000 vertices (simplified, then built);
//! - `no-points`: a footprint with no stored points;
//! - `corrupt-chunk`: a stored point chunk whose bytes do not hold its point count;
//! - `nodata-dtm`: a DTM tile under the footprint that is nodata everywhere (the ground
//!   comes from the points, and the building says so);
//! - `outside-dtm`: a footprint far from the only DTM tile (likewise);
//! - `good`: a plain rectangle, which must be built.

mod common;

use common::{output_text, TestDb};
use tetto::db::points::ChunkBuilder;
use tetto::geom::{class, LidarPoint, Raster};
use tokio_postgres::Client;

const SRID: i32 = 28992;

/// Inserts a footprint from WKT (no checks, as SQL allows) and returns its id.
async fn insert_wkt(c: &Client, name: &str, wkt: &str) -> i64 {
    c.query_one(
        "INSERT INTO tetto.footprint (ref, geom) \
         VALUES ($1, ST_Multi(ST_GeomFromText($2, 28992))) RETURNING id",
        &[&name, &wkt],
    )
    .await
    .unwrap_or_else(|e| panic!("inserting {name}: {e}"))
    .get(0)
}

fn rect_wkt(x0: f64, y0: f64) -> String {
    let (x1, y1) = (x0 + 10.0, y0 + 8.0);
    format!("POLYGON(({x0} {y0},{x1} {y0},{x1} {y1},{x0} {y1},{x0} {y0}))")
}

/// Stores one chunk of `points` for footprint `id`, with its bytes cut to `keep` when
/// given.
async fn store_points(c: &Client, id: i64, points: &[LidarPoint], keep: Option<usize>) {
    let file: i32 = c
        .query_one(
            "INSERT INTO tetto.point_file (path, size_bytes, point_count, points_kept) \
             VALUES ('bad-input-' || $1::text, 0, 0, 0) RETURNING id",
            &[&id.to_string()],
        )
        .await
        .expect("point_file")
        .get(0);
    let mut b = ChunkBuilder::new();
    for p in points {
        b.push(p);
    }
    let chunk = b.take().expect("a chunk");
    let mut data = chunk.data;
    if let Some(k) = keep {
        data.truncate(k);
    }
    c.execute(
        "INSERT INTO tetto.footprint_points (footprint_id, file_id, chunk, npoints, ox, oy, oz, data) \
         VALUES ($1, $2, 0, $3, $4, $5, $6, $7)",
        &[
            &id,
            &file,
            &(chunk.npoints as i32),
            &chunk.origin[0],
            &chunk.origin[1],
            &chunk.origin[2],
            &data,
        ],
    )
    .await
    .expect("storing points");
}

/// Roof points at 12 m on a 0.5 m grid over the box, ground points at 2 m around it.
fn points_for(x0: f64, y0: f64, w: f64, h: f64) -> Vec<LidarPoint> {
    let mut out = Vec::new();
    let p = |x, y, z, class| LidarPoint {
        x,
        y,
        z,
        class,
        return_number: 1,
        number_of_returns: 1,
    };
    let mut y = y0 + 0.25;
    while y < y0 + h {
        let mut x = x0 + 0.25;
        while x < x0 + w {
            out.push(p(x, y, 12.0, class::BUILDING));
            x += 0.5;
        }
        y += 0.5;
    }
    for k in 0..40 {
        let t = k as f64 / 40.0 * std::f64::consts::TAU;
        let (cx, cy) = (x0 + w / 2.0, y0 + h / 2.0);
        out.push(p(
            cx + (w / 2.0 + 0.4) * t.cos(),
            cy + (h / 2.0 + 0.4) * t.sin(),
            2.0,
            class::GROUND,
        ));
    }
    out
}

/// Stores a 20 x 20 m DTM tile with its south-west corner at (x0, y0), every cell
/// `value`; `value = NODATA` makes a tile with no data at all.
async fn dtm_tile(c: &Client, x0: f64, y0: f64, value: f64) {
    const NODATA: f64 = -9999.0;
    let tile = Raster {
        origin_x: x0,
        origin_y: y0 + 20.0,
        cell_x: 1.0,
        cell_y: 1.0,
        width: 20,
        height: 20,
        nodata: Some(NODATA),
        values: vec![value; 400],
    };
    let wkb = tetto::io::pgraster::encode(&tile, SRID).expect("encoding a tile");
    c.execute(
        "INSERT INTO tetto.dtm (rast, filename) VALUES (ST_RastFromWKB($1), 'bad-input.tif')",
        &[&wkb],
    )
    .await
    .expect("storing a DTM tile");
}

struct Outcome {
    state: String,
    last_error: Option<String>,
    building: Option<(String, bool, Option<String>)>,
}

async fn outcome(c: &Client, id: i64) -> Outcome {
    let j = c
        .query_one(
            "SELECT state::text, last_error FROM tetto.job WHERE footprint_id = $1",
            &[&id],
        )
        .await
        .expect("job row");
    let b = c
        .query_opt(
            "SELECT lod, valid, ground_source FROM tetto.building WHERE footprint_id = $1",
            &[&id],
        )
        .await
        .expect("building row");
    Outcome {
        state: j.get(0),
        last_error: j.get(1),
        building: b.map(|r| (r.get(0), r.get(1), r.get(2))),
    }
}

#[tokio::test(flavor = "multi_thread")]
async fn bad_rows_fail_their_own_job_with_the_reason_and_the_rest_is_built() {
    let db = TestDb::migrated(SRID).await;
    let c = db.connect().await;
    let (bx, by) = (85_000.0, 447_000.0);
    let at = |i: usize| (bx + 40.0 * i as f64, by);

    let mut cases: Vec<(&str, i64)> = Vec::new();
    let (x, y) = at(0);
    let id = insert_wkt(
        &c,
        "bowtie",
        &format!(
            "POLYGON(({x} {y},{} {},{} {y},{x} {},{x} {y}))",
            x + 10.0,
            y + 8.0,
            x + 10.0,
            y + 8.0
        ),
    )
    .await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    cases.push(("bowtie", id));

    let (x, y) = at(1);
    let id = insert_wkt(
        &c,
        "spike",
        &format!(
            "POLYGON(({x} {y},{x1} {y},{x1} {y1},{xm} {y1},{xm} {ys},{xm} {y1},{x} {y1},{x} {y}))",
            x1 = x + 10.0,
            y1 = y + 8.0,
            xm = x + 5.0,
            ys = y + 20.0
        ),
    )
    .await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    cases.push(("spike", id));

    let (x, y) = at(2);
    let id = insert_wkt(
        &c,
        "zero-area",
        &format!(
            "POLYGON(({x} {y},{x1} {y},{x1} {y1},{x} {y1},{x} {y}))",
            x1 = x + 10.0,
            y1 = y + 1e-8
        ),
    )
    .await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    cases.push(("zero-area", id));

    let (x, y) = at(3);
    let id: i64 = c
        .query_one(
            "INSERT INTO tetto.footprint (ref, geom) VALUES ('nan', ST_SetSRID(ST_Multi(ST_MakePolygon(ST_MakeLine(ARRAY[
                 ST_MakePoint($1::float8, $2::float8), ST_MakePoint($1::float8 + 10, $2::float8),
                 ST_MakePoint('NaN'::float8, $2::float8 + 8), ST_MakePoint($1::float8, $2::float8 + 8),
                 ST_MakePoint($1::float8, $2::float8)]))), 28992)) RETURNING id",
            &[&x, &y],
        )
        .await
        .expect("PostGIS stores a NaN vertex")
        .get(0);
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    cases.push(("nan", id));

    let (x, y) = at(4);
    let id: i64 = c
        .query_one(
            // i = 0 is exactly (x + 11, y + 4): the appended point closes the ring.
            "INSERT INTO tetto.footprint (ref, geom) VALUES ('vertices-100k', ST_SetSRID(ST_Multi(ST_MakePolygon(ST_MakeLine(
                 ARRAY(SELECT ST_MakePoint($1::float8 + 5 + 6 * cos(2 * pi() * i / 100000.0), $2::float8 + 4 + 6 * sin(2 * pi() * i / 100000.0))
                       FROM generate_series(0, 99999) AS i ORDER BY i)
                 || ST_MakePoint($1::float8 + 11, $2::float8 + 4)))), 28992)) RETURNING id",
            &[&x, &y],
        )
        .await
        .expect("inserting the 100k-vertex circle")
        .get(0);
    store_points(&c, id, &points_for(x - 1.0, y - 2.0, 12.0, 12.0), None).await;
    cases.push(("vertices-100k", id));

    let (x, y) = at(5);
    let id = insert_wkt(&c, "no-points", &rect_wkt(x, y)).await;
    cases.push(("no-points", id));

    let (x, y) = at(6);
    let id = insert_wkt(&c, "corrupt-chunk", &rect_wkt(x, y)).await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), Some(10)).await;
    cases.push(("corrupt-chunk", id));

    let (x, y) = at(7);
    let id = insert_wkt(&c, "nodata-dtm", &rect_wkt(x, y)).await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    dtm_tile(&c, x - 5.0, y - 5.0, -9999.0).await;
    cases.push(("nodata-dtm", id));

    let (x, y) = at(8);
    let id = insert_wkt(&c, "outside-dtm", &rect_wkt(x, y)).await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    dtm_tile(&c, x + 5_000.0, y + 5_000.0, 2.0).await;
    cases.push(("outside-dtm", id));

    let (x, y) = at(9);
    let id = insert_wkt(&c, "good", &rect_wkt(x, y)).await;
    store_points(&c, id, &points_for(x, y, 10.0, 8.0), None).await;
    cases.push(("good", id));

    let out = db.tetto(&["work", "--until-empty", "--max-attempts", "1"]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");

    for (name, id) in &cases {
        let o = outcome(&c, *id).await;
        let err = o.last_error.clone().unwrap_or_default();
        // Failures: (case, words the reason must contain).
        let expect_failure: Option<&[&str]> = match *name {
            "bowtie" => Some(&["footprint", "self-intersection"]),
            "spike" => Some(&["footprint", "spike"]),
            "zero-area" => Some(&["footprint", "zero area"]),
            "nan" => Some(&["footprint", "not finite"]),
            "no-points" => Some(&["no points"]),
            "corrupt-chunk" => Some(&["point chunk"]),
            _ => None,
        };
        match expect_failure {
            Some(words) => {
                assert_eq!(o.state, "failed", "{name}: {err}\n{text}");
                assert!(
                    o.building.is_none(),
                    "{name}: a failed job left a building row"
                );
                assert!(
                    err.contains(&id.to_string()),
                    "{name}: the reason does not name footprint {id}: {err}"
                );
                for w in words {
                    assert!(err.contains(w), "{name}: reason without '{w}': {err}");
                }
            }
            None => {
                assert_eq!(o.state, "done", "{name}: {err}\n{text}");
                let (lod, valid, source) = o.building.expect("a building row");
                assert!(valid, "{name}: LoD {lod} invalid");
                if name.ends_with("-dtm") {
                    assert_eq!(source.as_deref(), Some("ground points"), "{name}");
                }
            }
        }
    }
}
