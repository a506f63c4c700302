//! Issue 4's acceptance on the test generator: a 150-building town of every kind
//! (8 pts/m2, 4 cm noise) reconstructed against its exact truth, and the same town at
//! 2 pts/m2 and 6 cm noise. Pure: no database. `examples/recon_synth_eval.rs` prints
//! the same figures in full.

use tetto::geom::validate::validate;
use tetto::recon::{reconstruct, BuildingInput, Lod, Params};
use tetto::synth::score::{footprint_iou, score_roof, RoofScore, TownPoints, WRONG_ROOF_M};
use tetto::synth::{generate_town, BuildingKind, Town, TownParams};
use tetto::terrain::DtmMosaic;

/// One building's outcome.
struct Scored {
    reference: String,
    kind: BuildingKind,
    single_wing: bool,
    type_right: bool,
    lod: Lod,
    valid: bool,
    roof: RoofScore,
    iou: f64,
}

fn town(density: f64, noise: f64) -> Town {
    generate_town(&TownParams {
        buildings: 150,
        seed: 1,
        density_pts_m2: density,
        noise_m: noise,
        ..TownParams::default()
    })
}

fn reconstruct_town(town: &Town) -> Vec<Scored> {
    let ground = DtmMosaic::new(vec![town.dtm.clone()]).expect("the town's DTM");
    let points = TownPoints::new(town);
    let params = Params::default();
    town.buildings
        .iter()
        .map(|b| {
            let crop = points.crop(b, 0.5);
            let input = BuildingInput {
                footprint: &b.footprint,
                points: &crop,
                ground: &ground,
            };
            let r = reconstruct(&input, &params)
                .unwrap_or_else(|e| panic!("{}: no model: {e}", b.reference));
            let s = r.best_solid();
            Scored {
                reference: b.reference.clone(),
                kind: b.kind,
                single_wing: b.wings.len() == 1,
                type_right: r.attributes.roof_type.as_str() == b.roof_type.as_str(),
                lod: r.best,
                valid: validate(s).is_empty(),
                roof: score_roof(b, s, &|x, y| town.terrain_height(x, y)),
                iou: footprint_iou(s, &b.built_footprint()),
            }
        })
        .collect()
}

// Limits: the figures measured on 2026-12-17 and 2026-12-18 (README, figures; the same as
// `recon_synth_eval 150 1 [2 0.06] --stock legacy`) plus the stated margin. A change
// that moves a figure moves its limit in the same commit, saying why.

// The parameters of 2026-12-17 (plane_min_area_m2 1.0, plane_min_points 6,
// smoothness 0.03, residual_cap_m 1.0) lowered the Delft median from 0.181 to 0.160 m
// and cost this stock two terrace houses and a pyramid (a thin wedge at the apex on
// the opposite hip's plane); the limits moved with them.

