//! Reconstruction is deterministic: the same footprint, points and ground give the
//! same bytes whatever the thread count and the order the buildings are processed in.
//!
//! A synthetic town (no database) is reconstructed sequentially, on a one-thread and
//! on a four-thread rayon pool, and in a shuffled order on a three-thread pool; each
//! result is serialized in full (every solid's coordinates as f64 bits, the LoD, the
//! reason and every attribute except the elapsed times) and the byte strings must be
//! equal building by building.

mod common;

use common::recon_bytes::serialize;
use geo::{BoundingRect, Contains, Distance, Euclidean, Point};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tetto::geom::LidarPoint;
use tetto::recon::{reconstruct, BuildingInput, Params};
use tetto::synth::{generate_town, BuildingKind, Town, TownParams};
use tetto::terrain::DtmMosaic;

/// The points within 0.5 m of each footprint, as a worker gets them.
fn crops(town: &Town) -> Vec<Vec<LidarPoint>> {
    town.buildings
        .iter()
        .map(|b| {
            let Some(r) = b.footprint.bounding_rect() else {
                return Vec::new();
            };
            town.points
                .iter()
                .filter(|p| {
                    p.x >= r.min().x - 0.5
                        && p.x <= r.max().x + 0.5
                        && p.y >= r.min().y - 0.5
                        && p.y <= r.max().y + 0.5
                })
                .filter(|p| {
                    let q = Point::new(p.x, p.y);
                    b.footprint.contains(&q) || Euclidean.distance(&q, &b.footprint) <= 0.5
                })
                .copied()
                .collect()
        })
        .collect()
}

#[test]
fn same_input_same_bytes_whatever_the_threads_and_order() {
    let town = generate_town(&TownParams {
        buildings: 150,
        seed: 11,
        ..TownParams::default()
    });
    // The first 40 buildings and the open yards (cells without roof).
    let picked: Vec<usize> = (0..town.buildings.len())
        .filter(|&i| i < 40 || town.buildings[i].kind == BuildingKind::OpenYard)
        .collect();
    assert!(picked.len() > 40, "no open yard in the town");
    let ground = DtmMosaic::new(vec![town.dtm.clone()]).expect("town DTM");
    let crops = crops(&town);
    let params = Params::default();
    let run = |k: usize| -> Vec<u8> {
        let i = picked[k];
        let input = BuildingInput {
            footprint: &town.buildings[i].footprint,
            points: &crops[i],
            ground: &ground,
        };
        serialize(&reconstruct(&input, &params))
    };
    let n = picked.len();
    let sequential: Vec<Vec<u8>> = (0..n).map(run).collect();
    assert!(
        sequential.iter().all(|b| b.len() > 1000),
        "every building gives a solid"
    );
    let pooled = |threads: usize, order: &[usize]| -> Vec<Vec<u8>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("rayon pool");
        let mut got: Vec<(usize, Vec<u8>)> =
            pool.install(|| order.par_iter().map(|&i| (i, run(i))).collect());
        got.sort_by_key(|(i, _)| *i);
        got.into_iter().map(|(_, b)| b).collect()
    };
    let in_order: Vec<usize> = (0..n).collect();
    let mut shuffled = in_order.clone();
    shuffled.shuffle(&mut ChaCha8Rng::seed_from_u64(5));
    assert_ne!(shuffled, in_order);
    // The comparison can fail: the same building with its points raised by 1 mm
    // serializes differently.
    let raised: Vec<LidarPoint> = crops[0]
        .iter()
        .map(|p| LidarPoint {
            z: p.z + 1e-3,
            ..*p
        })
        .collect();
    let input = BuildingInput {
        footprint: &town.buildings[0].footprint,
        points: &raised,
        ground: &ground,
    };
    assert_ne!(serialize(&reconstruct(&input, &params)), sequential[0]);
    for (name, got) in [
        ("1 thread", pooled(1, &in_order)),
        ("4 threads", pooled(4, &in_order)),
        ("3 threads, shuffled", pooled(3, &shuffled)),
        // Twice on the same thread: no state carried between calls.
        ("sequential again", (0..n).map(run).collect()),
    ] {
        for i in 0..n {
            assert!(
                got[i] == sequential[i],
                "{name}: building {} differs ({} vs {} bytes)",
                town.buildings[picked[i]].reference,
                got[i].len(),
                sequential[i].len()
            );
        }
    }
}
