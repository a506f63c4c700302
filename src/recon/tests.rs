//! End-to-end tests of `reconstruct` on synthetic buildings with exact truth.

use geo::{Contains, Coord, LineString, MultiPolygon, Polygon};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::geom::{class, FlatGround, Ground};

/// Terrain `z = a + b x + c y` with a 1 m DTM grid.
struct Sloped {
    a: f64,
    b: f64,
    c: f64,
    /// Twist: bilinear within each cell, so the base is not planar.
    d: f64,
}

impl Ground for Sloped {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (x, y) = (x - X0, y - Y0);
        self.a + self.b * x + self.c * y + self.d * x * y
    }
    fn crossings(&self, a: [f64; 2], b: [f64; 2]) -> Vec<f64> {
        let mut ts = Vec::new();
        for k in 0..2 {
            let (lo, hi) = (a[k].min(b[k]), a[k].max(b[k]));
            let d = b[k] - a[k];
            if d.abs() < 1e-12 {
                continue;
            }
            let mut g = lo.floor() + 1.0;
            while g < hi {
                ts.push((g - a[k]) / d);
                g += 1.0;
            }
        }
        ts.retain(|t| *t > 0.0 && *t < 1.0);
        ts.sort_by(f64::total_cmp);
        ts.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
        ts
    }
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
    vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
}

fn poly(ext: Vec<(f64, f64)>, holes: Vec<Vec<(f64, f64)>>) -> MultiPolygon<f64> {
    MultiPolygon(vec![Polygon::new(
        LineString::from(ext),
        holes.into_iter().map(LineString::from).collect(),
    )])
}

/// A synthetic building: footprint, roof truth (height above the ground datum) and
/// the ground.
struct Case {
    fp: MultiPolygon<f64>,
    roof: Box<dyn Fn(f64, f64) -> f64>,
    ground: Box<dyn Ground>,
    roof_type: RoofType,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-12);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Roof points at `density` per m2 with `noise` m of Gaussian noise, plus ground points
/// in a 0.5 m buffer.
fn sample(case: &Case, density: f64, noise: f64, seed: u64) -> Vec<LidarPoint> {
    use geo::BoundingRect;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = case.fp.bounding_rect().expect("bbox");
    let (x0, y0, x1, y1) = (
        r.min().x - 0.5,
        r.min().y - 0.5,
        r.max().x + 0.5,
        r.max().y + 0.5,
    );
    let n = ((x1 - x0) * (y1 - y0) * density) as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let x = rng.random_range(x0..x1);
        let y = rng.random_range(y0..y1);
        let e = noise * gauss(&mut rng);
        if case.fp.contains(&Coord { x, y }) {
            out.push(LidarPoint {
                x,
                y,
                z: (case.roof)(x, y) + e,
                class: class::BUILDING,
                return_number: 1,
                number_of_returns: 1,
            });
        } else {
            out.push(LidarPoint {
                x,
                y,
                z: case.ground.height(x, y) + e,
                class: class::GROUND,
                return_number: 1,
                number_of_returns: 1,
            });
        }
    }
    out
}

/// Height of the model's roof at (x, y): the highest roof face above it.
fn model_height(s: &Solid, x: f64, y: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Roof) {
        let ring2 =
            |r: &Vec<Point3<f64>>| -> Vec<[f64; 2]> { r.iter().map(|p| [p.x, p.y]).collect() };
        let mut inside = crate::geom::predicates::point_in_ring([x, y], &ring2(&f.exterior));
        for h in &f.interiors {
            if crate::geom::predicates::point_in_ring([x, y], &ring2(h)) {
                inside = !inside;
            }
        }
        if !inside {
            continue;
        }
        let n = crate::geom::validate::area_vector(f);
        if n.z.abs() < 1e-9 {
            continue;
        }
        let p = f.exterior[0];
        let z = p.z - (n.x * (x - p.x) + n.y * (y - p.y)) / n.z;
        best = Some(best.map_or(z, |b: f64| b.max(z)));
    }
    best
}

