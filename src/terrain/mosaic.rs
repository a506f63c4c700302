//! [`DtmMosaic`]: DTM tiles merged onto one grid and sampled bilinearly, the
//! [`Ground`] of buildings on a DTM.
//!
//! # The surface
//!
//! Cell values are heights at cell centres. Between the four centres around a point the
//! height is bilinear; beyond the outermost centres it is clamped (constant across the
//! edge, still linear along it). The surface is therefore one bilinear patch between
//! consecutive centre lines `x = x_col`, `y = y_row`, and [`Ground::crossings`] returns
//! where a segment crosses those lines: a base ring densified there has every vertex on
//! the surface.
//!
//! # Chords
//!
//! Along a straight segment inside one patch the bilinear surface is quadratic in the
//! segment parameter, with leading coefficient `d * du * dv`, where
//! `d = z00 - z10 - z01 + z11` is the patch's twist and `du`, `dv` are the segment's
//! extents in cells. The straight edge between two crossings therefore deviates from the
//! surface by at most `|d * du * dv| / 4 <= |d| / 4` (a diagonal across a whole cell).
//! A plane has no twist; on smooth terrain the twist is `z_xy * cell^2`, a few millimetres
//! even on 15-30 % grades with 1 m cells, but on measured DTMs cell-to-cell noise (a few
//! cm in AHN) gives twists of 5-20 cm, i.e. deviations beyond 2 cm. So `crossings` also
//! splits each sub-segment into `n` equal pieces when the deviation bound exceeds half
//! the chord tolerance (default 2 cm; `n = ceil(sqrt(bound / (tolerance / 2)))`).
//!
//! Most of those vertices carry nothing: on a slope or a gentle undulation the profile
//! along an edge is straight to a millimetre over many cells, and each vertex costs a
//! base triangle and a wall vertex (a 0.5 m DTM gives a 300 m2 footprint about 100 of
//! them). So the profile is then simplified (Douglas-Peucker on the heights) with the
//! other half of the tolerance: the vertices kept are still on the surface, and every
//! base edge stays within the chord tolerance of it.

use super::fill::{fill_nodata, FillReport};
use super::TerrainError;
use crate::geom::{Ground, LidarPoint, Raster};

/// The default largest vertical gap between a base edge and the DTM surface, m.
pub const DEFAULT_CHORD_TOLERANCE_M: f64 = 0.02;

/// The most cells a mosaic may have (1 GB of f64); footprint-sized DTM extracts are far
/// below it.
const MAX_CELLS: usize = 128 * 1024 * 1024;

/// Parameters closer than this (in segment-parameter units) are one crossing, e.g. a
/// segment passing exactly through a cell centre crosses two lines at once.
const T_EPS: f64 = 1e-9;

/// DTM tiles merged onto one grid, holes filled, sampled bilinearly between cell centres.
#[derive(Debug, Clone, PartialEq)]
pub struct DtmMosaic {
    grid: Raster,
    fill: FillReport,
    /// Row-major flags of the cells that had no data before the fill.
    filled: Vec<bool>,
    chord_tolerance_m: Option<f64>,
}

impl DtmMosaic {
    /// Merges `tiles` (same cell size, origins aligned to one grid) and fills nodata cells
    /// from their neighbours; see [`fill_report`](Self::fill_report).
    ///
    /// Tiles may overlap (the first tile with data in a cell wins) and need not cover the
    /// bounding box (gaps between them are filled like holes).
    ///
    /// # Errors
    /// No tiles, a tile whose values do not match its size, different cell sizes or
    /// misaligned origins, an extent of more than 2^27 cells, or no data at all.
    pub fn new(tiles: Vec<Raster>) -> Result<DtmMosaic, TerrainError> {
        Self::build(tiles, None)
    }

    /// Like [`new`](Self::new), but fills holes first from the TIN of the ground-class
    /// points in `ground_points` where it covers them, then from neighbours.
    ///
    /// # Errors
    /// As [`new`](Self::new), except that a grid without data is fine when the points
    /// cover it.
    pub fn with_ground_points(
        tiles: Vec<Raster>,
        ground_points: &[LidarPoint],
    ) -> Result<DtmMosaic, TerrainError> {
        Self::build(tiles, Some(ground_points))
    }

