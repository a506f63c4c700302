//! A cloud of the buildings alone (issue 14 item 7): the generator's town with every
//! ground and tree return removed, as per-building extracts are distributed (City3D's
//! among them). There is no ground class, no DTM and no ground near any footprint.
//!
//! - `import dtm --from-points` refuses it in one line and stores nothing: its
//!   "terrain" would be the roofs.
//! - `work` puts each base at the lowest point of the building's own cloud
//!   (`ground_source = 'lowest point'`), says so once, and every building is a valid
//!   LoD2.2 solid standing on its walls, not on its roof.
//! - Without footprints, `detect footprints` finds the buildings in the same cloud
//!   and does not split them where their heights step (a part split off would stand
//!   on its own roof: with nothing but buildings in the cloud, the lowest point under
//!   an upper storey is that storey); `work` then gives every one the same.
//!
//! The generator draws 0.4 wall returns per metre of outer wall, between 0.2 m above
//! the ground and the eave, so the lowest one is some decimetres above the ground.
//! Published (README, generator only): bases a median 0.55 m above the true ground
//! (the lowest terrain under the footprint's corners), 10 of 60 within 0.3 m, all
//! LoD2.2; the limit is 0.65 m.

mod common;

use common::{output_text, TestDb};
use tetto::geom::class;
use tetto::synth::{self, TownParams};

const SRID: i32 = 28992;
const MEDIAN_ABOVE_GROUND_LIMIT_M: f64 = 0.65;

/// The generator's town (seed 3, 60 buildings) without its ground and tree returns,
/// written to `dir`. Walls are class 6 or 1 in the generator; ground is 2, trees 5.
fn buildings_alone(dir: &std::path::Path) -> (synth::Town, synth::TownFiles) {
    let mut town = synth::generate_town(&TownParams {
        seed: 3,
        buildings: 60,
        ..TownParams::default()
    });
    town.points
        .retain(|p| p.class == class::BUILDING || p.class == class::UNCLASSIFIED);
    let files = synth::write_town(&town, dir).expect("writing the town");
    (town, files)
}