/// RMSE of the model's roof height against the truth on a 0.25 m grid inside the
/// footprint.
fn roof_rmse(case: &Case, s: &Solid) -> f64 {
    use geo::BoundingRect;
    let r = case.fp.bounding_rect().expect("bbox");
    let (mut sum, mut n) = (0.0, 0usize);
    let mut y = r.min().y + 0.125;
    while y < r.max().y {
        let mut x = r.min().x + 0.125;
        while x < r.max().x {
            if case.fp.contains(&Coord { x, y }) {
                let m = model_height(s, x, y).unwrap_or(f64::NAN);
                let d = m - (case.roof)(x, y);
                sum += if d.is_finite() { d * d } else { 100.0 };
                n += 1;
            }
            x += 0.25;
        }
        y += 0.25;
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Exact volume between the truth roof and the ground, by midpoint integration.
fn truth_volume(case: &Case) -> f64 {
    use geo::BoundingRect;
    let r = case.fp.bounding_rect().expect("bbox");
    let h = 0.05;
    let mut v = 0.0;
    let mut y = r.min().y + h / 2.0;
    while y < r.max().y {
        let mut x = r.min().x + h / 2.0;
        while x < r.max().x {
            if case.fp.contains(&Coord { x, y }) {
                v += ((case.roof)(x, y) - case.ground.height(x, y)) * h * h;
            }
            x += h;
        }
        y += h;
    }
    v
}

fn run(case: &Case, seed: u64) -> Reconstruction {
    let pts = sample(case, 8.0, 0.04, seed);
    let input = BuildingInput {
        footprint: &case.fp,
        points: &pts,
        ground: case.ground.as_ref(),
    };
    match reconstruct(&input, &Params::default()) {
        Ok(r) => r,
        Err(e) => panic!("reconstruct failed: {e}"),
    }
}

fn check(case: &Case, name: &str, max_rmse: f64) -> Reconstruction {
    let r = run(case, 7);
    let s = r.best_solid();
    let errs = validate(s);
    assert!(
        errs.is_empty(),
        "{name}: invalid: {:?}",
        errs.iter().map(|e| e.to_string()).collect::<Vec<_>>()
    );
    assert_eq!(r.best, Lod::Lod22, "{name}: reason {:?}", r.lod_reason);
    let rmse = roof_rmse(case, s);
    eprintln!(
        "{name}: roof rmse {rmse:.4} m, volume {:.2}, faces {}",
        r.attributes.volume,
        s.faces.len()
    );
    assert!(rmse < max_rmse, "{name}: roof rmse {rmse:.4}");
    assert_eq!(r.attributes.roof_type, case.roof_type, "{name}: roof type");
    let tv = truth_volume(case);
    let rel = (r.attributes.volume - tv).abs() / tv;
    assert!(
        rel < 0.02,
        "{name}: volume {:.2} vs truth {tv:.2}",
        r.attributes.volume
    );
    // Base on the terrain.
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Ground) {
        for p in f.exterior.iter().chain(f.interiors.iter().flatten()) {
            let g = case.ground.height(p.x, p.y);
            assert!(
                (p.z - g).abs() < 1e-3,
                "{name}: base vertex {p:?} off the ground {g}"
            );
        }
    }
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Wall) {
        let a = crate::geom::validate::area_vector(f);
        assert!(
            a.z.abs() < 1e-6 * a.norm().max(1.0),
            "{name}: wall not vertical"
        );
    }
    // Determinism.
    let r2 = run(case, 7);
    assert_eq!(r2.best_solid(), s, "{name}: second run differs");
    assert_eq!(r2.attributes.rmse, r.attributes.rmse);
    r
}

const X0: f64 = 85000.0;
const Y0: f64 = 447000.0;

fn flat_box() -> Case {
    Case {
        fp: poly(rect(X0, Y0, X0 + 12.0, Y0 + 8.0), vec![]),
        roof: Box::new(|_, _| 9.0),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Flat,
    }
}

#[test]
fn flat_box_is_one_valid_box() {
    let r = check(&flat_box(), "flat", 0.02);
    assert_eq!(r.best_solid().faces.len(), 6);
}

