//! A uniform grid over the xy plane for the point queries of the plane and selection
//! stages: k nearest neighbours (2D or 3D distance) and points in a rectangle.
//!
//! Roof clouds are 2.5D and evenly spread, so a grid with a few points per cell
//! answers a k-nearest query from the 3 x 3 block around the query point most of the
//! time, without the tree descent and priority queue of an R-tree. Neighbours come
//! ordered by distance, ties by index, so the answer depends on the input only.

/// Points per cell the grid aims at.
const POINTS_PER_CELL: f64 = 3.0;

/// Point indices bucketed by xy cell (compressed rows: cell `c` holds
/// `items[start[c]..start[c + 1]]`, in increasing index order).
pub struct PointGrid {
    lo: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    /// The points' coordinates in `items` order, so that a cell's points are read
    /// from one run of memory.
    coords: Vec<[f64; 3]>,
}

impl PointGrid {
    /// Buckets `pts` (only x and y are used). Non-finite coordinates go to the nearest
    /// border cell, so every index is found by the queries.
    pub fn new(pts: &[[f64; 3]]) -> Self {
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in pts {
            for k in 0..2 {
                if p[k].is_finite() {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        if lo[0] > hi[0] || lo[1] > hi[1] {
            lo = [0.0; 2];
            hi = [0.0; 2];
        }
        let (w, h) = ((hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9));
        let n = pts.len().max(1) as f64;
        // Cell size for POINTS_PER_CELL on average over the bounding box; the cell
        // count stays below 4 n + 16 whatever the spread (outliers far away).
        let mut cell = (w * h * POINTS_PER_CELL / n).sqrt().max(1e-6);
        let max_cells = 4.0 * n + 16.0;
        while ((w / cell).floor() + 1.0) * ((h / cell).floor() + 1.0) > max_cells {
            cell *= 1.5;
        }
        let nx = (w / cell) as usize + 1;
        let ny = (h / cell) as usize + 1;
        let mut grid = PointGrid {
            lo,
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: vec![0; pts.len()],
            coords: Vec::new(),
        };
        let cells: Vec<usize> = pts.iter().map(|p| grid.cell_of(p[0], p[1])).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill: Vec<u32> = grid.start[..nx * ny].to_vec();
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid.coords = grid.items.iter().map(|&i| pts[i as usize]).collect();
        grid
    }

    fn coord(&self, v: f64, k: usize, n: usize) -> usize {
        let t = ((v - self.lo[k]) / self.cell).floor();
        if t.is_nan() || t < 0.0 {
            0
        } else {
            (t as usize).min(n - 1)
        }
    }

    fn cell_of(&self, x: f64, y: f64) -> usize {
        self.coord(y, 1, self.ny) * self.nx + self.coord(x, 0, self.nx)
    }

    fn bucket(&self, ix: usize, iy: usize) -> &[u32] {
        let c = iy * self.nx + ix;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Indices of the points whose cell meets the rectangle `lo..hi` (a superset of
    /// the points inside it), in no particular order.
    pub fn cells_meeting(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let (x0, x1) = (self.coord(lo[0], 0, self.nx), self.coord(hi[0], 0, self.nx));
        let (y0, y1) = (self.coord(lo[1], 1, self.ny), self.coord(hi[1], 1, self.ny));
        (y0..=y1).flat_map(move |iy| {
            (x0..=x1).flat_map(move |ix| self.bucket(ix, iy).iter().map(|&i| i as usize))
        })
    }

    /// The `k` nearest other points to point `i`, nearest first (ties by index), by xy
    /// distance (`use_z` false) or 3D distance (`use_z` true), into `out`.
    pub fn knn_into(
        &self,
        pts: &[[f64; 3]],
        i: usize,
        k: usize,
        use_z: bool,
        best: &mut Vec<(f64, usize)>,
        out: &mut Vec<usize>,
    ) {
        best.clear();
        out.clear();
        if k == 0 {
            return;
        }
        let q = pts[i];
        let (cx, cy) = (self.coord(q[0], 0, self.nx), self.coord(q[1], 1, self.ny));
        let max_ring = self.nx.max(self.ny);
        for r in 0..=max_ring {
            let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(self.nx - 1));
            let (y0, y1) = (cy.saturating_sub(r), (cy + r).min(self.ny - 1));
            for iy in y0..=y1 {
                let on_edge_row = iy + r == cy || iy == cy + r;
                // Cells of ring r only: the full rows at its top and bottom, the two
                // end cells of the rows in between.
                let mut visit = |ix: usize| {
                    // A cell farther than the k-th candidate holds nothing better.
                    if best.len() == k {
                        let x_lo = self.lo[0] + ix as f64 * self.cell;
                        let y_lo = self.lo[1] + iy as f64 * self.cell;
                        let gx = (x_lo - q[0]).max(q[0] - x_lo - self.cell).max(0.0);
                        let gy = (y_lo - q[1]).max(q[1] - y_lo - self.cell).max(0.0);
                        if gx * gx + gy * gy > best[k - 1].0 {
                            return;
                        }
                    }
                    let c = iy * self.nx + ix;
                    let (s, e) = (self.start[c] as usize, self.start[c + 1] as usize);
                    for (&j, p) in self.items[s..e].iter().zip(&self.coords[s..e]) {
                        let j = j as usize;
                        if j == i {
                            continue;
                        }
                        let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
                        let mut d2 = dx * dx + dy * dy;
                        if use_z {
                            let dz = p[2] - q[2];
                            d2 += dz * dz;
                        }
                        if !d2.is_finite() {
                            continue;
                        }
                        push_bounded(best, k, (d2, j));
                    }
                };
                if on_edge_row {
                    for ix in x0..=x1 {
                        visit(ix);
                    }
                } else {
                    if cx >= r {
                        visit(cx - r);
                    }
                    if r > 0 && cx + r < self.nx {
                        visit(cx + r);
                    }
                }
            }
            if best.len() == k {
                // Every point outside the (2r + 1)^2 block is at least this far in xy
                // (and so in 3D).
                let bx = (q[0] - (self.lo[0] + (cx as f64 - r as f64) * self.cell))
                    .min(self.lo[0] + (cx + r + 1) as f64 * self.cell - q[0]);
                let by = (q[1] - (self.lo[1] + (cy as f64 - r as f64) * self.cell))
                    .min(self.lo[1] + (cy + r + 1) as f64 * self.cell - q[1]);
                let bound = bx.min(by).max(0.0);
                if best[k - 1].0 < bound * bound {
                    break;
                }
            }
        }
        out.extend(best.iter().map(|&(_, j)| j));
    }
}

/// Inserts `cand` into the sorted `best` (by distance, then index), keeping at most `k`.
fn push_bounded(best: &mut Vec<(f64, usize)>, k: usize, cand: (f64, usize)) {
    let less = |a: &(f64, usize), b: &(f64, usize)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    if best.len() == k {
        match best.last() {
            Some(last) if less(&cand, last) => {
                best.pop();
            }
            _ => return,
        }
    }
    // Insertion by shifting: k is about ten, and a call to `Vec::insert` (a memmove)
    // cost more than the few moves.
    best.push(cand);
    let mut at = best.len() - 1;
    while at > 0 && less(&cand, &best[at - 1]) {
        best[at] = best[at - 1];
        at -= 1;
    }
    best[at] = cand;
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(pts: &[[f64; 3]], i: usize, k: usize, use_z: bool) -> Vec<usize> {
        let mut all: Vec<(f64, usize)> = (0..pts.len())
            .filter(|&j| j != i)
            .map(|j| {
                let d = [
                    pts[j][0] - pts[i][0],
                    pts[j][1] - pts[i][1],
                    pts[j][2] - pts[i][2],
                ];
                let d2 = d[0] * d[0] + d[1] * d[1] + if use_z { d[2] * d[2] } else { 0.0 };
                (d2, j)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        all.into_iter().take(k).map(|(_, j)| j).collect()
    }

    #[test]
    fn knn_matches_brute_force_with_ties_clusters_and_outliers() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut pts: Vec<[f64; 3]> = (0..400)
            .map(|_| {
                [
                    rng.random::<f64>() * 20.0,
                    rng.random::<f64>() * 10.0,
                    rng.random::<f64>() * 3.0,
                ]
            })
            .collect();
        // A regular lattice (exact ties), a dense cluster, duplicates, a far outlier
        // and a wall (same xy, many heights).
        for i in 0..10 {
            for j in 0..10 {
                pts.push([30.0 + i as f64 * 0.5, j as f64 * 0.5, 1.0]);
            }
        }
        for _ in 0..50 {
            pts.push([5.0 + rng.random::<f64>() * 0.01, 5.0, 2.0]);
        }
        pts.push(pts[3]);
        pts.push([500.0, -300.0, 0.0]);
        for h in 0..20 {
            pts.push([10.0, 2.0, h as f64 * 0.1]);
        }
        let grid = PointGrid::new(&pts);
        let (mut best, mut out) = (Vec::new(), Vec::new());
        for use_z in [false, true] {
            for k in [1, 10, 30] {
                for i in 0..pts.len() {
                    grid.knn_into(&pts, i, k, use_z, &mut best, &mut out);
                    assert_eq!(out, brute(&pts, i, k, use_z), "point {i} k {k} z {use_z}");
                }
            }
        }
    }

    #[test]
    fn fewer_points_than_k_gives_all_others() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let grid = PointGrid::new(&pts);
        let (mut best, mut out) = (Vec::new(), Vec::new());
        grid.knn_into(&pts, 0, 10, true, &mut best, &mut out);
        assert_eq!(out, vec![1, 2]);
    }
}
