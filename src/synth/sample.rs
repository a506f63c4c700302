//! The LiDAR sampler: one lot at a time, from its own random stream, so lots can be
//! sampled in parallel and streamed in order with identical results.
//!
//! Pulses fall on a stratified grid (one pulse per cell of `1/sqrt(density)` metres,
//! at a random place in the cell) anchored at the town origin, so the density is
//! exact on average and lots tile without seams. Each pulse returns from the
//! surface below it: the building's [`SynthBuilding::surface_height`] (class 6) or
//! the terrain (class 2; also in the open yard of an [`super::BuildingKind::OpenYard`]),
//! plus gaussian noise in z. Pulses under a tree crown get one
//! or two canopy returns (class 5) before the last return from the surface, or only
//! a canopy return. Pulses in a roof gap return nothing. Wall points (class 6 or 1,
//! chosen per building) lie 2 cm outside outer walls, below the roof edge.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geom::{class, LidarPoint};

use super::model::SynthBuilding;
use super::plan::{Lot, TownPlan};

/// Wall points per metre of outer wall.
const WALL_POINTS_PER_M: f64 = 0.4;

/// Where a sample came from, for counting and for tests against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Source {
    Ground,
    /// On the roof of building `i` (index into the plan's buildings).
    Roof(usize),
    /// On a chimney or dormer of building `i`.
    Detail(usize),
    /// On an outer wall of building `i`.
    Wall(usize),
    Canopy,
}

/// One return with its noiseless height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sample {
    pub point: LidarPoint,
    /// Height before noise (equal to `point.z` for canopy and wall returns).
    pub z_true: f64,
    pub source: Source,
}

/// All returns of one lot, in a fixed order: grid pulses row by row, then walls.
pub(crate) fn sample_lot(plan: &TownPlan, lot: &Lot) -> Vec<Sample> {
    let p = &plan.params;
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    rng.set_stream(lot.index as u64 + 1);
    let cell = 1.0 / p.density_pts_m2.sqrt();
    let (ox, oy) = p.origin;
    let [x0, y0, x1, y1] = lot.region;
    let (i0, i1) = (
        ((x0 - ox) / cell).ceil() as i64,
        ((x1 - ox) / cell).ceil() as i64,
    );
    let (j0, j1) = (
        ((y0 - oy) / cell).ceil() as i64,
        ((y1 - oy) / cell).ceil() as i64,
    );
    let buildings = &plan.buildings[lot.buildings.clone()];
    let boxes: Vec<[f64; 4]> = buildings.iter().map(|b| b.bbox()).collect();
    let area = (x1 - x0) * (y1 - y0);
    let mut out = Vec::with_capacity((area * p.density_pts_m2 * 1.1) as usize + 16);

    for j in j0..j1 {
        for i in i0..i1 {
            let x = ox + (i as f64 + rng.random::<f64>()) * cell;
            let y = oy + (j as f64 + rng.random::<f64>()) * cell;
            let hit = boxes.iter().zip(buildings).position(|(bb, b)| {
                x >= bb[0] && x <= bb[2] && y >= bb[1] && y <= bb[3] && b.contains(x, y)
            });
            let surface = match hit {
                Some(k) => {
                    let b = &buildings[k];
                    let id = lot.buildings.start + k;
                    if b.gap.is_some_and(|g| g.contains(x, y)) {
                        None
                    } else {
                        let roof = b.roof_height(x, y);
                        let top = b.surface_height(x, y);
                        match (roof, top) {
                            (Some(r), Some(t)) if t > r => Some((t, Source::Detail(id))),
                            (Some(r), _) => Some((r, Source::Roof(id))),
                            _ => None,
                        }
                    }
                }
                None => Some((plan.terrain.height(x, y), Source::Ground)),
            };
            pulse(&mut rng, p.noise_m, lot, x, y, surface, &mut out);
        }
    }
    if p.wall_points {
        for (k, b) in buildings.iter().enumerate() {
            walls(
                &mut rng,
                plan,
                buildings,
                b,
                lot.buildings.start + k,
                &mut out,
            );
        }
    }
    out
}

