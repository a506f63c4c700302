//! Ground points -> Delaunay TIN -> grid ([`dtm_from_points`]), and the TIN rasteriser
//! the hole filler shares.
//!
//! The TIN is spade's Delaunay triangulation, bulk-loaded (incremental insertion is an
//! order of magnitude slower on a few hundred thousand points). Cell centres inside a
//! triangle get the plane through its three points, so gaps in the ground class (under
//! buildings, under dense vegetation) are bridged linearly; cells outside the convex hull
//! are nodata or extended from their neighbours ([`OutsideHull`]).

use spade::{DelaunayTriangulation, HasPosition, HierarchyHintGenerator, Point2, Triangulation};

use super::{neighbours, TerrainError};
use crate::geom::{class, LidarPoint, Raster};

/// The grid extent to rasterise, in CRS units; snapped outwards to multiples of the cell
/// size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    pub min_x: f64,
    pub min_y: f64,
    pub max_x: f64,
    pub max_y: f64,
}

impl Extent {
    /// The box around `xy`; `None` when there is no point.
    pub fn around(xy: impl IntoIterator<Item = (f64, f64)>) -> Option<Extent> {
        xy.into_iter().fold(None, |e: Option<Extent>, (x, y)| {
            Some(match e {
                None => Extent {
                    min_x: x,
                    min_y: y,
                    max_x: x,
                    max_y: y,
                },
                Some(e) => Extent {
                    min_x: e.min_x.min(x),
                    min_y: e.min_y.min(y),
                    max_x: e.max_x.max(x),
                    max_y: e.max_y.max(y),
                },
            })
        })
    }
}

/// What cells outside the TIN's convex hull get.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutsideHull {
    /// NaN, with the raster's nodata set to -9999 for writers.
    #[default]
    Nodata,
    /// Extended from the nearest filled cells inwards-out (the mean of filled
    /// neighbours, ring by ring), so every cell has a height.
    Extend,
}

/// Options of [`dtm_from_points`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DtmOptions {
    /// Grid extent; `None` = the bounding box of the ground points.
    pub extent: Option<Extent>,
    pub outside_hull: OutsideHull,
}

/// The nodata value of rasters built here.
pub(crate) const NODATA: f64 = -9999.0;

/// Builds a DTM of `cell_m` cells from the ground-class (2) points in `points`.
///
/// The grid is aligned to multiples of `cell_m` (cell edges at `k * cell_m`), so DTMs
/// built from neighbouring point sets share one grid. Among points at the same (x, y) the
/// lowest counts. Heights are linear in the Delaunay triangles of the ground points.
///
/// # Errors
/// `cell_m` not positive and finite, fewer than 3 ground points, all points collinear, or
/// a grid of more than 400 million cells.
pub fn dtm_from_points(
    points: &[LidarPoint],
    cell_m: f64,
    opts: &DtmOptions,
) -> Result<Raster, TerrainError> {
    if !(cell_m > 0.0 && cell_m.is_finite()) {
        return Err(TerrainError::Parameter(format!(
            "cell size {cell_m} m must be positive"
        )));
    }
    let ground: Vec<[f64; 3]> = points
        .iter()
        .filter(|p| {
            p.class == class::GROUND && p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
        })
        .map(|p| [p.x, p.y, p.z])
        .collect();
    let tin = Tin::new(ground)?;
    let extent = opts.extent.unwrap_or(tin.bbox);
    let mut grid = empty_grid(&extent, cell_m)?;
    tin.rasterise(&mut grid);
    if opts.outside_hull == OutsideHull::Extend {
        neighbours::fill_from_neighbours(&mut grid);
    }
    grid.nodata = grid.values.iter().any(|v| v.is_nan()).then_some(NODATA);
    Ok(grid)
}

const MAX_CELLS: usize = 400_000_000;

/// A grid of NaN cells covering `extent`, edges at multiples of `cell_m`.
pub(crate) fn empty_grid(extent: &Extent, cell_m: f64) -> Result<Raster, TerrainError> {
    let bad = || TerrainError::Parameter(format!("extent {extent:?} is empty or not finite"));
    if !(extent.max_x >= extent.min_x && extent.max_y >= extent.min_y) {
        return Err(bad());
    }
    let c0 = (extent.min_x / cell_m).floor();
    let c1 = (extent.max_x / cell_m).floor() + 1.0;
    let r0 = (extent.min_y / cell_m).floor();
    let r1 = (extent.max_y / cell_m).floor() + 1.0;
    let (w, h) = (c1 - c0, r1 - r0);
    if !(w.is_finite() && h.is_finite()) || w * h > MAX_CELLS as f64 {
        return Err(TerrainError::TooLarge {
            cells: (w * h).min(usize::MAX as f64) as usize,
            limit: MAX_CELLS,
        });
    }
    let (width, height) = (w as usize, h as usize);
    Ok(Raster {
        origin_x: c0 * cell_m,
        origin_y: r1 * cell_m,
        cell_x: cell_m,
        cell_y: cell_m,
        width,
        height,
        nodata: Some(NODATA),
        values: vec![f64::NAN; width * height],
    })
}

