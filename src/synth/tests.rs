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
    // Every kind but the (rare) open yard, which the schedule does not force.
    for k in [
        BuildingKind::Detached,
        BuildingKind::LShape,
        BuildingKind::TShape,
        BuildingKind::UShape,
        BuildingKind::Block,
        BuildingKind::Terrace,
        BuildingKind::Courtyard,
    ] {
        assert!(kinds.contains(&k), "{k:?} missing: {kinds:?}");
    }
    let roofs: BTreeSet<RoofType> = t.buildings.iter().map(|b| b.roof_type).collect();
    assert_eq!(roofs.len(), 6, "{roofs:?}");
    let courtyard = t
        .buildings
        .iter()
        .find(|b| b.kind == BuildingKind::Courtyard)
        .unwrap();
    assert_eq!(courtyard.footprint.0.len(), 1);
    assert_eq!(courtyard.footprint.0[0].interiors().len(), 1);
    // union leftovers (collinear or repeated vertices) are cleaned away
    assert_eq!(courtyard.footprint.0[0].exterior().0.len(), 5);
    assert_eq!(courtyard.footprint.0[0].interiors()[0].0.len(), 5);
    for b in t
        .buildings
        .iter()
        .filter(|b| b.kind == BuildingKind::LShape)
    {
        assert_eq!(b.footprint.0[0].exterior().0.len(), 7, "{}", b.reference);
    }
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

#[test]
fn density_on_flat_roofs_is_within_ten_percent_of_the_request() {
    for density in [2.0, 8.0, 20.0] {
        let t = generate_town(&TownParams {
            seed: 5,
            buildings: 60,
            density_pts_m2: density,
            trees: false,
            gaps: false,
            wall_points: false,
            ..TownParams::default()
        });
        let (mut total_pts, mut total_area) = (0.0, 0.0);
        for (b, c) in t.buildings.iter().zip(&t.point_counts) {
            if b.roof_type != RoofType::Flat || !b.details.is_empty() {
                continue;
            }
            let area = b.footprint.unsigned_area();
            let measured = c.roof as f64 / area;
            assert!(
                (measured / density - 1.0).abs() < 0.10,
                "{}: {measured:.2} pts/m2 for {density}",
                b.reference
            );
            total_pts += c.roof as f64;
            total_area += area;
        }
        assert!(total_area > 1000.0);
        let overall = total_pts / total_area;
        assert!(
            (overall / density - 1.0).abs() < 0.02,
            "{overall} for {density}"
        );
    }
}

#[test]
fn roofs_have_single_returns_except_under_trees_and_gaps_are_empty() {
    let t = generate_town(&small(21));
    let mut multi = 0;
    for p in &t.points {
        assert!(p.return_number >= 1 && p.return_number <= p.number_of_returns);
        if p.class == class::HIGH_VEGETATION {
            assert!(p.return_number < p.number_of_returns || p.number_of_returns == 1);
        }
        if p.number_of_returns > 1 {
            multi += 1;
        }
    }
    assert!(multi > 100, "only {multi} points of multi-return pulses");
    let gapped: Vec<&SynthBuilding> = t.buildings.iter().filter(|b| b.gap.is_some()).collect();
    assert!(!gapped.is_empty());
    for b in gapped {
        let g = b.gap.unwrap();
        let inside = t
            .points
            .iter()
            .filter(|p| p.class == class::BUILDING && g.contains(p.x, p.y))
            .count();
        assert_eq!(inside, 0, "{} has points in its gap", b.reference);
    }
}

#[test]
fn laz_round_trips_with_counts_bounds_classes_and_crs() {
    let dir = tempfile::tempdir().unwrap();
    let t = generate_town(&small(4));
    let files = write_town(&t, dir.path()).unwrap();
    assert_eq!(files.point_count, t.points.len() as u64);
    let mut r = las::Reader::from_path(&files.points).unwrap();
    let h = r.header().clone();
    assert_eq!(h.version(), las::Version::new(1, 2));
    assert_eq!(h.point_format().to_u8().unwrap(), 1);
    assert!(h.point_format().is_compressed);
    assert_eq!(h.number_of_points(), t.points.len() as u64);
    let crs = h.get_geotiff_crs().unwrap().unwrap();
    assert_eq!(crs.get_projected_crs_geo_key_value(), Some(28992));
    let back: Vec<las::Point> = r.read_all().unwrap().points().map(|p| p.unwrap()).collect();
    assert_eq!(back.len(), t.points.len());
    for (a, b) in t.points.iter().zip(&back) {
        assert!((a.x - b.x).abs() <= 0.0006 && (a.y - b.y).abs() <= 0.0006);
        assert!((a.z - b.z).abs() <= 0.0006);
        assert_eq!(a.class, u8::from(b.classification));
        assert_eq!(
            (a.return_number, a.number_of_returns),
            (b.return_number, b.number_of_returns)
        );
    }
    let (lo, hi) = (h.bounds().min, h.bounds().max);
    let min_x = t.points.iter().map(|p| p.x).fold(f64::MAX, f64::min);
    let max_z = t.points.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    assert!((lo.x - min_x).abs() < 0.001 && (hi.z - max_z).abs() < 0.001);
    let classes: BTreeSet<u8> = back.iter().map(|p| u8::from(p.classification)).collect();
    assert_eq!(
        classes,
        BTreeSet::from([
            class::UNCLASSIFIED,
            class::GROUND,
            class::HIGH_VEGETATION,
            class::BUILDING
        ])
    );
}