#[test]
fn shed_roof() {
    let case = Case {
        fp: poly(rect(X0, Y0, X0 + 10.0, Y0 + 7.0), vec![]),
        roof: Box::new(|_, y| 5.0 + 0.3 * (y - Y0)),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Shed,
    };
    check(&case, "shed", 0.03);
}

fn gable() -> Case {
    Case {
        fp: poly(rect(X0, Y0, X0 + 14.0, Y0 + 9.0), vec![]),
        roof: Box::new(|_, y| 10.0 - 0.8 * (y - Y0 - 4.5).abs()),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Gable,
    }
}

#[test]
fn gable_roof() {
    check(&gable(), "gable", 0.05);
}

#[test]
fn hip_roof() {
    let case = Case {
        fp: poly(rect(X0, Y0, X0 + 16.0, Y0 + 10.0), vec![]),
        roof: Box::new(|x, y| {
            let dx = (x - X0).min(X0 + 16.0 - x);
            let dy = (y - Y0).min(Y0 + 10.0 - y);
            4.0 + 0.7 * dx.min(dy)
        }),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Hip,
    };
    check(&case, "hip", 0.05);
}

#[test]
fn pyramid_roof() {
    let case = Case {
        fp: poly(rect(X0, Y0, X0 + 12.0, Y0 + 12.0), vec![]),
        roof: Box::new(|x, y| {
            let dx = (x - X0).min(X0 + 12.0 - x);
            let dy = (y - Y0).min(Y0 + 12.0 - y);
            4.0 + 0.8 * dx.min(dy)
        }),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Pyramid,
    };
    check(&case, "pyramid", 0.05);
}

#[test]
fn l_shape_with_cross_gable() {
    // Wing A: x 0..16, y 0..8, ridge along x at y = 4. Wing B: x 8..16, y 8..18, ridge
    // along y at x = 12. Same eave height and slope, so the ridges meet.
    let fp = poly(
        vec![
            (X0, Y0),
            (X0 + 16.0, Y0),
            (X0 + 16.0, Y0 + 18.0),
            (X0 + 8.0, Y0 + 18.0),
            (X0 + 8.0, Y0 + 8.0),
            (X0, Y0 + 8.0),
            (X0, Y0),
        ],
        vec![],
    );
    let case = Case {
        fp,
        roof: Box::new(|x, y| {
            let a = 8.0 - 0.75 * (y - Y0 - 4.0).abs();
            let b = 8.0 - 0.75 * (x - X0 - 12.0).abs();
            let in_a = y - Y0 <= 8.0;
            let in_b = x - X0 >= 8.0;
            match (in_a, in_b) {
                (true, true) => a.max(b),
                (true, false) => a,
                _ => b,
            }
        }),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Complex,
    };
    check(&case, "l-shape", 0.08);
}

#[test]
fn two_level_flat_block() {
    let case = Case {
        fp: poly(rect(X0, Y0, X0 + 20.0, Y0 + 10.0), vec![]),
        roof: Box::new(|x, _| if x - X0 < 8.0 { 12.0 } else { 7.0 }),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Flat,
    };
    check(&case, "two-level", 0.15);
}

#[test]
fn courtyard_footprint_keeps_its_hole() {
    let case = Case {
        fp: poly(
            rect(X0, Y0, X0 + 20.0, Y0 + 20.0),
            vec![rect(X0 + 6.0, Y0 + 6.0, X0 + 14.0, Y0 + 14.0)],
        ),
        roof: Box::new(|_, _| 10.0),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Flat,
    };
    let r = check(&case, "courtyard", 0.02);
    let base_holes: usize = r
        .best_solid()
        .faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Ground)
        .map(|f| f.interiors.len())
        .sum();
    assert_eq!(base_holes, 1);
}

#[test]
fn sloped_terrain_gives_one_tilted_base_on_the_ground() {
    let mut case = gable();
    case.ground = Box::new(Sloped {
        a: 1.0,
        b: 0.03,
        c: -0.02,
        d: 0.0,
    });
    let r = check(&case, "gable on slope", 0.05);
    let bases: Vec<&Face> = r
        .best_solid()
        .faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Ground)
        .collect();
    assert_eq!(bases.len(), 1, "a planar terrain gives one base face");
    // The 1 m grid crossings (and the points under the ridge ends) lie on a straight
    // line on a planar terrain, so the extruder drops them: the corners remain.
    assert_eq!(bases[0].exterior.len(), 4);
}