/// The returns of one pulse at `(x, y)` over `surface` (none in a gap).
fn pulse(
    rng: &mut ChaCha8Rng,
    noise_m: f64,
    lot: &Lot,
    x: f64,
    y: f64,
    surface: Option<(f64, Source)>,
    out: &mut Vec<Sample>,
) {
    let floor = surface.map_or(f64::NEG_INFINITY, |s| s.0);
    let crown = lot
        .trees
        .iter()
        .filter_map(|t| t.canopy_top(x, y).map(|top| (top, t.crown_depth_m)))
        .filter(|(top, _)| *top > floor + 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let mut emit = |z_true: f64, source: Source, cls: u8, rn: u8, nr: u8, rng: &mut ChaCha8Rng| {
        out.push(Sample {
            point: LidarPoint {
                x,
                y,
                z: z_true + noise_m * gauss(rng),
                class: cls,
                return_number: rn,
                number_of_returns: nr,
            },
            z_true,
            source,
        });
    };
    let surface_class = |s: Source| match s {
        Source::Ground => class::GROUND,
        _ => class::BUILDING,
    };
    match crown {
        None => {
            if let Some((z, s)) = surface {
                emit(z, s, surface_class(s), 1, 1, rng);
            }
        }
        Some((top, depth)) => {
            let r: f64 = rng.random();
            let through = surface.is_some() && r >= 0.3;
            let canopy_returns = if r >= 0.75 { 2 } else { 1 };
            let n = canopy_returns + u8::from(through);
            let z1 = top - uniform(rng, 0.0, 0.4);
            emit(z1, Source::Canopy, class::HIGH_VEGETATION, 1, n, rng);
            if canopy_returns == 2 {
                let lo = (floor + 0.5).max(top - depth);
                let z2 = uniform(rng, lo, z1 - 0.2);
                emit(z2, Source::Canopy, class::HIGH_VEGETATION, 2, n, rng);
            }
            if let (true, Some((z, s))) = (through, surface) {
                emit(z, s, surface_class(s), n, n, rng);
            }
        }
    }
}

/// Points on the outer walls of `b` (party walls, shared with another building of
/// the lot, get none), between 0.2 m above the ground and 0.2 m below the roof edge.
fn walls(
    rng: &mut ChaCha8Rng,
    plan: &TownPlan,
    lot_buildings: &[SynthBuilding],
    b: &SynthBuilding,
    id: usize,
    out: &mut Vec<Sample>,
) {
    let cls = if rng.random_bool(0.5) {
        class::BUILDING
    } else {
        class::UNCLASSIFIED
    };
    // The walls of the built part: an open yard has walls inside the footprint.
    let built = b.built_footprint();
    for poly in &built.0 {
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            for e in ring.0.windows(2) {
                let (a, c) = (e[0], e[1]);
                let len = (c.x - a.x).hypot(c.y - a.y);
                if len <= 0.0 {
                    continue;
                }
                let count = (len * WALL_POINTS_PER_M + rng.random::<f64>()) as usize;
                let mut n = [(c.y - a.y) / len, -(c.x - a.x) / len];
                let mid = [0.5 * (a.x + c.x), 0.5 * (a.y + c.y)];
                if b.contains(mid[0] + 0.05 * n[0], mid[1] + 0.05 * n[1]) {
                    n = [-n[0], -n[1]];
                }
                for _ in 0..count {
                    let f: f64 = rng.random();
                    let q = [a.x + (c.x - a.x) * f, a.y + (c.y - a.y) * f];
                    let (ox, oy) = (q[0] + 0.05 * n[0], q[1] + 0.05 * n[1]);
                    if lot_buildings.iter().any(|o| o.contains(ox, oy)) {
                        continue;
                    }
                    let Some(top) = b.roof_height(q[0] - 0.05 * n[0], q[1] - 0.05 * n[1]) else {
                        continue;
                    };
                    let (px, py) = (q[0] + 0.02 * n[0], q[1] + 0.02 * n[1]);
                    let ground = plan.terrain.height(px, py);
                    if top - ground < 1.0 {
                        continue;
                    }
                    let z = uniform(rng, ground + 0.2, top - 0.2);
                    out.push(Sample {
                        point: LidarPoint {
                            x: px,
                            y: py,
                            z,
                            class: cls,
                            return_number: 1,
                            number_of_returns: 1,
                        },
                        z_true: z,
                        source: Source::Wall(id),
                    });
                }
            }
        }
    }
}

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// A standard normal deviate (Box-Muller; one of the pair is enough here).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
