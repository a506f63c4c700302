//! Filling nodata cells of a DTM grid, so that bilinear sampling has four corners
//! everywhere, and the count of what was filled, so that a building can record it.
//!
//! Holes are filled from ground points when given (their TIN, where it covers the hole),
//! then from valid neighbours, ring by ring from the hole's edge inwards: each ring's cells
//! take the distance-weighted mean of their already valid 8-neighbours. The result is
//! deterministic (each ring reads only the state before it).

use super::neighbours::fill_from_neighbours;
use super::tin::Tin;
use super::TerrainError;
use crate::geom::{class, LidarPoint, Raster};

/// How many cells of a grid had no data and how each was filled.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FillReport {
    /// Cells in the grid.
    pub cells: usize,
    /// Cells filled from the TIN of ground points.
    pub from_points: usize,
    /// Cells filled from their neighbours.
    pub from_neighbours: usize,
}

impl FillReport {
    /// All filled cells.
    pub fn filled(&self) -> usize {
        self.from_points + self.from_neighbours
    }
}

/// Fills every nodata (or NaN) cell of `grid`: first from the TIN of the ground-class
/// points in `ground_points` where it covers the cell centre, then from neighbours.
/// Afterwards every cell holds a height and `grid.nodata` is `None`.
///
/// # Errors
/// [`TerrainError::NoData`] when no cell has data and the points fill none either.
pub fn fill_nodata(
    grid: &mut Raster,
    ground_points: Option<&[LidarPoint]>,
) -> Result<FillReport, TerrainError> {
    if let Some(nd) = grid.nodata {
        for v in &mut grid.values {
            if *v == nd {
                *v = f64::NAN;
            }
        }
    }
    grid.nodata = None;
    let mut report = FillReport {
        cells: grid.values.len(),
        ..FillReport::default()
    };
    let missing = grid.values.iter().filter(|v| v.is_nan()).count();
    if missing == 0 {
        return Ok(report);
    }
    if let Some(points) = ground_points {
        let ground: Vec<[f64; 3]> = points
            .iter()
            .filter(|p| p.class == class::GROUND)
            .map(|p| [p.x, p.y, p.z])
            .collect();
        // Too few or collinear points simply fill nothing; the neighbours still do.
        if let Ok(tin) = Tin::new(ground) {
            report.from_points = tin.rasterise(grid);
        }
    }
    if report.from_points == missing {
        return Ok(report);
    }
    if grid.values.iter().all(|v| v.is_nan()) {
        return Err(TerrainError::NoData);
    }
    report.from_neighbours = fill_across(grid) + fill_from_neighbours(grid);
    Ok(report)
}

/// Fills NaN cells by linear interpolation across the hole: a TIN of the valid cells
/// that border a NaN cell (8-neighbourhood), rasterised into the NaN cells inside it.
/// Exact on planes, so a hole on a hillside takes the slope, not the mean of its rim.
/// Returns how many cells it set; cells outside the rim's hull stay NaN.
fn fill_across(grid: &mut Raster) -> usize {
    let (w, h) = (grid.width, grid.height);
    if w == 0 || h == 0 || grid.values.len() != w * h {
        return 0;
    }
    let nan = |c: usize, r: usize| grid.values[r * w + c].is_nan();
    let mut rim = Vec::new();
    for r in 0..h {
        for c in 0..w {
            if nan(c, r) {
                continue;
            }
            let borders = (r.saturating_sub(1)..(r + 2).min(h))
                .any(|rr| (c.saturating_sub(1)..(c + 2).min(w)).any(|cc| nan(cc, rr)));
            if borders {
                rim.push([
                    grid.origin_x + (c as f64 + 0.5) * grid.cell_x,
                    grid.origin_y - (r as f64 + 0.5) * grid.cell_y,
                    grid.values[r * w + c],
                ]);
            }
        }
    }
    // Too few or collinear rim cells: the neighbour fill does it all.
    match Tin::new(rim) {
        Ok(tin) => tin.rasterise(grid),
        Err(_) => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_grid(w: usize, h: usize) -> Raster {
        Raster {
            origin_x: 0.0,
            origin_y: h as f64,
            cell_x: 1.0,
            cell_y: 1.0,
            width: w,
            height: h,
            nodata: Some(-9999.0),
            values: (0..w * h)
                .map(|i| 10.0 + 0.5 * (i % w) as f64 + 0.25 * (i / w) as f64)
                .collect(),
        }
    }

    #[test]
    fn fill_nodata_fills_a_hole_from_neighbours_and_reports_it() {
        let truth = plane_grid(12, 10);
        let mut g = truth.clone();
        for row in 3..7 {
            for col in 4..8 {
                g.values[row * 12 + col] = -9999.0;
            }
        }
        g.values[0] = f64::NAN;
        let report = fill_nodata(&mut g, None).unwrap();
        assert_eq!(
            report,
            FillReport {
                cells: 120,
                from_points: 0,
                from_neighbours: 17
            }
        );
        assert_eq!(report.filled(), 17);
        assert_eq!(g.nodata, None);
        for (i, (a, b)) in g.values.iter().zip(&truth.values).enumerate() {
            if i == 0 {
                // The corner lies outside the rim's hull: a mean of its neighbours.
                assert!((a - b).abs() < 1.5, "{a} vs {b}");
            } else {
                // Inside, the interpolation across the hole is exact on a plane.
                assert!((a - b).abs() < 1e-9, "cell {i}: {a} vs {b}");
            }
        }
        // Untouched cells keep their values exactly.
        assert_eq!(g.values[12 * 2 + 2], truth.values[12 * 2 + 2]);
    }

    #[test]
    fn fill_nodata_prefers_ground_points_where_they_cover_the_hole() {
        let truth = plane_grid(12, 10);
        let mut g = truth.clone();
        for row in 3..7 {
            for col in 4..8 {
                g.values[row * 12 + col] = f64::NAN;
            }
        }
        let z = |x: f64, y: f64| 10.0 + 0.5 * (x - 0.5) + 0.25 * (10.0 - y - 0.5);
        let pts: Vec<LidarPoint> = [(3.0, 3.0), (9.0, 3.0), (3.0, 8.0), (9.0, 8.0)]
            .iter()
            .map(|&(x, y)| LidarPoint {
                x,
                y,
                z: z(x, y),
                class: class::GROUND,
                return_number: 1,
                number_of_returns: 1,
            })
            .collect();
        let report = fill_nodata(&mut g, Some(&pts)).unwrap();
        assert_eq!((report.from_points, report.from_neighbours), (16, 0));
        for (a, b) in g.values.iter().zip(&truth.values) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn fill_nodata_without_any_data_is_an_error() {
        let mut g = plane_grid(3, 3);
        g.values.iter_mut().for_each(|v| *v = -9999.0);
        assert_eq!(fill_nodata(&mut g, None), Err(TerrainError::NoData));
    }
}