    fn build(
        tiles: Vec<Raster>,
        ground_points: Option<&[LidarPoint]>,
    ) -> Result<DtmMosaic, TerrainError> {
        let mut grid = merge(&tiles)?;
        let filled = grid
            .values
            .iter()
            .map(|v| v.is_nan() || grid.nodata == Some(*v))
            .collect();
        let fill = fill_nodata(&mut grid, ground_points)?;
        Ok(DtmMosaic {
            grid,
            fill,
            filled,
            chord_tolerance_m: Some(DEFAULT_CHORD_TOLERANCE_M),
        })
    }

    /// Sets the chord tolerance of [`Ground::crossings`] in metres; `None` returns only
    /// the grid-line crossings (vertices exactly on the surface, edges within `|twist| / 4`).
    /// A tolerance that is not positive is taken as `None`.
    pub fn with_chord_tolerance(mut self, tolerance_m: Option<f64>) -> DtmMosaic {
        self.chord_tolerance_m = tolerance_m.filter(|t| *t > 0.0);
        self
    }

    /// How many cells had no data and were filled, and from what.
    pub fn fill_report(&self) -> FillReport {
        self.fill
    }

    /// Filled cells that the surface inside the box `min`-`max` depends on: those whose
    /// centre lies within one cell of it (a bilinear patch reads its four corner
    /// centres). A building records this, not the fill of its neighbours' tiles.
    pub fn filled_within(&self, min: [f64; 2], max: [f64; 2]) -> usize {
        let g = &self.grid;
        let (u0, v0) = self.to_grid(min[0], max[1]);
        let (u1, v1) = self.to_grid(max[0], min[1]);
        let span = |a: f64, b: f64, n: usize| -> Option<(usize, usize)> {
            let lo = (a.min(b) - 1.0).ceil().max(0.0);
            let hi = (a.max(b) + 1.0).floor().min(n as f64 - 1.0);
            (lo.is_finite() && hi.is_finite() && lo <= hi).then_some((lo as usize, hi as usize))
        };
        let (Some((c0, c1)), Some((r0, r1))) = (span(u0, u1, g.width), span(v0, v1, g.height))
        else {
            return 0;
        };
        (r0..=r1)
            .map(|r| (c0..=c1).filter(|&c| self.filled[r * g.width + c]).count())
            .sum()
    }

    /// The merged, filled grid (every cell valid, `nodata` is `None`).
    pub fn grid(&self) -> &Raster {
        &self.grid
    }

    /// Grid-space coordinates of `(x, y)`: integer values are cell-centre lines.
    fn to_grid(&self, x: f64, y: f64) -> (f64, f64) {
        let g = &self.grid;
        (
            (x - g.origin_x) / g.cell_x - 0.5,
            (g.origin_y - y) / g.cell_y - 0.5,
        )
    }

    /// The patch around grid-space `(u, v)`: lower corner indices and the local
    /// coordinates in `[0, 1]` (clamped at the outer edge).
    fn patch(&self, u: f64, v: f64) -> (usize, usize, f64, f64) {
        let (c, fu) = axis_patch(u, self.grid.width);
        let (r, fv) = axis_patch(v, self.grid.height);
        (c, r, fu, fv)
    }

    fn value(&self, col: usize, row: usize) -> f64 {
        let g = &self.grid;
        let col = col.min(g.width - 1);
        let row = row.min(g.height - 1);
        g.values[row * g.width + col]
    }

    /// The patch's twist `z00 - z10 - z01 + z11` (zero on a one-cell-wide axis).
    fn twist(&self, col: usize, row: usize) -> f64 {
        if self.grid.width < 2 || self.grid.height < 2 {
            return 0.0;
        }
        self.value(col, row) - self.value(col + 1, row) - self.value(col, row + 1)
            + self.value(col + 1, row + 1)
    }
}