#[test]
fn twisted_terrain_gives_a_triangulated_base_on_the_ground() {
    let mut case = gable();
    case.ground = Box::new(Sloped {
        a: 1.0,
        b: 0.03,
        c: -0.02,
        d: 0.004,
    });
    let r = check(&case, "gable on twisted terrain", 0.05);
    let bases = r
        .best_solid()
        .faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Ground)
        .count();
    assert!(bases > 1, "base should be triangulated");
}

#[test]
fn no_points_is_an_error_naming_the_stage() {
    let case = flat_box();
    let input = BuildingInput {
        footprint: &case.fp,
        points: &[],
        ground: &FlatGround(0.0),
    };
    let e = reconstruct(&input, &Params::default())
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.starts_with("point selection: no usable roof points"),
        "{e}"
    );
}

#[test]
fn few_points_fall_back_to_lod12_with_a_reason() {
    let case = flat_box();
    let pts: Vec<LidarPoint> = (0..5)
        .map(|i| LidarPoint {
            x: X0 + 2.0 + i as f64,
            y: Y0 + 4.0,
            z: 9.0,
            class: 6,
            return_number: 1,
            number_of_returns: 1,
        })
        .collect();
    let input = BuildingInput {
        footprint: &case.fp,
        points: &pts,
        ground: &FlatGround(0.0),
    };
    let r = reconstruct(&input, &Params::default()).expect("lod1.2");
    assert_eq!(r.best, Lod::Lod12);
    assert!(validate(&r.lod12).is_empty());
    assert!(r.lod_reason.unwrap_or_default().contains("planes"));
    assert!((r.attributes.volume - 12.0 * 8.0 * 9.0).abs() < 1e-6);
}

#[test]
fn params_hash_is_stable_and_value_sensitive() {
    let a = Params::default();
    assert_eq!(a.hash(), Params::default().hash());
    assert_eq!(a.hash().len(), 64);
    let b = Params {
        smoothness: 0.07,
        ..Params::default()
    };
    assert_ne!(a.hash(), b.hash());
}

#[test]
fn l_shape_with_wings_at_two_heights_steps_at_the_corner() {
    let fp = poly(
        vec![
            (X0, Y0),
            (X0 + 18.0, Y0),
            (X0 + 18.0, Y0 + 16.0),
            (X0 + 10.0, Y0 + 16.0),
            (X0 + 10.0, Y0 + 7.0),
            (X0, Y0 + 7.0),
            (X0, Y0),
        ],
        vec![],
    );
    let case = Case {
        fp,
        roof: Box::new(|x, _| if x - X0 < 10.0 { 6.0 } else { 11.0 }),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Flat,
    };
    check(&case, "l-shape two heights", 0.05);
}

#[test]
fn synthetic_town_is_all_valid_lod22_on_its_dtm() {
    use crate::synth::{generate_town, TownParams};
    let town = generate_town(&TownParams {
        buildings: 24,
        seed: 3,
        ..TownParams::default()
    });
    let ground = crate::terrain::DtmMosaic::new(vec![town.dtm.clone()]).expect("dtm");
    let mut rmses = Vec::new();
    for b in &town.buildings {
        let pts: Vec<LidarPoint> = town
            .points
            .iter()
            .filter(|p| {
                let q = geo::Point::new(p.x, p.y);
                use geo::{Distance, Euclidean};
                b.footprint.contains(&q) || Euclidean.distance(&q, &b.footprint) <= 0.5
            })
            .copied()
            .collect();
        let input = BuildingInput {
            footprint: &b.footprint,
            points: &pts,
            ground: &ground,
        };
        let r = reconstruct(&input, &Params::default()).expect("reconstruct");
        assert_eq!(r.best, Lod::Lod22, "{}: {:?}", b.reference, r.lod_reason);
        assert!(validate(r.best_solid()).is_empty(), "{}", b.reference);
        rmses.push(r.attributes.rmse);
    }
    rmses.sort_by(f64::total_cmp);
    let median = rmses[rmses.len() / 2];
    // 4 cm noise plus chimneys, trees and wall points, which no roof face explains.
    assert!(median < 0.08, "median point-to-model rmse {median:.3}");
}

