//! [`classify_ground`]: a progressive morphological filter (Zhang et al. 2003, in the
//! grid form PCL calls "approximate") for clouds without a ground class.
//!
//! The lowest point per cell forms a surface (empty cells filled from neighbours). It is
//! opened (erosion then dilation, square windows) with windows growing exponentially,
//! `3, 5, 9, 17, ...` cells up to `max_window_m`; at each step a point higher than the
//! opened surface under it by more than the step's threshold is not ground. Thresholds
//! start at `initial_distance_m` and grow with `slope` times the window growth, capped at
//! `max_distance_m`. Objects narrower than the largest window and taller than the cap are
//! removed: buildings, trees, cars.
//!
//! Known limits: low large objects (below `max_distance_m`) stay ground, and on slopes
//! steeper than `slope` ground near breaks is lost; use a larger `slope` there.

use super::neighbours::fill_from_neighbours;
use super::tin::{empty_grid, Extent};
use super::TerrainError;
use crate::geom::{class, LidarPoint};

/// Parameters of the progressive morphological filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundFilterConfig {
    /// Cell size of the minimum surface, m (about the point spacing or a little more).
    pub cell_m: f64,
    /// Largest opening window, m: a little more than the widest building.
    pub max_window_m: f64,
    /// Terrain slope to tolerate, rise over run.
    pub slope: f64,
    /// Height threshold at the first window, m.
    pub initial_distance_m: f64,
    /// Largest height threshold, m.
    pub max_distance_m: f64,
}

impl Default for GroundFilterConfig {
    fn default() -> Self {
        GroundFilterConfig {
            cell_m: 1.0,
            max_window_m: 33.0,
            slope: 0.15,
            initial_distance_m: 0.3,
            max_distance_m: 2.5,
        }
    }
}

/// Sets `class` to ground (2) on the points the filter keeps; points it rejects that were
/// ground become unclassified (1), others keep their class. Noise (7, 18) is never ground.
/// Returns the number of ground points.
///
/// # Errors
/// A non-positive cell size or window, or a cloud whose grid would exceed 400 million cells.
pub fn classify_ground(
    points: &mut [LidarPoint],
    cfg: &GroundFilterConfig,
) -> Result<usize, TerrainError> {
    if !(cfg.cell_m > 0.0 && cfg.max_window_m > 0.0 && cfg.cell_m.is_finite()) {
        return Err(TerrainError::Parameter(format!(
            "ground filter cell {} m and window {} m must be positive",
            cfg.cell_m, cfg.max_window_m
        )));
    }
    let usable = |p: &LidarPoint| {
        p.class != class::LOW_NOISE
            && p.class != class::HIGH_NOISE
            && p.x.is_finite()
            && p.y.is_finite()
            && p.z.is_finite()
    };
    let ext = Extent::around(points.iter().filter(|p| usable(p)).map(|p| (p.x, p.y)));
    let Some(ext) = ext else {
        for p in points.iter_mut().filter(|p| p.class == class::GROUND) {
            p.class = class::UNCLASSIFIED;
        }
        return Ok(0);
    };
    let mut grid = empty_grid(&ext, cfg.cell_m)?;
    let (w, h) = (grid.width, grid.height);
    let cell_of = |p: &LidarPoint| -> usize {
        let col = ((p.x - grid.origin_x) / grid.cell_x)
            .floor()
            .clamp(0.0, (w - 1) as f64) as usize;
        let row = ((grid.origin_y - p.y) / grid.cell_y)
            .floor()
            .clamp(0.0, (h - 1) as f64) as usize;
        row * w + col
    };
    let cells: Vec<Option<usize>> = points
        .iter()
        .map(|p| usable(p).then(|| cell_of(p)))
        .collect();
    for (p, c) in points.iter().zip(&cells) {
        if let Some(c) = *c {
            let v = &mut grid.values[c];
            if v.is_nan() || p.z < *v {
                *v = p.z;
            }
        }
    }
    fill_from_neighbours(&mut grid);

    let mut ground: Vec<bool> = cells.iter().map(Option::is_some).collect();
    let mut surface = grid.values;
    let mut prev_window = 1usize;
    let mut window = 3usize;
    let mut first = true;
    while (window as f64) * cfg.cell_m <= cfg.max_window_m.max(3.0 * cfg.cell_m) {
        let opened = dilate(&erode(&surface, w, h, window / 2), w, h, window / 2);
        let dh = if first {
            cfg.initial_distance_m
        } else {
            (cfg.initial_distance_m + cfg.slope * (window - prev_window) as f64 * cfg.cell_m)
                .min(cfg.max_distance_m)
        };
        for ((p, c), g) in points.iter().zip(&cells).zip(ground.iter_mut()) {
            if let (Some(c), true) = (*c, *g) {
                if p.z - opened[c] > dh {
                    *g = false;
                }
            }
        }
        surface = opened;
        first = false;
        prev_window = window;
        window = 2 * window - 1;
    }
    let mut count = 0;
    for (p, g) in points.iter_mut().zip(ground) {
        if g {
            p.class = class::GROUND;
            count += 1;
        } else if p.class == class::GROUND {
            p.class = class::UNCLASSIFIED;
        }
    }
    Ok(count)
}

