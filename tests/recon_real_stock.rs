//! Issue 20's acceptance on the real building stock (`Stock::Real`: wings that differ
//! in roof type and height, annexes, sheds against taller walls, L/T/X junctions,
//! dormers, chimneys and roof boxes in the 3D BAG's shares): 300 buildings, seed 1,
//! reconstructed against their exact truth at 8 pts/m2 with 4 cm noise and at 2 and
//! 4 pts/m2 with 6 cm noise. Pure: no database. The limits are the figures the README
//! publishes (`recon_synth_eval 300 1 [pts/m2 noise]`) with a stated margin; they are
//! measured on tetto's own generator, which is not the world.

use tetto::geom::validate::validate;
use tetto::recon::{reconstruct, BuildingInput, Lod, Params};
use tetto::synth::score::{by_combination, score_roof, summarize, Summary, TownPoints};
use tetto::synth::{generate_town, Stock, TownParams};
use tetto::terrain::DtmMosaic;

/// What one town scores.
struct Scored {
    /// Roof-height RMSE over every building.
    all: Summary,
    /// The same over the mixed-wing buildings.
    mixed: Summary,
    /// The wing combination with the highest median against the LoD2.2 roof (with
    /// dormers), and that median.
    worst_combination: (String, f64),
}

/// The scores of the town at `density` and `noise`, after asserting that every
/// building is a valid LoD2.2.
fn run(density: f64, noise: f64) -> Scored {
    let town = generate_town(&TownParams {
        buildings: 300,
        seed: 1,
        density_pts_m2: density,
        noise_m: noise,
        stock: Stock::Real,
        ..TownParams::default()
    });
    let ground = DtmMosaic::new(vec![town.dtm.clone()]).expect("the town's DTM");
    let points = TownPoints::new(&town);
    let params = Params::default();
    let (mut all, mut mixed, mut lod22) = (Vec::new(), Vec::new(), Vec::new());
    for b in &town.buildings {
        let crop = points.crop(b, 0.5);
        let input = BuildingInput {
            footprint: &b.footprint,
            points: &crop,
            ground: &ground,
        };
        let r = reconstruct(&input, &params)
            .unwrap_or_else(|e| panic!("{}: no model: {e}", b.reference));
        let s = r.best_solid();
        assert_eq!(
            r.best,
            Lod::Lod22,
            "{}: fell back: {:?}",
            b.reference,
            r.lod_reason
        );
        assert!(validate(s).is_empty(), "{}: invalid solid", b.reference);
        let score = score_roof(b, s, &|x, y| town.terrain_height(x, y));
        let rmse = score.rmse;
        lod22.push((b, score.lod22_rmse));
        all.push(rmse);
        if b.has_mixed_wings() {
            mixed.push(rmse);
        }
    }
    let (all, mixed) = (summarize(&all), summarize(&mixed));
    let worst_combination = by_combination(lod22)
        .into_iter()
        .map(|(wings, s)| (wings, s.median))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or_default();
    eprintln!(
        "{density} pts/m2, {noise} m: median {:.4} mean {:.4} under 0.30 m {:.1}%; mixed wings ({}) {:.1}%; worst combination {} {:.4}",
        all.median,
        all.mean,
        100.0 * all.under,
        mixed.count,
        100.0 * mixed.under,
        worst_combination.0,
        worst_combination.1
    );
    Scored {
        all,
        mixed,
        worst_combination,
    }
}

#[test]
fn at_8_pts_per_m2_mixed_wing_buildings_keep_their_own_roofs() {
    // Published: median 3.0 mm, mean 28.6 mm, 99.0 % under 0.30 m; mixed wings (163)
    // 98.8 %; the worst wing combination's median against the LoD2.2 roof 4.5 cm
    // (pyramid, 2 buildings). Session 14: near-flat planes levelled only where that
    // fits their points (shallow sheds keep their fall) and a step line within 5 mm
    // of a sample counts as under it (session 13: 3.3 mm, 31.2 mm, flat+gable+shed
    // 6.0 cm and gable+shed+shed 5.8 cm; session 11: 3.3 mm, 31.2 mm; session 10:
    // 6.4 mm, 34.8 mm; session 9: 6.2 mm, 32.6 mm; session 7: 6.4 mm, 36.0 mm).
    let Scored {
        all,
        mixed,
        worst_combination,
    } = run(8.0, 0.04);
    // Measured 2026-12-18 (the figures above); margins 1.0 mm, 3.4 mm, 1.0 points (3
    // of 300 buildings), 1.9 points (3 of 163) and 0.5 cm; the combination limit is
    // the goal. The mean's limit moved from 41 to 39, 37.5, 39.5, 36 and
    // 32 mm with the figure. A change that moves a figure moves its limit in the same
    // commit, saying why.
    assert!(
        all.median <= 0.0040,
        "median {:.4} m (published 0.0030)",
        all.median
    );
    assert!(
        all.mean <= 0.0320,
        "mean {:.4} m (published 0.0286)",
        all.mean
    );
    assert!(
        all.under >= 0.980,
        "{:.1}% under 0.30 m (published 99.0)",
        100.0 * all.under
    );
    assert!(mixed.count >= 150, "{} mixed-wing buildings", mixed.count);
    assert!(
        mixed.under >= 0.969,
        "mixed {:.1}% (published 98.8)",
        100.0 * mixed.under
    );
    assert!(
        worst_combination.1 <= 0.050,
        "{}: median {:.4} m against the LoD2.2 roof (published: pyramid 0.045)",
        worst_combination.0,
        worst_combination.1
    );
}

#[test]
fn at_4_and_2_pts_per_m2_every_building_is_valid_and_most_hold() {
    // Published: 4 pts/m2 98.3 % (mixed 97.5 %), 2 pts/m2 97.3 % (mixed 96.3 %), measured
    // 2026-12-18 (session 14, the same shares as session 10's); margins 1.3 points at
    // 2 pts/m2 (4 of 300) and 1.8 points (3 of 163).
    for density in [4.0, 2.0] {
        let Scored { all, mixed, .. } = run(density, 0.06);
        assert!(
            all.under >= 0.960,
            "{density} pts/m2: {:.1}% under 0.30 m",
            100.0 * all.under
        );
        assert!(
            mixed.under >= 0.945,
            "{density} pts/m2: mixed {:.1}%",
            100.0 * mixed.under
        );
    }
}