#[tokio::test]
async fn a_cloud_of_the_buildings_alone_gets_bases_at_their_lowest_points() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let (town, files) = buildings_alone(dir.path());
    let (footprints, points) = (
        files.footprints.to_str().expect("utf-8 path"),
        files.points.to_str().expect("utf-8 path"),
    );

    let out = db.tetto(&["import", "footprints", footprints, "--ref-field", "ref"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let out = db.tetto(&["import", "dtm", "--from-points", points]);
    let text = output_text(&out);
    assert!(!out.status.success(), "a DTM was made from roofs: {text}");
    assert!(
        text.contains("points.laz") && text.contains("no DTM") && text.contains("class 2"),
        "{text}"
    );
    let client = db.connect().await;
    let tiles: i64 = client
        .query_one("SELECT count(*) FROM tetto.dtm", &[])
        .await
        .expect("dtm count")
        .get(0);
    assert_eq!(tiles, 0, "the refused import stored DTM tiles");

    let out = db.tetto(&["import", "points", points]);
    assert!(out.status.success(), "{}", output_text(&out));
    let out = db.tetto(&["work", "--until-empty"]);
    let text = output_text(&out);
    assert!(out.status.success(), "{text}");
    assert_eq!(
        text.matches("the base goes to the building's lowest point")
            .count(),
        1,
        "the warning is said once a run: {text}"
    );

    let rows = client
        .query(
            "SELECT ref, lod, valid, ground_source, ground_height FROM tetto.building",
            &[],
        )
        .await
        .expect("buildings");
    assert_eq!(rows.len(), town.buildings.len(), "every footprint modelled");
    let mut above = Vec::new();
    for row in &rows {
        let reference: String = row.get(0);
        let (lod, valid, source): (String, bool, String) = (row.get(1), row.get(2), row.get(3));
        let base: f64 = row.get(4);
        assert_eq!(
            (lod.as_str(), valid, source.as_str()),
            ("2.2", true, "lowest point"),
            "{reference}"
        );
        let b = town
            .buildings
            .iter()
            .find(|b| b.reference == reference)
            .expect("a generated building");
        // The true ground under the base: the terrain at the footprint's corners.
        let ground = b
            .footprint
            .0
            .iter()
            .flat_map(|p| p.exterior().0.iter())
            .map(|c| town.terrain_height(c.x, c.y))
            .fold(f64::INFINITY, f64::min);
        assert!(
            base > ground - 0.1 && base < b.eave_min() - 1.0,
            "{reference}: base {base:.2} m, true ground {ground:.2} m, lowest eave {:.2} m",
            b.eave_min()
        );
        above.push(base - ground);
    }
    above.sort_by(f64::total_cmp);
    let median = above[above.len() / 2];
    let within = above.iter().filter(|d| **d <= 0.3).count();
    eprintln!(
        "bases above the true ground: median {median:.3} m, max {:.3} m, {within}/{} within 0.3 m",
        above[above.len() - 1],
        above.len()
    );
    assert!(
        median <= MEDIAN_ABOVE_GROUND_LIMIT_M,
        "bases a median {median:.3} m above the true ground (limit {MEDIAN_ABOVE_GROUND_LIMIT_M})"
    );
}

/// The same cloud without footprints (issue 14: "with detect, a building-only cloud
/// gives its footprints too"): `detect footprints` finds the buildings in it, and
/// `work` gives each a valid LoD2.2 solid on a `lowest point` base under its eaves.
#[tokio::test]
async fn a_cloud_of_the_buildings_alone_gives_its_footprints_too() {
    let db = TestDb::migrated(SRID).await;
    let dir = tempfile::tempdir().expect("tempdir");
    let (town, files) = buildings_alone(dir.path());
    let points = files.points.to_str().expect("utf-8 path");
    for args in [
        vec!["detect", "footprints", points],
        vec!["import", "points", points],
        vec!["work", "--until-empty"],
    ] {
        let out = db.tetto(&args);
        assert!(out.status.success(), "{args:?}: {}", output_text(&out));
    }
    let client = db.connect().await;
    let rows = client
        .query(
            "SELECT f.ref, b.lod, b.valid, b.ground_source, b.ground_height,
                    st_x(st_pointonsurface(f.geom)), st_y(st_pointonsurface(f.geom)),
                    st_asbinary(f.geom)
             FROM tetto.footprint f LEFT JOIN tetto.building b ON b.footprint_id = f.id",
            &[],
        )
        .await
        .expect("buildings");
    // Terraced houses of one height are one detected building.
    assert!(
        rows.len() >= town.buildings.len() / 2,
        "{} footprints detected for {} buildings",
        rows.len(),
        town.buildings.len()
    );
    for row in &rows {
        let reference: String = row.get(0);
        let (lod, valid, source): (Option<String>, Option<bool>, Option<String>) =
            (row.get(1), row.get(2), row.get(3));
        assert_eq!(
            (lod.as_deref(), valid, source.as_deref()),
            (Some("2.2"), Some(true), Some("lowest point")),
            "{reference}"
        );
        let (base, x, y): (f64, f64, f64) = (row.get(4), row.get(5), row.get(6));
        // The generated building the detected footprint mostly covers.
        let (geom, _) = tetto::geom::wkb::read_multipolygon(row.get(7)).expect("WKB");
        let overlap = |b: &synth::SynthBuilding| {
            geo::Area::unsigned_area(&geo::BooleanOps::intersection(&geom, &b.footprint))
        };
        let b = town
            .buildings
            .iter()
            .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))
            .filter(|b| overlap(b) > 0.0)
            .unwrap_or_else(|| panic!("{reference} at {x:.1} {y:.1}: on no generated building"));
        let ground = town.terrain_height(x, y);
        assert!(
            base > ground - 0.5 && base < b.eave_min() - 1.0,
            "{reference}: base {base:.2} m, ground {ground:.2} m, lowest eave {:.2} m",
            b.eave_min()
        );
    }
}