/// Lower centre index and fraction along one axis of `n` centres, clamped.
fn axis_patch(u: f64, n: usize) -> (usize, f64) {
    if n < 2 || u.is_nan() {
        return (0, 0.0);
    }
    let max = (n - 1) as f64;
    let u = u.clamp(0.0, max);
    let i = (u.floor() as usize).min(n - 2);
    (i, u - i as f64)
}

impl Ground for DtmMosaic {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (u, v) = self.to_grid(x, y);
        let (c, r, fu, fv) = self.patch(u, v);
        let z00 = self.value(c, r);
        let z10 = self.value(c + 1, r);
        let z01 = self.value(c, r + 1);
        let z11 = self.value(c + 1, r + 1);
        let top = z00 + fu * (z10 - z00);
        let bottom = z01 + fu * (z11 - z01);
        top + fv * (bottom - top)
    }

    fn crossings(&self, a: [f64; 2], b: [f64; 2]) -> Vec<f64> {
        let (ua, va) = self.to_grid(a[0], a[1]);
        let (ub, vb) = self.to_grid(b[0], b[1]);
        let mut ts = Vec::new();
        axis_crossings(ua, ub, self.grid.width, &mut ts);
        axis_crossings(va, vb, self.grid.height, &mut ts);
        ts.sort_by(f64::total_cmp);
        ts.dedup_by(|later, earlier| *later - *earlier <= T_EPS);
        let Some(tol) = self.chord_tolerance_m else {
            return ts;
        };
        // Half the tolerance for the chords between crossings, half for dropping the
        // crossings the profile does not need: each step stays within `tol / 2` of the
        // one before, so the edges stay within `tol` of the surface.
        let tol = 0.5 * tol;
        // Subdivide each sub-segment whose chord may leave the surface by more than `tol`.
        let mut out = Vec::with_capacity(ts.len());
        let mut t0 = 0.0;
        for t1 in ts.iter().copied().chain(std::iter::once(1.0)) {
            let tm = 0.5 * (t0 + t1);
            let (um, vm) = (ua + tm * (ub - ua), va + tm * (vb - va));
            let (c, r, _, _) = self.patch(um, vm);
            // In the clamped zone beyond the edge the clamped axis does not vary.
            let inside = |u: f64, n: usize| n >= 2 && u > 0.0 && u < (n - 1) as f64;
            let du = if inside(um, self.grid.width) {
                (ub - ua) * (t1 - t0)
            } else {
                0.0
            };
            let dv = if inside(vm, self.grid.height) {
                (vb - va) * (t1 - t0)
            } else {
                0.0
            };
            let bound = (self.twist(c, r) * du * dv).abs() / 4.0;
            if bound > tol {
                let n = (bound / tol).sqrt().ceil().min(1e6) as usize;
                for k in 1..n {
                    out.push(t0 + (t1 - t0) * k as f64 / n as f64);
                }
            }
            if t1 < 1.0 {
                out.push(t1);
            }
            t0 = t1;
        }
        let at = |t: f64| self.height(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
        let profile: Vec<(f64, f64)> = std::iter::once(0.0)
            .chain(out.iter().copied())
            .chain(std::iter::once(1.0))
            .map(|t| (t, at(t)))
            .collect();
        let mut keep = vec![false; profile.len()];
        keep_needed(&profile, 0, profile.len() - 1, tol, &mut keep);
        profile
            .iter()
            .zip(keep)
            .skip(1)
            .take(out.len())
            .filter_map(|(&(t, _), k)| k.then_some(t))
            .collect()
    }
}

/// Douglas-Peucker on a height profile `(t, z)`: marks in `keep` the points between
/// `first` and `last` that the chord between them misses by more than `tol` (heights),
/// recursively, so that the kept points' chords pass within `tol` of every dropped one.
fn keep_needed(profile: &[(f64, f64)], first: usize, last: usize, tol: f64, keep: &mut [bool]) {
    if last <= first + 1 {
        return;
    }
    let ((t0, z0), (t1, z1)) = (profile[first], profile[last]);
    let off = |&(t, z): &(f64, f64)| (z - (z0 + (z1 - z0) * (t - t0) / (t1 - t0))).abs();
    let worst = (first + 1..last)
        .map(|i| (i, off(&profile[i])))
        .fold(
            (first, 0.0),
            |best, cur| if cur.1 > best.1 { cur } else { best },
        );
    if worst.1 > tol {
        keep[worst.0] = true;
        keep_needed(profile, first, worst.0, tol, keep);
        keep_needed(profile, worst.0, last, tol, keep);
    }
}

