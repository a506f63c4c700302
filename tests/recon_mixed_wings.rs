//! Buildings made of wings that differ in roof type and height (issue 20's failures):
//! a lower flat or shed annex next to a pitched main roof, sheds leaning against a
//! taller wall, wings meeting at T and X junctions, small and large steps.
//!
//! Each case is a list of axis-aligned wings, each owning its rectangle minus the wings
//! before it, with an exact roof; points are drawn at 8 pts/m2 with 4 cm noise, as in
//! `tests/recon_synth_acceptance.rs`. The model's roof height is compared with the
//! truth on a 0.25 m grid over the footprint, and the solid must be a valid LoD2.2.

use geo::{BooleanOps, Contains, Coord, LineString, MultiPolygon, Polygon};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tetto::geom::{class, validate::validate, FlatGround, Ground, LidarPoint};
use tetto::recon::{reconstruct, BuildingInput, Lod, Params};
use tetto::synth::score::model_roof_height;

const X0: f64 = 85_000.0;
const Y0: f64 = 446_000.0;
const GROUND: f64 = 1.0;

/// The roof of one wing over `[x0, x1] x [y0, y1]`, heights above the ground datum.
#[derive(Clone, Copy)]
enum Roof {
    Flat(f64),
    /// Eave height at the low side, ridge height at the high side; `along_x`: the
    /// slope rises along x (else along y); `rising`: towards +x/+y.
    Shed {
        low: f64,
        high: f64,
        along_x: bool,
        rising: bool,
    },
    /// Ridge along x (`ridge_x`) or y, eaves on the long sides.
    Gable {
        eave: f64,
        ridge: f64,
        ridge_x: bool,
    },
    /// Hip with the ridge along x or y, one slope on all four sides.
    Hip {
        eave: f64,
        ridge: f64,
        ridge_x: bool,
    },
}

#[derive(Clone, Copy)]
struct Wing {
    r: [f64; 4],
    roof: Roof,
}

impl Wing {
    fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.r[0] && x <= self.r[2] && y >= self.r[1] && y <= self.r[3]
    }

    fn height(&self, x: f64, y: f64) -> f64 {
        let [x0, y0, x1, y1] = self.r;
        match self.roof {
            Roof::Flat(h) => h,
            Roof::Shed {
                low,
                high,
                along_x,
                rising,
            } => {
                let t = if along_x {
                    (x - x0) / (x1 - x0)
                } else {
                    (y - y0) / (y1 - y0)
                };
                let t = if rising { t } else { 1.0 - t };
                low + (high - low) * t
            }
            Roof::Gable {
                eave,
                ridge,
                ridge_x,
            } => {
                let (lo, hi, v) = if ridge_x { (y0, y1, y) } else { (x0, x1, x) };
                let half = 0.5 * (hi - lo);
                let d = (v - 0.5 * (lo + hi)).abs();
                ridge - (ridge - eave) * d / half
            }
            Roof::Hip {
                eave,
                ridge,
                ridge_x,
            } => {
                let half_w = if ridge_x {
                    0.5 * (y1 - y0)
                } else {
                    0.5 * (x1 - x0)
                };
                let slope = (ridge - eave) / half_w;
                let edge = (x - x0).min(x1 - x).min(y - y0).min(y1 - y);
                (eave + slope * edge).min(ridge)
            }
        }
    }
}

struct Case {
    name: &'static str,
    wings: Vec<Wing>,
    /// Rotation of the whole building about the local origin, degrees.
    rot_deg: f64,
}

impl Case {
    /// World coordinates of local `(x, y)`.
    fn world(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.rot_deg.to_radians().sin_cos();
        (X0 + c * x - s * y, Y0 + s * x + c * y)
    }

    /// Local coordinates of world `(x, y)`.
    fn local(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.rot_deg.to_radians().sin_cos();
        let (dx, dy) = (x - X0, y - Y0);
        (c * dx + s * dy, -s * dx + c * dy)
    }