/// 8 pts/m2: median roof-height RMSE measured 5.0 mm (5.1 before a step line within
/// 5 mm of a sample counted as under it, `synth::score::ON_EDGE_M`, and near-flat
/// planes were levelled only where that fits their points, `planes::levelling_fits`;
/// 5.5 before planes merged only when each one's points fit the joint plane,
/// `planes::MERGE_RESIDUAL_GROWTH`, and 5.4, and 4.9); margin 1.0 mm.
const MEDIAN_8: f64 = 0.0060;
/// 8 pts/m2: mean roof-height RMSE measured 41.4 mm (42.2 before the two changes of
/// 2026-12-18 above, 44.2 before the merging
/// above, and 39.6 before step edges counted only the links crossing them,
/// `lines::MIN_CROSS_SIN`: more dormers are modelled, which this truth leaves out;
/// against the LoD2.2 roof with dormers the mean is 16.7 mm and every building is
/// under 0.30 m); margin 5.6 mm.
const MEAN_8: f64 = 0.0470;
/// 8 pts/m2: share under 0.30 m measured 96.7 % (145 of 150, was 146; those over are
/// terrace houses whose dormers the model has and the truth roof has not: 100 %
/// against the LoD2.2 roof with dormers); margin 1.4 points (2 buildings).
const UNDER_8: f64 = 0.953;
/// 8 pts/m2: footprint IoU median measured 1.0000; margin 0.001.
const IOU_8: f64 = 0.999;
/// 8 pts/m2: roof type right for 110 of 110 single-wing buildings (was 108);
/// margin 0.9 points (one building).
const TYPE_RIGHT_8: f64 = 0.990;
/// 2 pts/m2, 6 cm noise: median measured 10.8 mm (was 11.1, and 10.9); margin 1.9 mm.
const MEDIAN_2: f64 = 0.0127;
/// 2 pts/m2, 6 cm noise: share under 0.30 m measured 96.0 % (144 of 150, was 141);
/// margin 1.4 points (2 buildings).
const UNDER_2: f64 = 0.946;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn at_8_pts_per_m2_the_town_meets_the_roof_accuracy_goals() {
    let scored = reconstruct_town(&town(8.0, 0.04));
    assert!(scored.len() >= 150);
    for s in &scored {
        assert!(s.valid, "{}: invalid solid", s.reference);
        assert_eq!(s.lod, Lod::Lod22, "{}: fell back", s.reference);
    }
    let rmse: Vec<f64> = scored.iter().map(|s| s.roof.rmse).collect();
    let mean = rmse.iter().sum::<f64>() / rmse.len() as f64;
    let under = rmse.iter().filter(|&&r| r < 0.30).count() as f64 / rmse.len() as f64;
    let med = median(rmse.clone());
    eprintln!(
        "roof rmse median {med:.4} m, mean {mean:.4} m, {:.1}% under 0.30 m",
        100.0 * under
    );
    assert!(
        med <= MEDIAN_8,
        "median roof rmse {med:.4} m (limit {MEDIAN_8})"
    );
    assert!(
        mean <= MEAN_8,
        "mean roof rmse {mean:.4} m (limit {MEAN_8})"
    );
    assert!(
        under >= UNDER_8,
        "{:.1}% under 0.30 m (limit {UNDER_8})",
        100.0 * under
    );

    let iou = median(scored.iter().map(|s| s.iou).collect());
    let single: Vec<&Scored> = scored.iter().filter(|s| s.single_wing).collect();
    let right = single.iter().filter(|s| s.type_right).count();
    eprintln!(
        "footprint IoU median {iou:.4}; roof type right for {right} of {} single-wing buildings",
        single.len()
    );
    assert!(
        iou >= IOU_8,
        "footprint IoU median {iou:.4} (limit {IOU_8})"
    );
    assert!(single.len() >= 50, "{} single-wing buildings", single.len());
    let right = right as f64 / single.len() as f64;
    assert!(
        right >= TYPE_RIGHT_8,
        "roof type right for {:.1}% (limit {TYPE_RIGHT_8})",
        100.0 * right
    );
}

/// A unit that took its neighbour's roof is off its own truth by the height
/// difference over the part it took; dormers (not in the truth) are a few m2 at most.
#[test]
fn terrace_units_never_take_a_neighbours_roof() {
    let scored = reconstruct_town(&town(8.0, 0.04));
    let units: Vec<&Scored> = scored
        .iter()
        .filter(|s| s.kind == BuildingKind::Terrace)
        .collect();
    assert!(units.len() >= 30, "{} terrace units", units.len());
    let worst = units
        .iter()
        .max_by(|a, b| a.roof.wrong_share.total_cmp(&b.roof.wrong_share))
        .expect("terrace units");
    eprintln!(
        "{} terrace units; most roof off by > {WRONG_ROOF_M} m: {} {:.1}%",
        units.len(),
        worst.reference,
        100.0 * worst.roof.wrong_share
    );
    for u in &units {
        assert!(
            u.roof.wrong_share <= 0.10,
            "{}: {:.1}% of its roof is more than {WRONG_ROOF_M} m off its own truth",
            u.reference,
            100.0 * u.roof.wrong_share
        );
    }
}

#[test]
fn at_2_pts_per_m2_and_6_cm_noise_every_building_is_still_a_valid_lod22() {
    let scored = reconstruct_town(&town(2.0, 0.06));
    for s in &scored {
        assert!(s.valid, "{}: invalid solid", s.reference);
        assert_eq!(s.lod, Lod::Lod22, "{}: fell back", s.reference);
    }
    let rmse: Vec<f64> = scored.iter().map(|s| s.roof.rmse).collect();
    let under = rmse.iter().filter(|&&r| r < 0.30).count() as f64 / rmse.len() as f64;
    let med = median(rmse);
    eprintln!(
        "2 pts/m2: roof rmse median {med:.4} m, {:.1}% under 0.30 m",
        100.0 * under
    );
    assert!(
        med <= MEDIAN_2,
        "median roof rmse {med:.4} m (limit {MEDIAN_2})"
    );
    assert!(
        under >= UNDER_2,
        "{:.1}% under 0.30 m (limit {UNDER_2})",
        100.0 * under
    );
}