struct TinVertex {
    /// Position relative to the TIN's local origin, for well-conditioned arithmetic.
    pos: Point2<f64>,
    z: f64,
}

impl HasPosition for TinVertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

type Dt = DelaunayTriangulation<TinVertex, (), (), (), HierarchyHintGenerator<f64>>;

/// A Delaunay TIN of ground points in local coordinates.
pub(crate) struct Tin {
    dt: Dt,
    origin: [f64; 2],
    pub(crate) bbox: Extent,
}

impl Tin {
    /// Triangulates `points` (x, y, z); duplicates in (x, y) keep the lowest z.
    pub(crate) fn new(mut points: Vec<[f64; 3]>) -> Result<Tin, TerrainError> {
        if points.len() < 3 {
            return Err(TerrainError::Triangulation(format!(
                "{} ground points, need at least 3",
                points.len()
            )));
        }
        points.sort_by(|a, b| {
            a[0].total_cmp(&b[0])
                .then(a[1].total_cmp(&b[1]))
                .then(a[2].total_cmp(&b[2]))
        });
        points.dedup_by(|later, first| later[0] == first[0] && later[1] == first[1]);
        let mut bbox = Extent {
            min_x: f64::INFINITY,
            min_y: f64::INFINITY,
            max_x: f64::NEG_INFINITY,
            max_y: f64::NEG_INFINITY,
        };
        for p in &points {
            bbox.min_x = bbox.min_x.min(p[0]);
            bbox.min_y = bbox.min_y.min(p[1]);
            bbox.max_x = bbox.max_x.max(p[0]);
            bbox.max_y = bbox.max_y.max(p[1]);
        }
        let origin = [bbox.min_x.floor(), bbox.min_y.floor()];
        let vertices: Vec<TinVertex> = points
            .iter()
            .map(|p| TinVertex {
                pos: Point2::new(p[0] - origin[0], p[1] - origin[1]),
                z: p[2],
            })
            .collect();
        let dt = Dt::bulk_load(vertices)
            .map_err(|e| TerrainError::Triangulation(format!("spade: {e:?}")))?;
        if dt.num_inner_faces() == 0 {
            return Err(TerrainError::Triangulation(format!(
                "{} ground points are collinear",
                dt.num_vertices()
            )));
        }
        Ok(Tin { dt, origin, bbox })
    }

    /// Sets every NaN cell of `grid` whose centre lies in a triangle to the triangle's
    /// plane; returns how many cells it set.
    pub(crate) fn rasterise(&self, grid: &mut Raster) -> usize {
        let mut set = 0;
        let (w, h) = (grid.width, grid.height);
        // Cell centre (col, row) in local coordinates: x = cx0 + col * cell_x, y = cy0 - row * cell_y.
        let cx0 = grid.origin_x + 0.5 * grid.cell_x - self.origin[0];
        let cy0 = grid.origin_y - 0.5 * grid.cell_y - self.origin[1];
        for face in self.dt.inner_faces() {
            let [a, b, c] = face.vertices();
            let (pa, pb, pc) = (a.position(), b.position(), c.position());
            let (za, zb, zc) = (a.data().z, b.data().z, c.data().z);
            let det = (pb.y - pc.y) * (pa.x - pc.x) + (pc.x - pb.x) * (pa.y - pc.y);
            if det == 0.0 {
                continue;
            }
            let min_x = pa.x.min(pb.x).min(pc.x);
            let max_x = pa.x.max(pb.x).max(pc.x);
            let min_y = pa.y.min(pb.y).min(pc.y);
            let max_y = pa.y.max(pb.y).max(pc.y);
            let col0 = ((min_x - cx0) / grid.cell_x).ceil().max(0.0);
            let col1 = ((max_x - cx0) / grid.cell_x).floor().min(w as f64 - 1.0);
            let row0 = ((cy0 - max_y) / grid.cell_y).ceil().max(0.0);
            let row1 = ((cy0 - min_y) / grid.cell_y).floor().min(h as f64 - 1.0);
            if col1 < col0 || row1 < row0 {
                continue;
            }
            // Tolerance so that centres on a shared edge are caught by one of the two triangles.
            let eps = -1e-12;
            for row in row0 as usize..=row1 as usize {
                let y = cy0 - row as f64 * grid.cell_y;
                for col in col0 as usize..=col1 as usize {
                    let idx = row * w + col;
                    if !grid.values[idx].is_nan() {
                        continue;
                    }
                    let x = cx0 + col as f64 * grid.cell_x;
                    let l1 = ((pb.y - pc.y) * (x - pc.x) + (pc.x - pb.x) * (y - pc.y)) / det;
                    let l2 = ((pc.y - pa.y) * (x - pc.x) + (pa.x - pc.x) * (y - pc.y)) / det;
                    let l3 = 1.0 - l1 - l2;
                    if l1 >= eps && l2 >= eps && l3 >= eps {
                        grid.values[idx] = l1 * za + l2 * zb + l3 * zc;
                        set += 1;
                    }
                }
            }
        }
        set
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn ground(x: f64, y: f64, z: f64) -> LidarPoint {
        LidarPoint {
            x,
            y,
            z,
            class: class::GROUND,
            return_number: 1,
            number_of_returns: 1,
        }
    }

    fn smooth(x: f64, y: f64) -> f64 {
        let (u, v) = (x - 85_000.0, y - 447_000.0);
        1.0 + 0.02 * u - 0.01 * v + 0.8 * (u / 15.0).sin() * (v / 20.0).cos()
    }

    #[test]
    fn dtm_from_points_reproduces_a_smooth_surface_within_centimetres() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pts: Vec<LidarPoint> = (0..40_000)
            .map(|_| {
                let x = 85_000.0 + rng.random_range(0.0..100.0);
                let y = 447_000.0 + rng.random_range(0.0..100.0);
                ground(x, y, smooth(x, y))
            })
            .collect();
        // Non-ground points on a "building" must not lift the DTM.
        pts.extend((0..500).map(|i| LidarPoint {
            class: class::BUILDING,
            ..ground(
                85_040.0 + (i % 20) as f64,
                447_040.0 + (i / 20) as f64,
                30.0,
            )
        }));
        let dtm = dtm_from_points(&pts, 0.5, &DtmOptions::default()).unwrap();
        assert_eq!((dtm.origin_x, dtm.origin_y), (85_000.0, 447_100.0));
        assert_eq!((dtm.width, dtm.height), (200, 200));
        let (mut sum, mut n) = (0.0, 0usize);
        for row in 0..dtm.height {
            for col in 0..dtm.width {
                if let Some(z) = dtm.get(col, row) {
                    let x = dtm.origin_x + (col as f64 + 0.5) * 0.5;
                    let y = dtm.origin_y - (row as f64 + 0.5) * 0.5;
                    sum += (z - smooth(x, y)).powi(2);
                    n += 1;
                }
            }
        }
        let rmse = (sum / n as f64).sqrt();
        assert!(rmse < 0.02, "rmse {rmse}");
        // Only cells outside the hull of random points near the border may be empty.
        assert!(n > 39_000, "{n} cells filled");
    }

