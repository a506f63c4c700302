//! The exact terrain of a synthetic town and the DTM raster that samples it.

use crate::geom::Raster;

/// Height of the terrain at the town origin, metres (roughly NAP for a Dutch town).
pub const TERRAIN_BASE_M: f64 = 1.0;

/// The shape of the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TerrainKind {
    /// Level at [`TERRAIN_BASE_M`].
    Flat,
    /// A plane rising by `grade` (metres per metre, clamped to +-0.15) towards
    /// `direction_deg` (counter-clockwise from east).
    Slope { grade: f64, direction_deg: f64 },
    /// Smooth hills: two crossed sine waves, `amplitude_m` at most above or below the
    /// base, repeating every `wavelength_m` or so.
    Undulating { amplitude_m: f64, wavelength_m: f64 },
}

impl Default for TerrainKind {
    /// Gentle hills: +-0.6 m over about 250 m.
    fn default() -> Self {
        TerrainKind::Undulating {
            amplitude_m: 0.6,
            wavelength_m: 250.0,
        }
    }
}

/// The terrain function of a town: a [`TerrainKind`] placed at the town origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terrain {
    pub kind: TerrainKind,
    pub origin: (f64, f64),
}

impl Terrain {
    /// The exact terrain height at `(x, y)`.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.origin.0, y - self.origin.1);
        match self.kind {
            TerrainKind::Flat => TERRAIN_BASE_M,
            TerrainKind::Slope {
                grade,
                direction_deg,
            } => {
                let d = direction_deg.to_radians();
                TERRAIN_BASE_M + grade * (dx * d.cos() + dy * d.sin())
            }
            TerrainKind::Undulating {
                amplitude_m,
                wavelength_m,
            } => {
                let k = std::f64::consts::TAU / wavelength_m;
                TERRAIN_BASE_M
                    + amplitude_m
                        * (0.6 * (k * dx + 0.3).sin() * (k * dy / 1.37).cos()
                            + 0.4 * (k * (dx + 0.5 * dy) / 0.61 + 1.1).sin())
            }
        }
    }

    /// A north-up raster over `extent` (`[xmin, ymin, xmax, ymax]`) whose cells sit on
    /// a grid of `cell_m` anchored at the town origin, each cell holding the exact
    /// terrain height at its centre.
    pub fn raster(&self, extent: [f64; 4], cell_m: f64) -> Raster {
        let grid = DtmGrid::new(self.origin, extent, cell_m);
        let mut values = Vec::with_capacity(grid.width * grid.height);
        for row in 0..grid.height {
            let y = grid.origin_y - (row as f64 + 0.5) * cell_m;
            for col in 0..grid.width {
                let x = grid.origin_x + (col as f64 + 0.5) * cell_m;
                values.push(self.height(x, y));
            }
        }
        Raster {
            origin_x: grid.origin_x,
            origin_y: grid.origin_y,
            cell_x: cell_m,
            cell_y: cell_m,
            width: grid.width,
            height: grid.height,
            nodata: None,
            values,
        }
    }
}

/// The cell grid a DTM over an extent uses (shared by the whole-town raster and tiles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DtmGrid {
    pub origin_x: f64,
    pub origin_y: f64,
    pub width: usize,
    pub height: usize,
}

impl DtmGrid {
    pub fn new(origin: (f64, f64), extent: [f64; 4], cell_m: f64) -> Self {
        let col0 = ((extent[0] - origin.0) / cell_m).floor();
        let col1 = ((extent[2] - origin.0) / cell_m).ceil();
        let row_top = ((extent[3] - origin.1) / cell_m).ceil();
        let row_bottom = ((extent[1] - origin.1) / cell_m).floor();
        DtmGrid {
            origin_x: origin.0 + col0 * cell_m,
            origin_y: origin.1 + row_top * cell_m,
            width: (col1 - col0).max(1.0) as usize,
            height: (row_top - row_bottom).max(1.0) as usize,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raster_samples_the_terrain_at_cell_centres() {
        let t = Terrain {
            kind: TerrainKind::Slope {
                grade: 0.05,
                direction_deg: 30.0,
            },
            origin: (85000.0, 447000.0),
        };
        let r = t.raster([85000.2, 447000.1, 85010.0, 447004.9], 0.5);
        assert_eq!((r.origin_x, r.origin_y), (85000.0, 447005.0));
        assert_eq!((r.width, r.height), (20, 10));
        let v = r.get(3, 2).unwrap();
        assert!((v - t.height(85001.75, 447003.75)).abs() < 1e-12);
    }

    #[test]
    fn undulating_terrain_stays_within_its_amplitude() {
        let t = Terrain {
            kind: TerrainKind::default(),
            origin: (0.0, 0.0),
        };
        let r = t.raster([0.0, 0.0, 500.0, 500.0], 5.0);
        let (lo, hi) = r
            .values
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo >= TERRAIN_BASE_M - 0.6 && hi <= TERRAIN_BASE_M + 0.6);
        assert!(hi - lo > 0.5, "terrain is not flat: {lo}..{hi}");
    }
}