/// Points as [`sample`] takes them, but inside the footprint: no return where `gap`
/// holds, a ground return (class 2) where `open` holds, a roof return elsewhere.
fn sample_open(
    case: &Case,
    open: &dyn Fn(f64, f64) -> bool,
    gap: &dyn Fn(f64, f64) -> bool,
    seed: u64,
) -> Vec<LidarPoint> {
    sample(case, 8.0, 0.04, seed)
        .into_iter()
        .filter(|p| !(gap(p.x, p.y) && case.fp.contains(&Coord { x: p.x, y: p.y })))
        .map(|p| {
            if open(p.x, p.y) && case.fp.contains(&Coord { x: p.x, y: p.y }) {
                LidarPoint {
                    z: case.ground.height(p.x, p.y) + (p.z - (case.roof)(p.x, p.y)),
                    class: class::GROUND,
                    ..p
                }
            } else {
                p
            }
        })
        .collect()
}

fn reconstruct_points(case: &Case, pts: &[LidarPoint]) -> Reconstruction {
    let input = BuildingInput {
        footprint: &case.fp,
        points: pts,
        ground: case.ground.as_ref(),
    };
    match reconstruct(&input, &Params::default()) {
        Ok(r) => r,
        Err(e) => panic!("reconstruct failed: {e}"),
    }
}

/// Plan area of the solid's ground faces.
fn base_area(s: &Solid) -> f64 {
    s.faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Ground)
        .map(|f| crate::geom::validate::area_vector(f).z.abs())
        .sum()
}

/// RMSE of the model's roof against `roof` on a 0.25 m grid over the points where
/// `built` holds, and how many points where `open` holds the model roofs.
fn built_rmse(
    case: &Case,
    s: &Solid,
    built: &dyn Fn(f64, f64) -> bool,
    open: &dyn Fn(f64, f64) -> bool,
    roof: f64,
) -> (f64, usize) {
    use geo::BoundingRect;
    let r = case.fp.bounding_rect().expect("bbox");
    let (mut sum, mut n, mut roofed_open) = (0.0, 0usize, 0usize);
    let mut y = r.min().y + 0.125;
    while y < r.max().y {
        let mut x = r.min().x + 0.125;
        while x < r.max().x {
            let m = model_height(s, x, y);
            if built(x, y) {
                let d = m.map_or(100.0, |m| m - roof);
                sum += d * d;
                n += 1;
            } else if open(x, y) && m.is_some() {
                roofed_open += 1;
            }
            x += 0.25;
        }
        y += 0.25;
    }
    ((sum / n.max(1) as f64).sqrt(), roofed_open)
}

fn yard_block() -> Case {
    Case {
        fp: poly(rect(X0, Y0, X0 + 24.0, Y0 + 20.0), vec![]),
        roof: Box::new(|_, _| 9.0),
        ground: Box::new(FlatGround(0.0)),
        roof_type: RoofType::Flat,
    }
}