    #[test]
    fn dtm_from_points_bridges_gaps_and_extends_outside_the_hull() {
        // A tilted plane sampled on a ring of points around an empty square.
        let plane = |x: f64, y: f64| 2.0 + 0.1 * x + 0.05 * y;
        let mut pts = Vec::new();
        for i in 0..=20 {
            for j in 0..=20 {
                let (x, y) = (i as f64, j as f64);
                let inside = (5..=15).contains(&i) && (5..=15).contains(&j);
                if !inside {
                    pts.push(ground(x, y, plane(x, y)));
                }
            }
        }
        let opts = DtmOptions {
            extent: Some(Extent {
                min_x: -3.0,
                min_y: -3.0,
                max_x: 22.9,
                max_y: 22.9,
            }),
            outside_hull: OutsideHull::Extend,
        };
        let dtm = dtm_from_points(&pts, 1.0, &opts).unwrap();
        assert_eq!(dtm.nodata, None);
        assert!(dtm.values.iter().all(|v| v.is_finite()));
        // Inside the hull (including the gap) the plane is exact.
        for row in 0..dtm.height {
            for col in 0..dtm.width {
                let x = dtm.origin_x + col as f64 + 0.5;
                let y = dtm.origin_y - row as f64 - 0.5;
                if (0.0..=20.0).contains(&x) && (0.0..=20.0).contains(&y) {
                    let z = dtm.get(col, row).unwrap();
                    assert!((z - plane(x, y)).abs() < 1e-9, "({x}, {y}): {z}");
                }
            }
        }
        let no_extend = dtm_from_points(
            &pts,
            1.0,
            &DtmOptions {
                outside_hull: OutsideHull::Nodata,
                ..opts
            },
        )
        .unwrap();
        assert_eq!(no_extend.nodata, Some(NODATA));
        assert_eq!(no_extend.get(0, 0), None);
    }

    #[test]
    fn dtm_from_points_rejects_too_few_and_collinear_points() {
        let e = dtm_from_points(&[ground(0.0, 0.0, 1.0)], 1.0, &DtmOptions::default()).unwrap_err();
        assert!(
            e.to_string().contains("1 ground points, need at least 3"),
            "{e}"
        );
        let line: Vec<_> = (0..10)
            .map(|i| ground(i as f64, 2.0 * i as f64, 0.0))
            .collect();
        let e = dtm_from_points(&line, 1.0, &DtmOptions::default()).unwrap_err();
        assert!(e.to_string().contains("collinear"), "{e}");
        assert!(dtm_from_points(&line, 0.0, &DtmOptions::default()).is_err());
    }
}
