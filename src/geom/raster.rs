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
}