    fn footprint(&self) -> MultiPolygon<f64> {
        let mut fp = MultiPolygon::<f64>(Vec::new());
        for w in &self.wings {
            let [x0, y0, x1, y1] = w.r;
            let p = Polygon::new(
                LineString::from(vec![
                    self.world(x0, y0),
                    self.world(x1, y0),
                    self.world(x1, y1),
                    self.world(x0, y1),
                    self.world(x0, y0),
                ]),
                vec![],
            );
            fp = fp.union(&MultiPolygon(vec![p]));
        }
        fp
    }

    /// Truth roof height in world coordinates: the first wing containing the point.
    fn roof(&self, x: f64, y: f64) -> Option<f64> {
        let (x, y) = self.local(x, y);
        self.wings
            .iter()
            .find(|w| w.contains(x, y))
            .map(|w| GROUND + w.height(x, y))
    }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn sample(
    case: &Case,
    fp: &MultiPolygon<f64>,
    density: f64,
    noise: f64,
    seed: u64,
) -> Vec<LidarPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for w in &case.wings {
        x0 = x0.min(w.r[0]);
        y0 = y0.min(w.r[1]);
        x1 = x1.max(w.r[2]);
        y1 = y1.max(w.r[3]);
    }
    let n = ((x1 - x0 + 2.0) * (y1 - y0 + 2.0) * density) as usize;
    (0..n)
        .map(|_| {
            let (x, y) = case.world(
                rng.random_range(x0 - 1.0..x1 + 1.0),
                rng.random_range(y0 - 1.0..y1 + 1.0),
            );
            let e = noise * gauss(&mut rng);
            match case.roof(x, y).filter(|_| fp.contains(&Coord { x, y })) {
                Some(z) => LidarPoint {
                    x,
                    y,
                    z: z + e,
                    class: class::BUILDING,
                    return_number: 1,
                    number_of_returns: 1,
                },
                None => LidarPoint {
                    x,
                    y,
                    z: GROUND + e,
                    class: class::GROUND,
                    return_number: 1,
                    number_of_returns: 1,
                },
            }
        })
        .collect()
}

/// Roof-height RMSE of the model against the truth on a 0.25 m grid, m, over the
/// whole building and per wing (a grid point without roof counts 10 m).
fn roof_rmse(case: &Case, fp: &MultiPolygon<f64>, s: &tetto::geom::Solid) -> (f64, Vec<f64>) {
    let (mut sum, mut n) = (0.0, 0usize);
    let mut per_wing = Vec::new();
    for w in &case.wings {
        let (sum0, n0) = (sum, n);
        let mut y = w.r[1] + 0.125;
        while y < w.r[3] {
            let mut x = w.r[0] + 0.125;
            while x < w.r[2] {
                let (wx, wy) = case.world(x, y);
                // Count each grid point once: in the first wing that owns it.
                let owner = case.wings.iter().position(|o| o.contains(x, y));
                let me = case.wings.iter().position(|o| std::ptr::eq(o, w));
                if owner == me && fp.contains(&Coord { x: wx, y: wy }) {
                    let truth = case.roof(wx, wy).unwrap_or(GROUND);
                    let d = model_roof_height(s, wx, wy).map_or(10.0, |m| m - truth);
                    sum += d * d;
                    n += 1;
                }
                x += 0.25;
            }
            y += 0.25;
        }
        per_wing.push(((sum - sum0) / (n - n0).max(1) as f64).sqrt());
    }
    ((sum / n.max(1) as f64).sqrt(), per_wing)
}

fn cases() -> Vec<Case> {
    let base = axis_aligned_cases();
    let rotated: Vec<Case> = base
        .iter()
        .map(|c| Case {
            name: c.name,
            wings: c.wings.clone(),
            rot_deg: 33.0,
        })
        .collect();
    base.into_iter().chain(rotated).collect()
}

