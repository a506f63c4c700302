//! A north-up raster grid of f64 values, the in-memory form of a DTM tile or mosaic.

/// A north-up grid: row 0 is the northern edge, values are row-major.
///
/// Cell `(col, row)` covers `x in [origin_x + col*cell_x, origin_x + (col+1)*cell_x)` and
/// `y in (origin_y - (row+1)*cell_y, origin_y - row*cell_y]`; its value is the height at
/// the cell centre (GDAL's and PostGIS's "area" convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// x of the upper-left corner of the upper-left cell.
    pub origin_x: f64,
    /// y of the upper-left corner of the upper-left cell.
    pub origin_y: f64,
    /// Cell width in CRS units, > 0.
    pub cell_x: f64,
    /// Cell height in CRS units, > 0 (rows run southwards).
    pub cell_y: f64,
    pub width: usize,
    pub height: usize,
    /// Cells equal to this value (or NaN) have no data.
    pub nodata: Option<f64>,
    /// `width * height` values, row-major from the top row.
    pub values: Vec<f64>,
}

impl Raster {
    /// The value of cell `(col, row)`, `None` outside the grid or where there is no data.
    pub fn get(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.width || row >= self.height {
            return None;
        }
        let v = self.values[row * self.width + col];
        if v.is_nan() || self.nodata == Some(v) {
            None
        } else {
            Some(v)
        }
    }

    /// The cells that touch the box `min`-`max` grown by `margin` (CRS units) on every
    /// side, as a grid of their own on the same lattice (its origin moves by whole
    /// cells); `None` when the grown box misses the grid.
    ///
    /// ```
    /// use tetto::geom::Raster;
    /// let r = Raster {
    ///     origin_x: 0.0, origin_y: 10.0, cell_x: 1.0, cell_y: 1.0,
    ///     width: 10, height: 10, nodata: None, values: (0..100).map(f64::from).collect(),
    /// };
    /// let w = r.window([2.5, 2.5], [3.5, 4.5], 0.0).unwrap();
    /// // columns 2..4 (x 2-4), rows 5..8 (y 5 down to 2)
    /// assert_eq!((w.width, w.height, w.origin_x, w.origin_y), (2, 3, 2.0, 5.0));
    /// assert_eq!(w.get(0, 0), r.get(2, 5));
    /// assert!(r.window([20.0, 0.0], [21.0, 1.0], 5.0).is_none());
    /// ```
    pub fn window(&self, min: [f64; 2], max: [f64; 2], margin: f64) -> Option<Raster> {
        if self.width.checked_mul(self.height) != Some(self.values.len()) {
            // Not a grid: whoever checks tiles says so (`DtmMosaic`).
            return Some(self.clone());
        }
        let span = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
            let (a, b) = (lo.floor().max(0.0), hi.ceil().min(n as f64));
            (a.is_finite() && b.is_finite() && a < b).then_some((a as usize, b as usize))
        };
        let (c0, c1) = span(
            (min[0] - margin - self.origin_x) / self.cell_x,
            (max[0] + margin - self.origin_x) / self.cell_x,
            self.width,
        )?;
        let (r0, r1) = span(
            (self.origin_y - max[1] - margin) / self.cell_y,
            (self.origin_y - min[1] + margin) / self.cell_y,
            self.height,
        )?;
        let (width, height) = (c1 - c0, r1 - r0);
        let mut values = Vec::with_capacity(width * height);
        for r in r0..r1 {
            values.extend_from_slice(&self.values[r * self.width + c0..r * self.width + c1]);
        }
        Some(Raster {
            origin_x: self.origin_x + c0 as f64 * self.cell_x,
            origin_y: self.origin_y - r0 as f64 * self.cell_y,
            width,
            height,
            values,
            ..*self
        })
    }
}