#[test]
fn an_open_yard_inside_the_footprint_is_left_out_of_the_solid() {
    let case = yard_block();
    // A closed yard (x 7..17, y 6..14) and a passage yard open to the north edge.
    let closed =
        |x: f64, y: f64| (7.0..17.0).contains(&(x - X0)) && (6.0..14.0).contains(&(y - Y0));
    let passage = |x: f64, y: f64| (7.0..17.0).contains(&(x - X0)) && (y - Y0) >= 6.0;
    for (name, open, yard_area) in [
        ("closed yard", &closed as &dyn Fn(f64, f64) -> bool, 80.0),
        ("passage", &passage as &dyn Fn(f64, f64) -> bool, 140.0),
    ] {
        let pts = sample_open(&case, open, &|_, _| false, 7);
        let r = reconstruct_points(&case, &pts);
        let s = r.best_solid();
        let errs = validate(s);
        assert!(errs.is_empty(), "{name}: invalid: {errs:?}");
        assert_eq!(r.best, Lod::Lod22, "{name}: {:?}", r.lod_reason);
        assert_eq!(r.attributes.open_roofed_reason, None, "{name}");
        let built = 24.0 * 20.0 - yard_area;
        let base = base_area(s);
        assert!(
            (base - built).abs() < 0.03 * built,
            "{name}: base {base:.1} m2, built {built:.1} m2"
        );
        assert!(
            (r.attributes.open_area - yard_area).abs() < 0.05 * yard_area,
            "{name}: open area {:.1} m2, yard {yard_area} m2",
            r.attributes.open_area
        );
        // Stay 0.5 m off the yard edges, which the step edge places within a spacing.
        let inner = |x: f64, y: f64| {
            case.fp.contains(&Coord { x, y })
                && [(0.5, 0.0), (-0.5, 0.0), (0.0, 0.5), (0.0, -0.5), (0.0, 0.0)]
                    .iter()
                    .all(|(dx, dy)| !open(x + dx, y + dy))
        };
        let (rmse, roofed_open) = built_rmse(&case, s, &inner, open, 9.0);
        assert!(
            rmse < 0.03,
            "{name}: roof rmse {rmse:.4} m over the built part"
        );
        let yard_cells = (yard_area * 16.0) as usize;
        assert!(
            roofed_open * 20 < yard_cells,
            "{name}: {roofed_open} of {yard_cells} yard samples roofed"
        );
        // Walls round the yard: the solid's volume is the built part's.
        let v = r.attributes.volume;
        assert!(
            (v - 9.0 * built).abs() < 0.03 * 9.0 * built,
            "{name}: volume {v:.1}"
        );
        let again = reconstruct_points(&case, &pts);
        assert_eq!(again.best_solid(), s, "{name}: second run differs");
    }
}

#[test]
fn a_data_gap_or_stray_ground_points_under_a_roof_keep_the_roof() {
    let case = yard_block();
    let full = 24.0 * 20.0;
    // A 3 m disc without any return (glass, water on the roof).
    let gap = |x: f64, y: f64| (x - X0 - 12.0).hypot(y - Y0 - 10.0) < 3.0;
    let pts = sample_open(&case, &|_, _| false, &gap, 7);
    // Stray ground returns scattered under the roof (misclassified, or through a
    // roof window): one every few metres.
    let stray = |x: f64, y: f64| {
        let (u, v) = ((x - X0) / 3.0, (y - Y0) / 3.0);
        (u - u.round()).hypot(v - v.round()) < 0.06
    };
    let with_strays = sample_open(&case, &stray, &|_, _| false, 8);
    let n_stray = with_strays
        .iter()
        .filter(|p| p.class == class::GROUND && case.fp.contains(&Coord { x: p.x, y: p.y }))
        .count();
    assert!(n_stray >= 5, "only {n_stray} stray ground points");
    for (name, pts) in [("data gap", &pts), ("stray ground", &with_strays)] {
        let r = reconstruct_points(&case, pts);
        let s = r.best_solid();
        assert!(validate(s).is_empty(), "{name}: invalid");
        assert_eq!(r.best, Lod::Lod22, "{name}: {:?}", r.lod_reason);
        assert_eq!(r.attributes.open_area, 0.0, "{name}");
        let base = base_area(s);
        assert!(
            (base - full).abs() < 1e-6 * full,
            "{name}: base {base:.2} m2"
        );
        let holes: usize = s
            .faces
            .iter()
            .filter(|f| f.kind == SurfaceKind::Roof)
            .map(|f| f.interiors.len())
            .sum();
        assert_eq!(holes, 0, "{name}: roof with a hole");
        let (rmse, _) = built_rmse(
            &case,
            s,
            &|x, y| case.fp.contains(&Coord { x, y }),
            &|_, _| false,
            9.0,
        );
        assert!(rmse < 0.02, "{name}: roof rmse {rmse:.4}");
    }
}

