//! Nodata cells filled from their valid neighbours, ring by ring: the last resort of
//! the DTM fill (`fill`), of the TIN rasterisation (`tin`) and of the ground filter,
//! kept apart so that `fill` and `tin` need not import each other.

use crate::geom::Raster;

/// Fills NaN cells ring by ring from valid ones; returns how many it filled. A grid
/// without any valid cell stays as it is.
pub(crate) fn fill_from_neighbours(grid: &mut Raster) -> usize {
    let (w, h) = (grid.width, grid.height);
    if w == 0 || h == 0 || grid.values.len() != w * h {
        return 0;
    }
    let diag = std::f64::consts::FRAC_1_SQRT_2;
    let neighbours = |idx: usize| {
        let (col, row) = ((idx % w) as isize, (idx / w) as isize);
        [
            (-1, -1, diag),
            (0, -1, 1.0),
            (1, -1, diag),
            (-1, 0, 1.0),
            (1, 0, 1.0),
            (-1, 1, diag),
            (0, 1, 1.0),
            (1, 1, diag),
        ]
        .into_iter()
        .filter_map(move |(dc, dr, wt)| {
            let (c, r) = (col + dc, row + dr);
            (c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h)
                .then(|| (r as usize * w + c as usize, wt))
        })
    };
    let mut ring: Vec<usize> = (0..w * h)
        .filter(|&i| {
            grid.values[i].is_nan() && neighbours(i).any(|(n, _)| !grid.values[n].is_nan())
        })
        .collect();
    let mut queued = vec![false; w * h];
    for &i in &ring {
        queued[i] = true;
    }
    let mut filled = 0;
    let mut values = Vec::new();
    while !ring.is_empty() {
        values.clear();
        for &i in &ring {
            let (mut sum, mut wsum) = (0.0, 0.0);
            for (n, wt) in neighbours(i) {
                let v = grid.values[n];
                if !v.is_nan() {
                    sum += wt * v;
                    wsum += wt;
                }
            }
            values.push(sum / wsum);
        }
        for (&i, &v) in ring.iter().zip(&values) {
            grid.values[i] = v;
        }
        filled += ring.len();
        let mut next = Vec::new();
        for &i in &ring {
            for (n, _) in neighbours(i) {
                if !queued[n] && grid.values[n].is_nan() {
                    queued[n] = true;
                    next.push(n);
                }
            }
        }
        next.sort_unstable();
        ring = next;
    }
    filled
}
