//! Reconstruction is deterministic: the same footprint, points and ground give the
//! same bytes whatever the thread count and the order the buildings are processed in.
//!
//! A synthetic town (no database) is reconstructed sequentially, on a one-thread and
//! on a four-thread rayon pool, and in a shuffled order on a three-thread pool; each
//! result is serialized in full (every solid's coordinates as f64 bits, the LoD, the
//! reason and every attribute except the elapsed times) and the byte strings must be
//! equal building by building.

use geo::{BoundingRect, Contains, Distance, Euclidean, Point};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use tetto::geom::{LidarPoint, Solid};
use tetto::recon::{reconstruct, BuildingInput, Params, Reconstruction};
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

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_bits().to_le_bytes());
}

fn put_usize(out: &mut Vec<u8>, v: usize) {
    out.extend_from_slice(&(v as u64).to_le_bytes());
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    put_usize(out, s.len());
    out.extend_from_slice(s.as_bytes());
}

fn put_solid(out: &mut Vec<u8>, s: &Solid) {
    put_usize(out, s.faces.len());
    for f in &s.faces {
        put_str(out, f.kind.as_str());
        for ring in std::iter::once(&f.exterior).chain(f.interiors.iter()) {
            put_usize(out, ring.len());
            for p in ring {
                put_f64(out, p.x);
                put_f64(out, p.y);
                put_f64(out, p.z);
            }
        }
        put_usize(out, f.interiors.len());
    }
}

/// Every output byte that must not depend on scheduling: the elapsed times are left
/// out, everything else is in.
fn serialize(res: &Result<Reconstruction, tetto::recon::ReconError>) -> Vec<u8> {
    let mut out = Vec::new();
    let rec = match res {
        Err(e) => {
            put_str(&mut out, &format!("error {e}"));
            return out;
        }
        Ok(r) => r,
    };
    put_str(&mut out, rec.best.as_str());
    put_str(&mut out, rec.lod_reason.as_deref().unwrap_or("-"));
    put_solid(&mut out, &rec.lod12);
    for s in [&rec.lod13, &rec.lod22] {
        match s {
            Some(s) => put_solid(&mut out, s),
            None => put_str(&mut out, "none"),
        }
    }
    let a = &rec.attributes;
    put_str(&mut out, a.roof_type.as_str());
    put_str(&mut out, a.solver);
    for v in [
        a.roof_planes,
        a.point_count,
        a.planes_detected,
        a.roof_lines,
        a.cells,
    ] {
        put_usize(&mut out, v);
    }
    for v in [
        a.ground_height_min,
        a.ground_height_mean,
        a.h_min,
        a.h_50p,
        a.h_70p,
        a.h_max,
        a.volume,
        a.roof_area,
        a.rmse,
        a.density,
        a.inlier_fraction,
        a.open_area,
    ] {
        put_f64(&mut out, v);
    }
    put_str(&mut out, a.open_roofed_reason.as_deref().unwrap_or("-"));
    out.push(u8::from(a.valid));
    put_usize(&mut out, a.error_codes.len());
    for c in &a.error_codes {
        out.extend_from_slice(&c.to_le_bytes());
    }
    put_usize(&mut out, a.faces.len());
    for f in &a.faces {
        put_str(&mut out, f.kind.as_str());
        put_f64(&mut out, f.area);
        put_f64(&mut out, f.slope_deg);
        put_f64(&mut out, f.azimuth_deg.unwrap_or(f64::NAN));
    }
    out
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