#[test]
fn geojson_parses_back_with_refs_properties_and_crs() {
    let dir = tempfile::tempdir().unwrap();
    let t = generate_town(&small(4));
    let files = write_town(&t, dir.path()).unwrap();
    let text = std::fs::read_to_string(&files.footprints).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    assert_eq!(
        v["crs"]["properties"]["name"],
        "urn:ogc:def:crs:EPSG::28992"
    );
    let features = v["features"].as_array().unwrap();
    assert_eq!(features.len(), t.buildings.len());
    for (f, b) in features.iter().zip(&t.buildings) {
        assert_eq!(f["properties"]["ref"], b.reference.as_str());
        assert_eq!(f["properties"]["roof_type"], b.roof_type.as_str());
        assert_eq!(f["properties"]["kind"], b.kind.as_str());
        assert_eq!(f["geometry"]["type"], "MultiPolygon");
        let ring = &f["geometry"]["coordinates"][0][0];
        let first = &b.footprint.0[0].exterior().0[0];
        assert_eq!(ring[0][0].as_f64(), Some(first.x));
        assert_eq!(ring[0][1].as_f64(), Some(first.y));
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.truth).unwrap()).unwrap();
    let tb = truth["buildings"].as_array().unwrap();
    assert_eq!(tb.len(), t.buildings.len());
    assert_eq!(tb[3]["ref"], t.buildings[3].reference.as_str());
    assert_eq!(
        tb[3]["roof_z_max"].as_f64(),
        Some(t.buildings[3].roof_max())
    );
    assert_eq!(
        tb[3]["points"]["roof"].as_u64(),
        Some(t.point_counts[3].roof)
    );
    assert_eq!(truth["epsg"], 28992);
}

#[test]
fn dtm_tif_reads_back_as_the_terrain_at_cell_centres() {
    let dir = tempfile::tempdir().unwrap();
    let t = generate_town(&small(4));
    let files = write_town(&t, dir.path()).unwrap();
    assert_eq!(files.dtm, vec![dir.path().join("dtm.tif")]);
    let tif = crate::io::geotiff::read(&files.dtm[0]).unwrap();
    assert_eq!(tif.epsg, Some(28992));
    let r = &tif.raster;
    assert_eq!((r.width, r.height), (t.dtm.width, t.dtm.height));
    assert_eq!(
        (r.origin_x, r.origin_y, r.cell_x),
        (t.dtm.origin_x, t.dtm.origin_y, 0.5)
    );
    for (col, row) in [
        (0, 0),
        (r.width / 2, r.height / 3),
        (r.width - 1, r.height - 1),
    ] {
        let x = r.origin_x + (col as f64 + 0.5) * 0.5;
        let y = r.origin_y - (row as f64 + 0.5) * 0.5;
        let v = r.get(col, row).unwrap();
        assert!(
            (v - t.terrain_height(x, y)).abs() < 1e-4,
            "{v} at ({x}, {y})"
        );
    }
    // the DTM covers every point of the town
    for p in t.points.iter().step_by(97) {
        assert!(p.x >= r.origin_x && p.x <= r.origin_x + r.width as f64 * 0.5);
        assert!(p.y <= r.origin_y && p.y >= r.origin_y - r.height as f64 * 0.5);
    }
}

#[test]
fn streaming_writes_the_same_files_as_the_in_memory_town() {
    let p = small(9);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mem = write_town(&generate_town(&p), a.path()).unwrap();
    let streamed = write_town_streaming(&p, b.path()).unwrap();
    assert_eq!(mem.point_count, streamed.point_count);
    for (x, y) in [
        (&mem.points, &streamed.points),
        (&mem.footprints, &streamed.footprints),
        (&mem.truth, &streamed.truth),
        (&mem.dtm[0], &streamed.dtm[0]),
    ] {
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{x:?} differs"
        );
    }
}