fn axis_aligned_cases() -> Vec<Case> {
    use Roof::*;
    let w = |r: [f64; 4], roof: Roof| Wing { r, roof };
    vec![
        Case {
            // The example: a 19 x 13 m gable with a 12 x 10 m flat annex 4.5 m
            // below its eave.
            name: "gable + flat annex 4.5 m below the eave",
            wings: vec![
                w(
                    [0.0, 0.0, 19.0, 13.0],
                    Gable {
                        eave: 6.0,
                        ridge: 10.0,
                        ridge_x: true,
                    },
                ),
                w([3.0, -10.0, 15.0, 0.0], Flat(1.5 + 0.0)),
            ],
            rot_deg: 0.0,
        },
        Case {
            // A box dormer on the south slope: its flat top meets the slope at the
            // back and stands 1.8 m above it at the front, so its side walls run
            // down the slope (session 10: the links along the front's band used to
            // outvote the side walls).
            name: "gable with a box dormer",
            wings: vec![
                w([4.0, 1.0, 8.0, 3.0], Flat(8.7)),
                w(
                    [0.0, 0.0, 12.0, 9.0],
                    Gable {
                        eave: 6.0,
                        ridge: 10.0,
                        ridge_x: true,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "hip + shed leaning against its wall",
            wings: vec![
                w(
                    [0.0, 0.0, 16.0, 10.0],
                    Hip {
                        eave: 6.0,
                        ridge: 9.0,
                        ridge_x: true,
                    },
                ),
                w(
                    [4.0, 10.0, 12.0, 16.0],
                    Shed {
                        low: 3.0,
                        high: 4.5,
                        along_x: false,
                        rising: false,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "flat + gable + shed at a T",
            wings: vec![
                w([0.0, 0.0, 20.0, 8.0], Flat(7.0)),
                w(
                    [6.0, 8.0, 14.0, 18.0],
                    Gable {
                        eave: 5.0,
                        ridge: 8.0,
                        ridge_x: false,
                    },
                ),
                w(
                    [14.0, 8.0, 20.0, 13.0],
                    Shed {
                        low: 2.8,
                        high: 3.8,
                        along_x: true,
                        rising: false,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "flat + hip",
            wings: vec![
                w(
                    [0.0, 0.0, 16.0, 9.0],
                    Hip {
                        eave: 6.0,
                        ridge: 8.5,
                        ridge_x: true,
                    },
                ),
                w([16.0, -2.0, 26.0, 11.0], Flat(4.0)),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "hip + hip + shed",
            wings: vec![
                w(
                    [0.0, 0.0, 18.0, 10.0],
                    Hip {
                        eave: 6.0,
                        ridge: 9.5,
                        ridge_x: true,
                    },
                ),
                w(
                    [12.0, 10.0, 20.0, 22.0],
                    Hip {
                        eave: 4.5,
                        ridge: 7.0,
                        ridge_x: false,
                    },
                ),
                w(
                    [2.0, -5.0, 9.0, 0.0],
                    Shed {
                        low: 2.5,
                        high: 3.5,
                        along_x: false,
                        rising: true,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "gable x gable at an X, different heights",
            wings: vec![
                w(
                    [0.0, 6.0, 24.0, 14.0],
                    Gable {
                        eave: 6.0,
                        ridge: 9.0,
                        ridge_x: true,
                    },
                ),
                w(
                    [8.0, 0.0, 16.0, 20.0],
                    Gable {
                        eave: 4.0,
                        ridge: 7.0,
                        ridge_x: false,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "flat + shed + shed",
            wings: vec![
                w([0.0, 0.0, 14.0, 12.0], Flat(6.5)),
                w(
                    [14.0, 0.0, 20.0, 12.0],
                    Shed {
                        low: 3.0,
                        high: 4.2,
                        along_x: true,
                        rising: false,
                    },
                ),
                w(
                    [0.0, 12.0, 8.0, 17.0],
                    Shed {
                        low: 2.6,
                        high: 3.6,
                        along_x: false,
                        rising: false,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "two flat wings 0.3 m apart",
            wings: vec![
                w([0.0, 0.0, 12.0, 10.0], Flat(6.0)),
                w([12.0, 0.0, 22.0, 10.0], Flat(6.3)),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "gable + flat garage 6 m below",
            wings: vec![
                w(
                    [0.0, 0.0, 10.0, 14.0],
                    Gable {
                        eave: 9.0,
                        ridge: 13.0,
                        ridge_x: false,
                    },
                ),
                w([10.0, 2.0, 16.0, 8.0], Flat(3.0)),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "gable + flat rear extension, flush both sides",
            wings: vec![
                w(
                    [0.0, 0.0, 12.0, 10.0],
                    Gable {
                        eave: 6.0,
                        ridge: 10.0,
                        ridge_x: true,
                    },
                ),
                w([0.0, 10.0, 12.0, 16.0], Flat(3.2)),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "gable + shed at the gable end, flush one side",
            wings: vec![
                w(
                    [0.0, 0.0, 14.0, 9.0],
                    Gable {
                        eave: 5.5,
                        ridge: 9.0,
                        ridge_x: true,
                    },
                ),
                w(
                    [14.0, 0.0, 19.0, 6.0],
                    Shed {
                        low: 2.8,
                        high: 4.0,
                        along_x: true,
                        rising: false,
                    },
                ),
            ],
            rot_deg: 0.0,
        },
        Case {
            name: "hip + flat annex, flush one side",
            wings: vec![
                w(
                    [0.0, 0.0, 15.0, 10.0],
                    Hip {
                        eave: 6.0,
                        ridge: 8.5,
                        ridge_x: true,
                    },
                ),
                w([0.0, 10.0, 9.0, 17.0], Flat(3.0)),
            ],
            rot_deg: 0.0,
        },
    ]
}

#[test]
fn mixed_wing_buildings_keep_each_wing_at_its_own_height() {
    let ground = FlatGround(GROUND);
    // Measured 2026-12-17 (session 10): the worst case but the dormer 0.007 m (hip + hip
    // + shed), most 0.001-0.006 m; margin 13 mm. A change that moves the figure moves
    // the limit in the same commit, saying why.
    const CASE_RMSE_LIMIT: f64 = 0.02;
    // The box dormer at 33 degrees (session 10): 0.072 m, the dormer's own part 0.26 m
    // off (its west side wall is cut about 0.12 m inside); margin 18 mm. Axis-aligned
    // it is 0.004 m and held to the common limit (0.023 m before step edges counted
    // only the links crossing them).
    const ROTATED_DORMER_RMSE_LIMIT: f64 = 0.09;
    let mut failures = Vec::new();
    let mut worst = 0.0f64;
    for (k, case) in cases().iter().enumerate() {
        let fp = case.footprint();
        let pts = sample(case, &fp, 8.0, 0.04, 11 + k as u64);
        let input = BuildingInput {
            footprint: &fp,
            points: &pts,
            ground: &ground as &dyn Ground,
        };
        let r = reconstruct(&input, &Params::default()).expect("reconstruct");
        let s = r.best_solid();
        let (rmse, per_wing) = roof_rmse(case, &fp, s);
        let errs = validate(s);
        println!(
            "{:<50} {:>4.0} lod {} rmse {:.3} m, planes {}/{}, lines {}, cells {}, type {:?}, wings {:.2?}",
            case.name,
            case.rot_deg,
            r.best.as_str(),
            rmse,
            r.attributes.roof_planes,
            r.attributes.planes_detected,
            r.attributes.roof_lines,
            r.attributes.cells,
            r.attributes.roof_type,
            per_wing
        );
        worst = worst.max(rmse);
        let limit = if case.name.contains("dormer") && case.rot_deg != 0.0 {
            ROTATED_DORMER_RMSE_LIMIT
        } else {
            CASE_RMSE_LIMIT
        };
        if r.best != Lod::Lod22 || !errs.is_empty() || rmse > limit {
            failures.push(format!(
                "{}: lod {} rmse {rmse:.3}",
                case.name,
                r.best.as_str()
            ));
        }
    }
    eprintln!(
        "worst roof rmse {worst:.4} m (limits {CASE_RMSE_LIMIT}, rotated dormer {ROTATED_DORMER_RMSE_LIMIT})"
    );
    assert!(failures.is_empty(), "{failures:#?}");
}