#[test]
fn an_open_band_that_would_split_the_building_in_two_is_roofed_with_the_reason() {
    let case = yard_block();
    // A passage right through the block: without it, two solids.
    let band = |x: f64, _: f64| (10.0..14.0).contains(&(x - X0));
    let pts = sample_open(&case, &band, &|_, _| false, 7);
    let r = reconstruct_points(&case, &pts);
    let s = r.best_solid();
    assert!(validate(s).is_empty(), "invalid");
    assert_eq!(r.best, Lod::Lod22, "{:?}", r.lod_reason);
    assert_eq!(r.attributes.open_area, 0.0);
    let why = r.attributes.open_roofed_reason.clone().unwrap_or_default();
    assert!(why.contains("not one connected part"), "reason: {why:?}");
    let base = base_area(s);
    assert!((base - 480.0).abs() < 1e-6 * 480.0, "base {base:.2} m2");
}

#[test]
fn an_open_yard_on_twisted_terrain_has_its_rim_walls_down_to_the_terrain() {
    let mut case = yard_block();
    case.ground = Box::new(Sloped {
        a: 1.0,
        b: 0.03,
        c: -0.02,
        d: 0.004,
    });
    let closed =
        |x: f64, y: f64| (7.0..17.0).contains(&(x - X0)) && (6.0..14.0).contains(&(y - Y0));
    let pts = sample_open(&case, &closed, &|_, _| false, 9);
    let r = reconstruct_points(&case, &pts);
    let s = r.best_solid();
    let errs = validate(s);
    assert!(errs.is_empty(), "invalid: {errs:?}");
    assert_eq!(r.best, Lod::Lod22, "{:?}", r.lod_reason);
    assert!(
        (r.attributes.open_area - 80.0).abs() < 4.0,
        "open {:.1}",
        r.attributes.open_area
    );
    let base = base_area(s);
    assert!((base - 400.0).abs() < 12.0, "base {base:.1} m2");
    // The base, yard rim included, lies on the terrain; the walls stand vertical.
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Ground) {
        for p in f.exterior.iter().chain(f.interiors.iter().flatten()) {
            let g = case.ground.height(p.x, p.y);
            assert!(
                (p.z - g).abs() < 1e-3,
                "base vertex {p:?} off the ground {g}"
            );
        }
    }
    for f in s.faces.iter().filter(|f| f.kind == SurfaceKind::Wall) {
        let a = crate::geom::validate::area_vector(f);
        assert!(a.z.abs() < 1e-6 * a.norm().max(1.0), "wall not vertical");
    }
}

#[test]
fn an_unclassified_cloud_finds_the_yard_by_height_above_the_terrain() {
    let case = yard_block();
    let closed =
        |x: f64, y: f64| (7.0..17.0).contains(&(x - X0)) && (6.0..14.0).contains(&(y - Y0));
    let pts: Vec<LidarPoint> = sample_open(&case, &closed, &|_, _| false, 7)
        .into_iter()
        .map(|p| LidarPoint {
            class: class::UNCLASSIFIED,
            ..p
        })
        .collect();
    let r = reconstruct_points(&case, &pts);
    assert!(validate(r.best_solid()).is_empty(), "invalid");
    assert_eq!(r.best, Lod::Lod22, "{:?}", r.lod_reason);
    assert!(
        (r.attributes.open_area - 80.0).abs() < 4.0,
        "open {:.1} m2",
        r.attributes.open_area
    );
}

#[test]
fn the_density_scaled_thresholds_follow_the_density_and_are_recorded() {
    let params = Params::default();
    let (sparse, dense) = (
        DensityParams::new(&params, 2.0),
        DensityParams::new(&params, 16.0),
    );
    assert!(dense.plane_min_points > sparse.plane_min_points);
    assert!((sparse.line_spacing_m - 0.5f64.sqrt()).abs() < 1e-12);
    assert!((dense.line_spacing_m - 0.25).abs() < 1e-12);
    assert!((dense.boundary_cost_per_m / sparse.boundary_cost_per_m - 8.0).abs() < 1e-12);
    assert_eq!(sparse.plane_epsilon_m, dense.plane_epsilon_m);
    assert!(sparse.plane_min_points >= params.plane_min_points);
}