/// `cargo test --release --lib synth::tests::city_scale -- --ignored --nocapture`
#[test]
#[ignore = "city-scale timing; run in release"]
fn city_scale_streaming_timing() {
    let dir = tempfile::tempdir().unwrap();
    let p = TownParams {
        buildings: 10_000,
        ..TownParams::default()
    };
    let start = std::time::Instant::now();
    let plan = plan_town(&p.sanitized());
    let planned = start.elapsed();
    let files = write_town_streaming(&p, dir.path()).unwrap();
    let total = start.elapsed();
    let size = std::fs::metadata(&files.points).unwrap().len();
    eprintln!(
        "10k buildings: plan {planned:?}, plan+generate+write {:?}, {} points, {} lots, laz {} MB, extent {:?}",
        total - planned,
        files.point_count,
        plan.lots.len(),
        size / 1_000_000,
        plan.extent
    );
}

#[test]
fn open_yards_are_a_small_share_with_ground_in_the_yard_and_a_full_footprint() {
    let p = TownParams {
        noise_m: 0.0,
        buildings: 300,
        ..small(5)
    }
    .sanitized();
    let plan = plan_town(&p);
    let yards: Vec<usize> = (0..plan.buildings.len())
        .filter(|&i| plan.buildings[i].kind == BuildingKind::OpenYard)
        .collect();
    assert!(!yards.is_empty(), "no open yard in 300 buildings");
    assert!(
        yards.len() * 100 <= 5 * plan.buildings.len(),
        "{} open yards",
        yards.len()
    );
    let (mut yard_ground, mut passages) = (0, 0);
    for &i in &yards {
        let b = &plan.buildings[i];
        let open = b.open.expect("an open yard has an open part");
        // The footprint is one rectangle without a hole, the yard inside it.
        assert_eq!(b.footprint.0.len(), 1);
        assert!(b.footprint.0[0].interiors().is_empty());
        assert_eq!(b.footprint.0[0].exterior().0.len(), 5);
        let [cx, cy] = open.center;
        assert!(b.footprint.contains(&geo::Point::new(cx, cy)));
        assert!(b.is_open(cx, cy) && b.roof_height(cx, cy).is_none());
        let built = b.built_footprint().unsigned_area();
        let yard = open.length_m * open.width_m;
        assert!(
            (built + yard - b.footprint.unsigned_area()).abs() < 1e-3,
            "{}: built {built} + yard {yard} vs footprint",
            b.reference
        );
        passages += usize::from(b.wings.len() == 3);
        let lot = plan
            .lots
            .iter()
            .find(|l| l.buildings.contains(&i))
            .expect("lot");
        for s in sample_lot(&plan, lot) {
            if b.is_open(s.point.x, s.point.y) && s.source == Source::Ground {
                assert_eq!(s.point.class, class::GROUND);
                assert_eq!(s.point.z, plan.terrain.height(s.point.x, s.point.y));
                yard_ground += 1;
            }
            assert!(
                !matches!(s.source, Source::Roof(j) if j == i && b.is_open(s.point.x, s.point.y))
            );
        }
    }
    assert!(
        yard_ground > 100,
        "{yard_ground} ground points in the yards"
    );
    eprintln!("{} open yards ({passages} with a passage)", yards.len());
}

fn real(seed: u64, buildings: usize) -> TownParams {
    TownParams {
        seed,
        buildings,
        stock: Stock::Real,
        ..TownParams::default()
    }
}

/// Share of `buildings` for which `f` holds, percent.
fn share(buildings: &[SynthBuilding], f: impl Fn(&SynthBuilding) -> bool) -> f64 {
    100.0 * buildings.iter().filter(|b| f(b)).count() as f64 / buildings.len() as f64
}

