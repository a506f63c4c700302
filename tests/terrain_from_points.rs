//! `tetto import dtm --from-points` on real AHN3 ground points (Delft), judged on the
//! ground points it did not see: every other class-2 point goes into the DTM, the rest
//! are held back. The stored DTM is sampled twice: with tetto's bilinear mosaic of the
//! tiles read back from `tetto.dtm`, and with PostGIS's own `ST_Value` (nearest cell),
//! so the figure does not rest on tetto's sampler alone.

mod common;

use common::{data, output_text, TestDb};
use tetto::geom::{class, Ground, LidarPoint};
use tetto::terrain::DtmMosaic;

const SRID: i32 = 28992;

fn ground_points() -> Vec<LidarPoint> {
    let dir = data("delft-3dfier-ahn3-bgt/ahn3");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("listing the Delft tiles")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "laz"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no LAZ in {}", dir.display());
    let mut out = Vec::new();
    for f in files {
        let mut src = tetto::io::las::open(&f).expect("opening a Delft tile");
        while let Some(chunk) = src.next_chunk(1 << 20).expect("reading a Delft tile") {
            out.extend(chunk.iter().filter(|p| p.class == class::GROUND).copied());
        }
    }
    out
}

fn rmse(d: &[f64]) -> f64 {
    (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
}

#[tokio::test(flavor = "multi_thread")]
async fn a_dtm_from_half_the_delft_ground_points_predicts_the_other_half() {
    if !common::have_data("delft-3dfier-ahn3-bgt") {
        return;
    }
    let ground = ground_points();
    assert!(ground.len() > 100_000, "{} ground points", ground.len());
    let (built, held): (Vec<_>, Vec<_>) = ground.iter().enumerate().partition(|(i, _)| i % 2 == 0);

    let dir = tempfile::tempdir().expect("tempdir");
    let laz = dir.path().join("ground-half.laz");
    let origin = (built[0].1.x, built[0].1.y);
    let mut sink = tetto::synth::LazSink::create(&laz, SRID as u32, origin).expect("laz");
    for (_, p) in &built {
        sink.push(p).expect("writing a point");
    }
    sink.finish().expect("closing the laz");

    let db = TestDb::migrated(SRID).await;
    let laz = laz.to_string_lossy().into_owned();
    let out = db.tetto(&["import", "dtm", "--from-points", &laz, "--cell", "0.5"]);
    assert!(out.status.success(), "{}", output_text(&out));

    let client = db.connect().await;
    let tiles = client
        .query("SELECT rast::bytea FROM tetto.dtm ORDER BY rid", &[])
        .await
        .expect("reading the DTM tiles")
        .iter()
        .map(|r| {
            tetto::io::pgraster::decode(r.get::<_, &[u8]>(0))
                .expect("a stored tile decodes")
                .0
        })
        .collect::<Vec<_>>();
    assert!(!tiles.is_empty(), "no DTM tiles stored");
    let mosaic = DtmMosaic::new(tiles).expect("the stored tiles merge");
    let g = mosaic.grid();
    let (x1, y0) = (
        g.origin_x + g.width as f64 * g.cell_x,
        g.origin_y - g.height as f64 * g.cell_y,
    );
    let held: Vec<&LidarPoint> = held
        .iter()
        .map(|(_, p)| *p)
        .filter(|p| p.x > g.origin_x && p.x < x1 && p.y > y0 && p.y < g.origin_y)
        .collect();
    assert!(
        held.len() * 2 > ground.len() * 9 / 10,
        "the DTM covers the ground points"
    );
    let bilinear: Vec<f64> = held.iter().map(|p| mosaic.height(p.x, p.y) - p.z).collect();
    let bilinear_rmse = rmse(&bilinear);

    // PostGIS's nearest-cell value on every 20th held-back point.
    let sample: Vec<&&LidarPoint> = held.iter().step_by(20).collect();
    let xs: Vec<f64> = sample.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = sample.iter().map(|p| p.y).collect();
    let zs: Vec<f64> = sample.iter().map(|p| p.z).collect();
    let rows = client
        .query(
            "SELECT p.z, ST_Value(d.rast, ST_SetSRID(ST_MakePoint(p.x, p.y), $4)) \
             FROM unnest($1::float8[], $2::float8[], $3::float8[]) AS p(x, y, z) \
             JOIN tetto.dtm d ON ST_Intersects(d.rast, ST_SetSRID(ST_MakePoint(p.x, p.y), $4))",
            &[&xs, &ys, &zs, &SRID],
        )
        .await
        .expect("sampling with ST_Value");
    let nearest: Vec<f64> = rows
        .iter()
        .filter_map(|r| Some(r.get::<_, Option<f64>>(1)? - r.get::<_, f64>(0)))
        .collect();
    assert!(
        nearest.len() * 10 >= sample.len() * 9,
        "ST_Value answered for {} of {}",
        nearest.len(),
        sample.len()
    );
    let nearest_rmse = rmse(&nearest);
    eprintln!(
        "DTM from {} ground points, tested on {} held back: RMSE bilinear {bilinear_rmse:.3} m, \
         PostGIS nearest cell {nearest_rmse:.3} m ({} points)",
        built.len(),
        held.len(),
        nearest.len()
    );
    // Measured 2026-12-17 (README, figures): bilinear 0.032 m, ST_Value 0.037 m; margin
    // 8 mm each. A change that moves a figure moves its limit in the same commit.
    const BILINEAR_LIMIT: f64 = 0.040;
    const NEAREST_LIMIT: f64 = 0.045;
    assert!(
        bilinear_rmse <= BILINEAR_LIMIT,
        "bilinear RMSE {bilinear_rmse:.3} m (limit {BILINEAR_LIMIT})"
    );
    assert!(
        nearest_rmse <= NEAREST_LIMIT,
        "ST_Value RMSE {nearest_rmse:.3} m (limit {NEAREST_LIMIT})"
    );
}
