use std::collections::BTreeSet;

use geo::{Area, BooleanOps, BoundingRect, Contains, Intersects, Validation};

use super::plan::plan_town;
use super::sample::{sample_lot, Source};
use super::*;
use crate::geom::class;

fn small(seed: u64) -> TownParams {
    TownParams {
        seed,
        buildings: 40,
        ..TownParams::default()
    }
}

#[test]
fn same_seed_gives_the_same_town_and_another_seed_another() {
    let a = generate_town(&small(7));
    let b = generate_town(&small(7));
    assert_eq!(a.points, b.points);
    assert_eq!(a.buildings, b.buildings);
    assert_eq!(a.dtm, b.dtm);
    let c = generate_town(&small(8));
    assert_ne!(a.buildings[0].footprint, c.buildings[0].footprint);
}

#[test]
fn town_has_the_requested_buildings_with_every_kind_and_roof_type() {
    let t = generate_town(&small(3));
    assert_eq!(t.buildings.len(), 40);
    let refs: BTreeSet<&str> = t.buildings.iter().map(|b| b.reference.as_str()).collect();
    assert_eq!(refs.len(), 40);
    assert!(refs.contains("synth-000000") && refs.contains("synth-000039"));
    let kinds: BTreeSet<BuildingKind> = t.buildings.iter().map(|b| b.kind).collect();
    assert_eq!(kinds.len(), 7, "{kinds:?}");
    let roofs: BTreeSet<RoofType> = t.buildings.iter().map(|b| b.roof_type).collect();
    assert_eq!(roofs.len(), 6, "{roofs:?}");
    let courtyard = t
        .buildings
        .iter()
        .find(|b| b.kind == BuildingKind::Courtyard)
        .unwrap();
    assert_eq!(courtyard.footprint.0.len(), 1);
    assert_eq!(courtyard.footprint.0[0].interiors().len(), 1);
    for b in &t.buildings {
        assert_eq!(b.footprint.0.len(), 1, "{} is in pieces", b.reference);
    }
}

#[test]
fn footprints_are_valid_and_only_touch_at_party_walls() {
    for seed in [1, 2, 3] {
        let t = generate_town(&TownParams {
            seed,
            buildings: 120,
            ..TownParams::default()
        });
        let mut touching = 0;
        for (i, a) in t.buildings.iter().enumerate() {
            assert!(
                a.footprint.is_valid(),
                "{}: {:?}",
                a.reference,
                a.footprint.validation_errors()
            );
            // the footprint polygon is the union of the wings
            let wing_area: f64 = a.footprint.unsigned_area();
            assert!(wing_area > 20.0, "{} area {wing_area}", a.reference);
            for b in &t.buildings[i + 1..] {
                let (ra, rb) = (
                    a.footprint.bounding_rect().unwrap(),
                    b.footprint.bounding_rect().unwrap(),
                );
                if !ra.intersects(&rb) {
                    continue;
                }
                let overlap = a.footprint.intersection(&b.footprint).unsigned_area();
                assert!(
                    overlap < 1e-6,
                    "{} overlaps {}: {overlap}",
                    a.reference,
                    b.reference
                );
                if a.footprint.intersects(&b.footprint) {
                    assert_eq!(a.kind, BuildingKind::Terrace);
                    assert_eq!(b.kind, BuildingKind::Terrace);
                    touching += 1;
                }
            }
        }
        assert!(touching >= 2, "seed {seed}: only {touching} party walls");
    }
}

#[test]
fn every_sample_lies_on_the_truth_it_came_from() {
    let p = TownParams {
        noise_m: 0.0,
        buildings: 60,
        ..small(11)
    }
    .sanitized();
    let plan = plan_town(&p);
    let (mut roof, mut detail, mut canopy_over_roof) = (0, 0, 0);
    for lot in &plan.lots {
        let samples = sample_lot(&plan, lot);
        for s in &samples {
            let (x, y, z) = (s.point.x, s.point.y, s.point.z);
            assert_eq!(z, s.z_true, "no noise asked for");
            match s.source {
                Source::Roof(i) => {
                    let b = &plan.buildings[i];
                    assert_eq!(b.roof_height(x, y), Some(z));
                    assert_eq!(b.surface_height(x, y), Some(z));
                    assert!(b.footprint.contains(&geo::Point::new(x, y)) || on_boundary(b, x, y));
                    assert!(!b.gap.is_some_and(|g| g.contains(x, y)));
                    assert_eq!(s.point.class, class::BUILDING);
                    assert_eq!(s.point.return_number, s.point.number_of_returns);
                    if s.point.number_of_returns > 1 {
                        canopy_over_roof += 1;
                    }
                    roof += 1;
                }
                Source::Detail(i) => {
                    let b = &plan.buildings[i];
                    let r = b.roof_height(x, y).unwrap();
                    assert_eq!(b.surface_height(x, y), Some(z));
                    assert!(z > r);
                    detail += 1;
                }
                Source::Ground => {
                    assert_eq!(z, plan.terrain.height(x, y));
                    assert!(plan.buildings.iter().all(|b| !b.contains(x, y)));
                    assert_eq!(s.point.class, class::GROUND);
                }
                Source::Wall(i) => {
                    let b = &plan.buildings[i];
                    assert!(!b.contains(x, y));
                    assert!(z < b.roof_max() && z > plan.terrain.height(x, y));
                }
                Source::Canopy => {
                    assert_eq!(s.point.class, class::HIGH_VEGETATION);
                    assert!(
                        s.point.return_number < s.point.number_of_returns
                            || s.point.number_of_returns == 1
                    );
                }
            }
        }
    }
    assert!(roof > 10_000 && detail > 20, "roof {roof}, detail {detail}");
    assert!(canopy_over_roof > 0, "no tree overhangs a roof");
}

fn on_boundary(b: &SynthBuilding, x: f64, y: f64) -> bool {
    use geo::Distance;
    let p = geo::Point::new(x, y);
    b.footprint
        .0
        .iter()
        .flat_map(|poly| std::iter::once(poly.exterior()).chain(poly.interiors()))
        .any(|ring| geo::Euclidean.distance(&p, ring) < 1e-6)
}