fn erode(v: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
    separable(v, w, h, r, |a, b| a <= b)
}

fn dilate(v: &[f64], w: usize, h: usize, r: usize) -> Vec<f64> {
    separable(v, w, h, r, |a, b| a >= b)
}

/// Min (or max) over a `(2r+1)^2` square window, clipped at the grid edge: rows then
/// columns, each a monotonic-deque sliding window in O(n).
fn separable(v: &[f64], w: usize, h: usize, r: usize, keep: fn(f64, f64) -> bool) -> Vec<f64> {
    let mut tmp = vec![0.0; v.len()];
    let mut line = Vec::new();
    let mut out_line = Vec::new();
    for row in 0..h {
        line.clear();
        line.extend_from_slice(&v[row * w..(row + 1) * w]);
        slide(&line, r, keep, &mut out_line);
        tmp[row * w..(row + 1) * w].copy_from_slice(&out_line);
    }
    let mut out = vec![0.0; v.len()];
    for col in 0..w {
        line.clear();
        line.extend((0..h).map(|row| tmp[row * w + col]));
        slide(&line, r, keep, &mut out_line);
        for (row, &x) in out_line.iter().enumerate() {
            out[row * w + col] = x;
        }
    }
    out
}

/// `out[i]` = the extreme of `line[i - r ..= i + r]` (clipped), where `keep(a, b)` says
/// `a` is at least as extreme as `b`.
fn slide(line: &[f64], r: usize, keep: fn(f64, f64) -> bool, out: &mut Vec<f64>) {
    let n = line.len();
    out.clear();
    let mut dq: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    let mut next = 0;
    for i in 0..n {
        let hi = (i + r).min(n - 1);
        while next <= hi {
            while dq.back().is_some_and(|&b| keep(line[next], line[b])) {
                dq.pop_back();
            }
            dq.push_back(next);
            next += 1;
        }
        while dq.front().is_some_and(|&f| f + r < i) {
            dq.pop_front();
        }
        out.push(dq.front().map_or(f64::NAN, |&f| line[f]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn slide_matches_a_naive_window_minimum() {
        let line = [5.0, 3.0, 8.0, 1.0, 9.0, 2.0, 7.0];
        let mut out = Vec::new();
        slide(&line, 1, |a, b| a <= b, &mut out);
        assert_eq!(out, vec![3.0, 3.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
        slide(&line, 2, |a, b| a >= b, &mut out);
        assert_eq!(out, vec![8.0, 8.0, 9.0, 9.0, 9.0, 9.0, 9.0]);
    }

    #[test]
    fn classify_ground_separates_terrain_from_buildings_and_trees() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let terrain = |x: f64, y: f64| 0.05 * x + 0.02 * y + 0.5 * (x / 25.0).sin();
        let in_building = |x: f64, y: f64| {
            ((20.0..35.0).contains(&x) && (20.0..32.0).contains(&y))
                || ((60.0..80.0).contains(&x) && (50.0..62.0).contains(&y))
        };
        let in_tree = |x: f64, y: f64| (x - 45.0).powi(2) + (y - 80.0).powi(2) < 16.0;
        let mut pts = Vec::new();
        let mut truth = Vec::new();
        for _ in 0..40_000 {
            let x = rng.random_range(0.0..100.0);
            let y = rng.random_range(0.0..100.0);
            let noise = rng.random_range(-0.03..0.03);
            let (z, is_ground) = if in_building(x, y) {
                (terrain(x, y) + 8.0 + noise, false)
            } else if in_tree(x, y) && rng.random_bool(0.7) {
                (terrain(x, y) + rng.random_range(2.0..9.0), false)
            } else {
                (terrain(x, y) + noise, true)
            };
            pts.push(LidarPoint {
                x,
                y,
                z,
                class: class::NEVER_CLASSIFIED,
                return_number: 1,
                number_of_returns: 1,
            });
            truth.push(is_ground);
        }
        let n = classify_ground(&mut pts, &GroundFilterConfig::default()).unwrap();
        let (mut tp, mut fp, mut fnn) = (0, 0, 0);
        for (p, &t) in pts.iter().zip(&truth) {
            let g = p.class == class::GROUND;
            match (g, t) {
                (true, true) => tp += 1,
                (true, false) => fp += 1,
                (false, true) => fnn += 1,
                _ => {}
            }
        }
        assert_eq!(n, tp + fp);
        let recall = tp as f64 / (tp + fnn) as f64;
        assert!(recall > 0.97, "ground recall {recall}");
        assert_eq!(fp, 0, "{fp} building/tree points classified as ground");
    }
}