#[test]
fn real_stock_has_the_3d_bag_roof_shares_and_mostly_several_wings() {
    for seed in [1, 2] {
        let plan = plan_town(&real(seed, 300).sanitized());
        let b = &plan.buildings;
        assert_eq!(b.len(), 300);
        let class = |c: RoofClass| share(b, |x| x.roof_class() == c);
        let (slanted, horizontal, multiple) = (
            class(RoofClass::Slanted),
            class(RoofClass::Horizontal),
            class(RoofClass::MultipleHorizontal),
        );
        let multi = share(b, |x| x.wings.len() >= 2);
        let mixed = share(b, |x| x.has_mixed_wings());
        eprintln!(
            "seed {seed}: slanted {slanted:.1}%, horizontal {horizontal:.1}%, multiple {multiple:.1}%, multi-wing {multi:.1}%, mixed {mixed:.1}%"
        );
        // the module doc's shares: 52 / 30 / 18 % and 66 % with several wings
        assert!((slanted - 52.0).abs() <= 3.0, "slanted {slanted:.1}%");
        assert!(
            (horizontal - 30.0).abs() <= 3.0,
            "horizontal {horizontal:.1}%"
        );
        assert!((multiple - 18.0).abs() <= 3.0, "multiple {multiple:.1}%");
        assert!((multi - 66.0).abs() <= 4.0, "multi-wing {multi:.1}%");
        assert!(mixed >= 40.0, "mixed wings {mixed:.1}%");
        let details = |k: DetailKind| share(b, |x| x.details.iter().any(|d| d.kind == k));
        assert!(details(DetailKind::Dormer) >= 5.0);
        assert!(details(DetailKind::Chimney) + details(DetailKind::RoofBox) >= 25.0);
    }
}

#[test]
fn real_stock_draws_the_mixed_combinations_junctions_and_steps_of_issue_20() {
    let plan = plan_town(&real(3, 2000).sanitized());
    let combos: BTreeSet<String> = plan
        .buildings
        .iter()
        .map(|b| b.wing_combination())
        .collect();
    for c in [
        "hip+shed",
        "flat+gable+shed",
        "flat+hip+shed",
        "hip+hip+shed",
        "flat+shed+shed",
        "flat+hip",
        "hip+hip+hip",
        "flat+gable+gable",
        "flat+gable",
        "gable+shed",
        "gable+hip",
        "gable+gable",
        "flat+hip+hip",
        "gable+pyramid",
    ] {
        assert!(combos.contains(c), "no {c} in {combos:?}");
    }
    let kinds: BTreeSet<BuildingKind> = plan.buildings.iter().map(|b| b.kind).collect();
    for k in [
        BuildingKind::LShape,
        BuildingKind::TShape,
        BuildingKind::XShape,
        BuildingKind::Annexed,
        BuildingKind::Block,
        BuildingKind::Terrace,
    ] {
        assert!(kinds.contains(&k), "no {k:?}");
    }
    // steps from a main eave down to a flat or shed annex's top, 0.3 to 6 m
    let steps: Vec<f64> = plan
        .buildings
        .iter()
        .flat_map(|b| {
            let main = b.wings[0];
            b.wings[1..]
                .iter()
                .filter(|w| matches!(w.roof, WingRoof::Flat | WingRoof::Shed))
                .filter(|w| w.ridge_z < main.eave_z)
                .map(move |w| main.eave_z - w.ridge_z)
                .collect::<Vec<_>>()
        })
        .collect();
    let lo = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = steps.iter().copied().fold(0.0, f64::max);
    assert!((0.3 - 1e-9..=0.5).contains(&lo), "smallest step {lo}");
    assert!((5.0..=6.0 + 1e-9).contains(&hi), "largest step {hi}");
    let garage_like = steps.iter().filter(|s| (2.0..=4.0).contains(*s)).count();
    assert!(
        garage_like * 3 >= steps.len(),
        "{garage_like} of {} steps 2-4 m",
        steps.len()
    );
}

/// Points 0.1 m inside `w`'s rectangle on a 1 m grid, with its centre.
fn inside(w: &Wing) -> Vec<(f64, f64)> {
    let r = w.rect;
    let mut out = vec![(r.center[0], r.center[1])];
    let (a, b) = (0.5 * r.length_m - 0.1, 0.5 * r.width_m - 0.1);
    let [ax, ay] = r.axis;
    let mut s = -a;
    while s <= a {
        let mut t = -b;
        while t <= b {
            out.push((r.center[0] + s * ax - t * ay, r.center[1] + s * ay + t * ax));
            t += 1.0;
        }
        s += 1.0;
    }
    out
}

