//! An open yard inside a footprint, through import, `tetto work` and the tables QGIS
//! reads: the building records the area it leaves open, and its ground surfaces (in
//! plan) cover the footprint minus the yard.

mod common;

use common::{output_text, TestDb};

#[tokio::test]
async fn an_open_yard_is_left_out_of_the_stored_solid_and_recorded() {
    let db = TestDb::migrated(28992).await;
    // Seed 1's 150-building town has two open-yard blocks: synth-000111 (yard of
    // 140.6 m2) and synth-000127 (36.5 m2).
    let _town = common::import_town(&db, 1, 150);
    let out = db.tetto(&["work", "--until-empty"]);
    assert!(out.status.success(), "{}", output_text(&out));

    let c = db.connect().await;
    let rows = c
        .query(
            "SELECT b.ref, b.lod, b.valid, b.open_area, ST_Area(f.geom),
                    (SELECT sum(ST_Area(s.geom)) FROM tetto.surface s
                     WHERE s.footprint_id = b.footprint_id AND s.kind = 'GroundSurface')
             FROM tetto.building b JOIN tetto.footprint f ON f.id = b.footprint_id
             ORDER BY b.ref",
            &[],
        )
        .await
        .unwrap();
    assert_eq!(rows.len(), 150, "every building stored");
    for r in &rows {
        let (reference, lod, valid): (String, String, bool) = (r.get(0), r.get(1), r.get(2));
        let open: Option<f64> = r.get(3);
        let (footprint, ground): (f64, f64) = (r.get(4), r.get(5));
        assert!(valid, "{reference}: invalid");
        let open = open.unwrap_or_else(|| panic!("{reference}: open_area not stored"));
        let yard = match reference.as_str() {
            "synth-000111" => 140.6,
            "synth-000127" => 36.5,
            _ => 0.0,
        };
        if yard > 0.0 {
            assert_eq!(lod, "2.2", "{reference}");
            assert!(
                (open - yard).abs() <= 0.05 * yard,
                "{reference}: open {open:.1} m2, yard {yard} m2"
            );
        } else {
            assert!(open < 1.0, "{reference}: {open:.1} m2 left open");
        }
        // The base covers what the solid stands on: the footprint without the yard.
        assert!(
            (ground - (footprint - open)).abs() <= 0.01 * footprint,
            "{reference}: ground {ground:.1} m2, footprint {footprint:.1} - open {open:.1}"
        );
    }
}
