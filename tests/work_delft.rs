//! The Delft data (`delft-3dfier-ahn3-bgt`: 160 BGT footprints, AHN3 points) through
//! `tetto import` and `tetto work`: every footprint gets a valid LoD2.2 solid, and the
//! point-to-model RMSE of the stored solids beats roofer's on the same data (median
//! 0.195 m, p90 0.358 m).

mod common;

use geo::{Contains, Coord};
use nalgebra::Point3;

use common::{data, output_text, TestDb};
use tetto::db::export::solid_from_wkb;
use tetto::geom::wkb::read_multipolygon;
use tetto::recon::attributes::{distances, rms};
use tetto::recon::{DensityParams, Params};

const DELFT: &str = "delft-3dfier-ahn3-bgt";

#[tokio::test]
async fn every_delft_footprint_gets_a_valid_lod22_solid_closer_to_its_points_than_roofer() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    let footprints = data(&format!("{DELFT}/footprints_bgt_pand.gpkg"));
    let laz = [
        data(&format!("{DELFT}/ahn3/ahn3_cropped_1.laz")),
        data(&format!("{DELFT}/ahn3/ahn3_cropped_2.laz")),
    ];
    let path = |p: &std::path::Path| p.to_str().expect("utf-8 path").to_string();
    let fp = path(&footprints);
    let (laz1, laz2) = (path(&laz[0]), path(&laz[1]));
    for args in [
        vec![
            "import",
            "footprints",
            fp.as_str(),
            "--ref-field",
            "identificatiebagpnd",
        ],
        vec![
            "import",
            "points",
            "--srid",
            "28992",
            laz1.as_str(),
            laz2.as_str(),
        ],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{}", output_text(&out));
    }

    // The metric, measured here on what was stored: the 3D distance from every
    // class-6 point inside the footprint to the nearest face of the solid, walls
    // included (b3_rmse_lod22's definition), with the points read by the las crate.
    let mut class6: Vec<Point3<f64>> = Vec::new();
    for f in &laz {
        let mut reader = las::Reader::from_path(f).expect("opening the LAZ");
        let pd = reader.read_all().expect("reading the LAZ");
        for (((x, y), z), class) in pd.x().zip(pd.y()).zip(pd.z()).zip(pd.classification()) {
            if class == 6 {
                class6.push(Point3::new(x, y, z));
            }
        }
    }
    let client = db.connect().await;
    let rows = client
        .query(
            "SELECT b.ref, b.lod, b.valid, b.lod_reason, ST_AsBinary(b.geom), ST_AsBinary(f.geom),
                    b.density_params
             FROM tetto.building b JOIN tetto.footprint f ON f.id = b.footprint_id
             ORDER BY b.ref",
            &[],
        )
        .await
        .unwrap();
    assert_eq!(rows.len(), 160, "a building for every footprint");
    let mut rmse = Vec::new();
    for r in &rows {
        let (reference, lod, valid): (String, String, bool) = (r.get(0), r.get(1), r.get(2));
        let reason: Option<String> = r.get(3);
        assert!(valid, "{reference}: invalid solid");
        assert_eq!(lod, "2.2", "{reference}: {reason:?}");
        // The thresholds the worker scaled with this building's density are stored
        // and are the ones the stage configs give for it.
        let stored: serde_json::Value = r.get(6);
        let density = stored["density"].as_f64().expect("density_params.density");
        let want = serde_json::to_value(DensityParams::new(&Params::default(), density))
            .expect("serializable");
        assert_eq!(stored, want, "{reference}: density_params");
        let solid = solid_from_wkb(r.get(4)).expect("the stored solid");
        let (footprint, _) = read_multipolygon(r.get(5)).expect("the stored footprint");
        let inside: Vec<Point3<f64>> = class6
            .iter()
            .filter(|p| footprint.contains(&Coord { x: p.x, y: p.y }))
            .copied()
            .collect();
        if !inside.is_empty() {
            rmse.push(rms(&distances(&solid, &inside)));
        }
    }
    rmse.sort_by(f64::total_cmp);
    let q = |f: f64| rmse[((rmse.len() - 1) as f64 * f).round() as usize];
    let (median, p90) = (q(0.5), q(0.9));
    eprintln!(
        "Delft via import and work: {} buildings, rmse median {median:.4} m, p90 {p90:.4} m",
        rmse.len()
    );
    // Measured 2026-12-17 (README, figures): median 0.146 m, p90 0.276 m (roofer: 0.195
    // and 0.358), since step edges count only the links crossing them (session 10; they
    // were 0.160 and 0.290, and 0.183 and 0.307 before the smaller planes and cheaper
    // boundaries); margins 14 and 24 mm. A change that moves a figure moves its limit in
    // the same commit, saying why.
    const MEDIAN_LIMIT: f64 = 0.16;
    const P90_LIMIT: f64 = 0.30;
    assert!(
        median < MEDIAN_LIMIT,
        "rmse median {median:.3} m (limit {MEDIAN_LIMIT}, roofer 0.195)"
    );
    assert!(
        p90 < P90_LIMIT,
        "rmse p90 {p90:.3} m (limit {P90_LIMIT}, roofer 0.358)"
    );
}