#[test]
fn every_annex_is_its_own_roof_over_its_own_rectangle() {
    let plan = plan_town(&real(4, 300).sanitized());
    let mut annexes = 0;
    for b in &plan.buildings {
        let main = b.wings[0];
        for (i, w) in b.wings.iter().enumerate().skip(1) {
            // a flat or shed part below the main eave: an extension, garage or lean-to
            let annex =
                matches!(w.roof, WingRoof::Flat | WingRoof::Shed) && w.ridge_z < main.eave_z;
            annexes += usize::from(annex);
            for (x, y) in inside(w) {
                let others = b
                    .wings
                    .iter()
                    .enumerate()
                    .any(|(j, o)| j != i && o.rect.contains(x, y));
                // an annex shares no area with another wing
                assert!(
                    !(annex && others),
                    "{}: annex {i} overlaps at ({x}, {y})",
                    b.reference
                );
                if !others {
                    assert_eq!(
                        b.roof_height(x, y),
                        w.height(x, y),
                        "{} wing {i} ({}) at ({x}, {y})",
                        b.reference,
                        w.roof.as_str()
                    );
                }
            }
        }
    }
    assert!(annexes >= 80, "{annexes} annexes");
    // and the sampler agrees: noiseless roof points in an annex are on its roof
    let p = TownParams {
        noise_m: 0.0,
        ..real(4, 40)
    }
    .sanitized();
    let plan = plan_town(&p);
    let mut on_annex = 0;
    for lot in &plan.lots {
        for s in sample_lot(&plan, lot) {
            let Source::Roof(i) = s.source else { continue };
            let b = &plan.buildings[i];
            let (x, y) = (s.point.x, s.point.y);
            let owners: Vec<&Wing> = b.wings.iter().filter(|w| w.rect.contains(x, y)).collect();
            if let [w] = owners.as_slice() {
                assert_eq!(Some(s.point.z), w.height(x, y), "{}", b.reference);
                on_annex += usize::from(!std::ptr::eq(*w, &b.wings[0]));
            }
        }
    }
    assert!(on_annex > 5000, "{on_annex} points on annexes and wings");
}

#[test]
fn real_footprints_are_the_valid_union_of_the_wings_and_do_not_overlap() {
    use geo::{Coord, LineString, Polygon};
    let plan = plan_town(&real(5, 300).sanitized());
    let mut touching = 0;
    for (i, a) in plan.buildings.iter().enumerate() {
        assert!(
            a.footprint.is_valid(),
            "{}: {:?}",
            a.reference,
            a.footprint.validation_errors()
        );
        assert_eq!(a.footprint.0.len(), 1, "{} is in pieces", a.reference);
        let wings: Vec<Polygon<f64>> = a
            .wings
            .iter()
            .map(|w| {
                let ring: Vec<Coord<f64>> = w
                    .rect
                    .corners()
                    .iter()
                    .map(|&[x, y]| Coord { x, y })
                    .collect();
                Polygon::new(LineString::new(ring), vec![])
            })
            .collect();
        let union = geo::unary_union(&wings);
        let diff = union.xor(&a.footprint).unsigned_area();
        assert!(
            diff < 1e-6,
            "{}: footprint differs from the wings by {diff} m2",
            a.reference
        );
        // no vertex closer than 0.2 m to the next: no slivers at the annex corners
        for poly in &a.footprint.0 {
            for e in poly.exterior().0.windows(2) {
                let d = (e[1].x - e[0].x).hypot(e[1].y - e[0].y);
                assert!(d >= 0.2, "{}: edge of {d} m", a.reference);
            }
        }
        for b in &plan.buildings[i + 1..] {
            let (ra, rb) = (
                a.footprint.bounding_rect().unwrap(),
                b.footprint.bounding_rect().unwrap(),
            );
            if !ra.intersects(&rb) {
                continue;
            }
            let overlap = a.footprint.intersection(&b.footprint).unsigned_area();
            assert!(overlap < 1e-6, "{} overlaps {}", a.reference, b.reference);
            if a.footprint.intersects(&b.footprint) {
                assert_eq!(
                    (a.kind, b.kind),
                    (BuildingKind::Terrace, BuildingKind::Terrace)
                );
                touching += 1;
            }
        }
    }
    assert!(touching >= 10, "only {touching} party walls");
}

#[test]
fn real_stock_is_deterministic_and_the_legacy_stock_is_the_default() {
    let a = generate_town(&real(7, 40));
    let b = generate_town(&real(7, 40));
    assert_eq!(a.points, b.points);
    assert_eq!(a.buildings, b.buildings);
    let c = generate_town(&real(8, 40));
    assert_ne!(a.buildings, c.buildings);
    assert_eq!(TownParams::default().stock, Stock::Legacy);
    let legacy = plan_town(&small(7).sanitized());
    assert_ne!(legacy.buildings, a.buildings);
    // streaming writes the same files for the real stock too
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mem = write_town(&a, d1.path()).unwrap();
    let streamed = write_town_streaming(&real(7, 40), d2.path()).unwrap();
    for (x, y) in [
        (&mem.points, &streamed.points),
        (&mem.truth, &streamed.truth),
    ] {
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{x:?}"
        );
    }
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mem.truth).unwrap()).unwrap();
    assert_eq!(truth["stock"], "real");
}