/// Parameters in (0, 1) where grid-space coordinate `ua -> ub` crosses an integer in
/// `[0, n - 1]`.
fn axis_crossings(ua: f64, ub: f64, n: usize, ts: &mut Vec<f64>) {
    if n < 2 || ua == ub || !(ua.is_finite() && ub.is_finite()) {
        return;
    }
    let (lo, hi) = (ua.min(ub), ub.max(ua));
    let first = lo.ceil().max(0.0);
    let last = hi.floor().min((n - 1) as f64);
    let mut k = first;
    while k <= last {
        let t = (k - ua) / (ub - ua);
        if t > T_EPS && t < 1.0 - T_EPS {
            ts.push(t);
        }
        k += 1.0;
    }
}

/// Merges tiles onto the grid of tile 0; cells without data are NaN.
fn merge(tiles: &[Raster]) -> Result<Raster, TerrainError> {
    let first = tiles.first().ok_or(TerrainError::NoTiles)?;
    let (cx, cy) = (first.cell_x, first.cell_y);
    // (column, row) offsets of each tile's origin on tile 0's grid.
    let mut offsets = Vec::with_capacity(tiles.len());
    for (index, t) in tiles.iter().enumerate() {
        let bad = |reason: String| TerrainError::BadTile { index, reason };
        if t.width == 0 || t.height == 0 {
            return Err(bad(format!("empty grid {}x{}", t.width, t.height)));
        }
        if t.width.checked_mul(t.height) != Some(t.values.len()) {
            return Err(bad(format!(
                "{} values for a {}x{} grid",
                t.values.len(),
                t.width,
                t.height
            )));
        }
        if !(t.cell_x > 0.0 && t.cell_y > 0.0 && t.cell_x.is_finite() && t.cell_y.is_finite()) {
            return Err(bad(format!(
                "cell size {} x {} is not positive",
                t.cell_x, t.cell_y
            )));
        }
        let misaligned = |reason: String| TerrainError::Misaligned {
            index,
            reason,
            cell_x: cx,
            cell_y: cy,
            origin_x: first.origin_x,
            origin_y: first.origin_y,
        };
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        if !same(t.cell_x, cx) || !same(t.cell_y, cy) {
            return Err(misaligned(format!("cell {} x {}", t.cell_x, t.cell_y)));
        }
        let kx = (t.origin_x - first.origin_x) / cx;
        let ky = (first.origin_y - t.origin_y) / cy;
        if (kx - kx.round()).abs() > 1e-6 || (ky - ky.round()).abs() > 1e-6 {
            return Err(misaligned(format!(
                "origin ({}, {}) is off the grid by {:.6} x {:.6} cells",
                t.origin_x,
                t.origin_y,
                kx - kx.round(),
                ky - ky.round()
            )));
        }
        offsets.push((kx.round() as i64, ky.round() as i64));
    }
    let min_c = offsets.iter().map(|o| o.0).min().unwrap_or(0);
    let min_r = offsets.iter().map(|o| o.1).min().unwrap_or(0);
    let max_c = tiles
        .iter()
        .zip(&offsets)
        .map(|(t, o)| o.0 + t.width as i64)
        .max()
        .unwrap_or(0);
    let max_r = tiles
        .iter()
        .zip(&offsets)
        .map(|(t, o)| o.1 + t.height as i64)
        .max()
        .unwrap_or(0);
    let (width, height) = ((max_c - min_c) as usize, (max_r - min_r) as usize);
    let cells = width.saturating_mul(height);
    if cells > MAX_CELLS {
        return Err(TerrainError::TooLarge {
            cells,
            limit: MAX_CELLS,
        });
    }
    let mut values = vec![f64::NAN; cells];
    for (t, &(oc, or)) in tiles.iter().zip(&offsets) {
        let (c0, r0) = ((oc - min_c) as usize, (or - min_r) as usize);
        for row in 0..t.height {
            for col in 0..t.width {
                let dst = &mut values[(r0 + row) * width + c0 + col];
                if dst.is_nan() {
                    if let Some(v) = t.get(col, row) {
                        *dst = v;
                    }
                }
            }
        }
    }
    Ok(Raster {
        origin_x: first.origin_x + min_c as f64 * cx,
        origin_y: first.origin_y - min_r as f64 * cy,
        cell_x: cx,
        cell_y: cy,
        width,
        height,
        nodata: None,
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::pgraster::tiles;

    fn grid_of(w: usize, h: usize, f: impl Fn(f64, f64) -> f64) -> Raster {
        let (ox, oy, c) = (85_000.0, 447_020.0, 0.5);
        let mut values = Vec::with_capacity(w * h);
        for row in 0..h {
            for col in 0..w {
                let x = ox + (col as f64 + 0.5) * c;
                let y = oy - (row as f64 + 0.5) * c;
                values.push(f(x, y));
            }
        }
        Raster {
            origin_x: ox,
            origin_y: oy,
            cell_x: c,
            cell_y: c,
            width: w,
            height: h,
            nodata: Some(-9999.0),
            values,
        }
    }

    fn plane(x: f64, y: f64) -> f64 {
        3.0 + 0.3 * (x - 85_000.0) - 0.15 * (y - 447_000.0)
    }

    /// Deterministic pseudo-random points in [0, 1).
    fn halton(i: usize, base: usize) -> f64 {
        let (mut f, mut r, mut i) = (1.0, 0.0, i + 1);
        while i > 0 {
            f /= base as f64;
            r += f * (i % base) as f64;
            i /= base;
        }
        r
    }

    #[test]
    fn height_is_exact_on_a_plane_inside_the_centre_hull() {
        let m = DtmMosaic::new(vec![grid_of(30, 40, plane)]).unwrap();
        for i in 0..2000 {
            // Centres span x in [85000.25, 85014.75], y in [447000.25, 447019.75].
            let x = 85_000.25 + 14.5 * halton(i, 2);
            let y = 447_000.25 + 19.5 * halton(i, 3);
            let z = m.height(x, y);
            assert!(
                (z - plane(x, y)).abs() < 1e-9,
                "({x}, {y}): {z} vs {}",
                plane(x, y)
            );
        }
        assert_eq!(m.fill_report().filled(), 0);
    }

    #[test]
    fn height_interpolates_a_known_grid_and_clamps_at_the_edge() {
        let g = Raster {
            origin_x: 0.0,
            origin_y: 2.0,
            cell_x: 1.0,
            cell_y: 1.0,
            width: 2,
            height: 2,
            nodata: None,
            values: vec![1.0, 2.0, 3.0, 5.0],
        };
        let m = DtmMosaic::new(vec![g]).unwrap();
        // Centres: (0.5, 1.5) = 1, (1.5, 1.5) = 2, (0.5, 0.5) = 3, (1.5, 0.5) = 5.
        assert_eq!(m.height(0.5, 1.5), 1.0);
        assert_eq!(m.height(1.5, 0.5), 5.0);
        assert_eq!(m.height(1.0, 1.0), (1.0 + 2.0 + 3.0 + 5.0) / 4.0);
        assert_eq!(m.height(1.0, 1.5), 1.5);
        assert_eq!(
            m.height(0.75, 1.25),
            1.0 + 0.25 * 1.0 + 0.25 * 2.0 + 0.0625 * 1.0
        );
        // Beyond the centres the surface is clamped.
        assert_eq!(m.height(-10.0, 1.5), 1.0);
        assert_eq!(m.height(-10.0, 1.0), 2.0);
        assert_eq!(m.height(10.0, -10.0), 5.0);
    }

    #[test]
    fn crossings_are_the_centre_lines_a_segment_passes() {
        let m = DtmMosaic::new(vec![grid_of(30, 40, plane)])
            .unwrap()
            .with_chord_tolerance(None);
        // From x = 85000.1 to 85002.1 at constant y: centre lines at .25, .75, ..., 1.75.
        let a = [85_000.1, 447_010.1];
        let b = [85_002.1, 447_010.1];
        let t = m.crossings(a, b);
        let expect: Vec<f64> = (0..4).map(|k| (0.15 + 0.5 * k as f64) / 2.0).collect();
        assert_eq!(t.len(), 4);
        for (t, e) in t.iter().zip(&expect) {
            assert!((t - e).abs() < 1e-9, "{t} vs {e}");
        }
        // A diagonal through centres crosses both lines at once: one parameter each.
        let t = m.crossings([85_000.25, 447_019.75], [85_001.25, 447_018.75]);
        assert_eq!(t.len(), 1);
        assert!((t[0] - 0.5).abs() < 1e-9);
        // Reversed segments give mirrored parameters.
        let fwd = m.crossings(a, [85_003.3, 447_011.9]);
        let mut back: Vec<f64> = m
            .crossings([85_003.3, 447_011.9], a)
            .iter()
            .map(|t| 1.0 - t)
            .collect();
        back.reverse();
        assert_eq!(fwd.len(), back.len());
        assert!(fwd.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-9));
        // Outside the grid in x, only the row lines count.
        let t = m.crossings([84_990.0, 447_010.1], [84_990.0, 447_011.1]);
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn densified_edges_follow_the_surface_within_the_chord_tolerance() {
        // A rough surface: checkerboard noise of +-10 cm, twists up to 40 cm.
        let rough = |x: f64, y: f64| {
            let (c, r) = ((x * 2.0).floor() as i64, (y * 2.0).floor() as i64);
            plane(x, y) + if (c + r) % 2 == 0 { 0.1 } else { -0.1 }
        };
        let m = DtmMosaic::new(vec![grid_of(30, 40, rough)]).unwrap();
        let exact = m.clone().with_chord_tolerance(None);
        let (a, b) = ([85_001.1, 447_003.2], [85_012.7, 447_017.9]);
        let check = |m: &DtmMosaic| -> f64 {
            let mut ts = vec![0.0];
            ts.extend(m.crossings(a, b));
            ts.push(1.0);
            let p = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let mut worst: f64 = 0.0;
            for w in ts.windows(2) {
                let (p0, p1) = (p(w[0]), p(w[1]));
                let (z0, z1) = (m.height(p0[0], p0[1]), m.height(p1[0], p1[1]));
                for k in 1..20 {
                    let s = k as f64 / 20.0;
                    let q = p(w[0] + s * (w[1] - w[0]));
                    let chord = z0 + s * (z1 - z0);
                    worst = worst.max((chord - m.height(q[0], q[1])).abs());
                }
            }
            worst
        };
        let loose = check(&exact);
        let tight = check(&m);
        assert!(loose > 0.05, "grid-line crossings alone leave {loose} m");
        assert!(
            tight <= DEFAULT_CHORD_TOLERANCE_M + 1e-9,
            "densified edges leave {tight} m"
        );
        assert!(m.crossings(a, b).len() > exact.crossings(a, b).len());
    }

    #[test]
    fn smooth_terrain_keeps_only_the_vertices_its_profile_needs() {
        // A 0.5 m grid on a 30 % slope with a gentle 1.5 m wave: the profile along an
        // edge bends slowly, so most of its 100-odd grid crossings are not needed.
        let gentle = |x: f64, y: f64| plane(x, y) + 1.5 * (x / 15.0).sin();
        let m = DtmMosaic::new(vec![grid_of(120, 120, gentle)]).unwrap();
        let all = m.clone().with_chord_tolerance(None);
        let (a, b) = ([85_003.1, 446_998.2], [85_041.7, 446_971.9]);
        let kept = m.crossings(a, b);
        assert!(all.crossings(a, b).len() > 100);
        assert!(kept.len() < 15, "{} vertices kept", kept.len());
        // Every kept vertex is on the surface by construction; the edges between them
        // stay within the tolerance everywhere.
        let mut ts = vec![0.0];
        ts.extend(kept);
        ts.push(1.0);
        let p = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        for win in ts.windows(2) {
            let (p0, p1) = (p(win[0]), p(win[1]));
            let (z0, z1) = (m.height(p0[0], p0[1]), m.height(p1[0], p1[1]));
            for k in 1..200 {
                let s = k as f64 / 200.0;
                let q = p(win[0] + s * (win[1] - win[0]));
                let off = (z0 + s * (z1 - z0) - m.height(q[0], q[1])).abs();
                assert!(off <= DEFAULT_CHORD_TOLERANCE_M + 1e-9, "{off} m off");
            }
        }
    }

    #[test]
    fn a_two_by_two_tile_split_samples_identically_to_the_merged_raster() {
        let wavy = |x: f64, y: f64| plane(x, y) + 0.3 * (x * 0.7).sin() * (y * 0.4).cos();
        let whole = grid_of(30, 40, wavy);
        let merged = DtmMosaic::new(vec![whole.clone()]).unwrap();
        let parts = tiles(&whole, 17, 23);
        assert_eq!(parts.len(), 4);
        // Reverse the order: the result must not depend on it.
        let split = DtmMosaic::new(parts.into_iter().rev().collect()).unwrap();
        assert_eq!(split.grid(), merged.grid());
        for i in 0..3000 {
            let x = 84_999.0 + 17.0 * halton(i, 2);
            let y = 446_999.0 + 22.0 * halton(i, 3);
            assert_eq!(split.height(x, y), merged.height(x, y));
        }
        // Segments crossing the seams at col 17 (x = 85008.5) and row 23 (y = 447008.5).
        for (a, b) in [
            ([85_007.3, 447_009.9], [85_009.8, 447_007.1]),
            ([85_008.5, 447_001.0], [85_008.5, 447_015.0]),
            ([84_998.0, 447_008.5], [85_020.0, 447_008.6]),
        ] {
            assert_eq!(split.crossings(a, b), merged.crossings(a, b));
            assert!(!merged.crossings(a, b).is_empty());
        }
    }

    #[test]
    fn new_fills_holes_and_gaps_between_tiles_and_reports_them() {
        let mut whole = grid_of(30, 40, plane);
        for row in 10..14 {
            for col in 5..9 {
                whole.values[row * 30 + col] = -9999.0;
            }
        }
        let mut parts = tiles(&whole, 15, 20);
        // Drop the lower-right tile: its 300 cells become a gap.
        parts.pop();
        let m = DtmMosaic::new(parts).unwrap();
        let report = m.fill_report();
        assert_eq!(report.cells, 1200);
        assert_eq!(report.from_neighbours, 16 + 300);
        assert!(m.grid().values.iter().all(|v| v.is_finite()));
        // Filled cells stay between the surrounding heights.
        let z = m.height(85_003.5, 447_014.0);
        assert!((z - plane(85_003.5, 447_014.0)).abs() < 0.5, "{z}");
        // A box over the hole counts its 16 cells; one over valid data, none.
        let hole = m.filled_within([85_002.5, 447_013.0], [85_004.5, 447_015.0]);
        assert_eq!(hole, 16);
        assert_eq!(
            m.filled_within([85_010.0, 447_016.0], [85_012.0, 447_018.0]),
            0
        );
    }

    #[test]
    fn new_rejects_mismatched_tiles() {
        let a = grid_of(4, 4, plane);
        let mut b = a.clone();
        b.cell_x = 1.0;
        let e = DtmMosaic::new(vec![a.clone(), b]).unwrap_err();
        assert!(e.to_string().starts_with("dtm tile 1: cell 1 x 0.5"), "{e}");
        let mut c = a.clone();
        c.origin_x += 0.25;
        let e = DtmMosaic::new(vec![a.clone(), c]).unwrap_err();
        assert!(e.to_string().contains("off the grid"), "{e}");
        let mut d = a.clone();
        d.values.pop();
        assert!(matches!(
            DtmMosaic::new(vec![a, d]),
            Err(TerrainError::BadTile { index: 1, .. })
        ));
        assert_eq!(DtmMosaic::new(vec![]), Err(TerrainError::NoTiles));
    }
}
