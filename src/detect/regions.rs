//! Building points grouped into connected regions, and the point spacing.

use rustc_hash::FxHashMap;

use crate::geom::union_find::UnionFind;

/// A cell of a square grid, as (column, row) from the origin.
pub(crate) type Cell = (i64, i64);

/// The cell of `(x, y)` in a grid of `size` metres anchored at the origin.
pub(crate) fn cell_of(x: f64, y: f64, size: f64) -> Cell {
    ((x / size).floor() as i64, (y / size).floor() as i64)
}

/// The mean point spacing of `xy`, metres: `1 / sqrt(density)`, the density taken over
/// the 1 m cells whose four neighbours hold points too, so that the half-empty cells
/// along every outline do not lower it. `None` without such an interior cell (fewer
/// than a few m2 of points), when no density can be told.
pub(crate) fn estimate_spacing(xy: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let mut counts: FxHashMap<Cell, u32> = FxHashMap::default();
    for (x, y) in xy {
        *counts.entry(cell_of(x, y, 1.0)).or_default() += 1;
    }
    let (mut points, mut cells) = (0u64, 0u64);
    for (&(i, j), &n) in &counts {
        let interior = [(i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)]
            .iter()
            .all(|c| counts.contains_key(c));
        if interior {
            points += u64::from(n);
            cells += 1;
        }
    }
    (cells > 0).then(|| (cells as f64 / points as f64).sqrt())
}

/// The points of `idx` (indices into `points`) grouped into connected regions: points
/// share a region when their cells of `cell_m` metres touch by an edge (4-connected),
/// so a gap of more than two cells separates buildings. With `split_height_m`, two
/// touching cells join only when their highest points differ by at most that much:
/// a party wall between a house and a block a storey higher parts them, while a
/// pitched roof, whose neighbouring cells differ by the slope times the cell size,
/// stays whole. Regions come in a deterministic order (by their lowest cell).
pub(crate) fn regions(
    points: &[[f64; 3]],
    idx: &[usize],
    cell_m: f64,
    split_height_m: Option<f64>,
) -> Vec<Vec<usize>> {
    let mut number: FxHashMap<Cell, usize> = FxHashMap::default();
    let mut cells: Vec<Cell> = Vec::new();
    let mut top: Vec<f64> = Vec::new();
    let mut cell_of_point = Vec::with_capacity(idx.len());
    for &i in idx {
        let [x, y, z] = points[i];
        let c = cell_of(x, y, cell_m);
        let k = *number.entry(c).or_insert_with(|| {
            cells.push(c);
            top.push(f64::NEG_INFINITY);
            cells.len() - 1
        });
        top[k] = top[k].max(z);
        cell_of_point.push(k);
    }
    let mut uf = UnionFind::new(cells.len());
    for (k, &(i, j)) in cells.iter().enumerate() {
        for n in [(i + 1, j), (i, j + 1)] {
            if let Some(&m) = number.get(&n) {
                if split_height_m.is_none_or(|h| (top[k] - top[m]).abs() <= h) {
                    uf.union(k, m);
                }
            }
        }
    }
    // Regions numbered by their lowest cell, so the order does not depend on the hash.
    let mut root_cell: FxHashMap<usize, Cell> = FxHashMap::default();
    for (k, &c) in cells.iter().enumerate() {
        let r = uf.find(k);
        let e = root_cell.entry(r).or_insert(c);
        *e = (*e).min(c);
    }
    let mut roots: Vec<(Cell, usize)> = root_cell.into_iter().map(|(r, c)| (c, r)).collect();
    roots.sort_unstable();
    let slot: FxHashMap<usize, usize> = roots
        .iter()
        .enumerate()
        .map(|(s, &(_, r))| (r, s))
        .collect();
    let mut out = vec![Vec::new(); roots.len()];
    for (&i, &k) in idx.iter().zip(&cell_of_point) {
        let r = uf.find(k);
        out[slot[&r]].push(i);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_a_regular_grid() {
        let xy = (0..400).map(|k| (f64::from(k % 20) * 0.5, f64::from(k / 20) * 0.5));
        let s = estimate_spacing(xy).expect("interior cells");
        assert!((s - 0.5).abs() < 1e-9, "{s}");
    }

    #[test]
    fn height_jump_splits_touching_blocks() {
        let mut pts = Vec::new();
        for i in 0..40 {
            for j in 0..20 {
                let x = f64::from(i) * 0.5;
                let z = if x < 10.0 { 6.0 } else { 12.0 };
                pts.push([x, f64::from(j) * 0.5, z]);
            }
        }
        let idx: Vec<usize> = (0..pts.len()).collect();
        assert_eq!(regions(&pts, &idx, 1.0, None).len(), 1);
        assert_eq!(regions(&pts, &idx, 1.0, Some(3.0)).len(), 2);
    }
}
