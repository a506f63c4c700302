//! Cell labelling (stage 5): one roof plane per arrangement cell.
//!
//! Cost of a labelling = data fit + complexity: the data term of cell `c` with plane
//! `p` sums `min(|z - p(x, y)|, cap)` over the points inside `c` (metres); the
//! complexity term charges `lambda * length` for every edge whose two cells take
//! different planes. The binary program (Potts model as an ILP: `x[c][p]` binary, one
//! plane per cell, `y[e][p] >= |x[a][p] - x[b][p]|`) goes to HiGHS with a time limit
//! and a relative gap. Above `max_vars` variables, or when HiGHS fails, the fallback
//! is iterated conditional modes from the best data label (deterministic sweeps in cell
//! order), which also supplies the answer for single-candidate problems.

use std::collections::BTreeMap;

use highs::{HighsModelStatus, RowProblem, Sense};
use rstar::{primitives::GeomWithData, RTree, AABB};

use super::arrangement::PlanarGraph;
use super::planes::RoofPlane;
use super::solid::point_in_ring;

/// Settings of the labelling.
#[derive(Debug, Clone, Copy)]
pub struct SelectConfig {
    pub residual_cap_m: f64,
    /// Cost per metre of boundary between different planes.
    pub lambda: f64,
    pub max_vars: usize,
    pub time_limit_s: f64,
    pub mip_rel_gap: f64,
}

/// How the labels were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    Trivial,
    Highs,
    Greedy,
}

/// Indices of the points inside each cell.
pub fn points_per_cell(graph: &PlanarGraph, pts: &[[f64; 3]]) -> Vec<Vec<usize>> {
    let tree: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        pts.iter()
            .enumerate()
            .map(|(i, p)| GeomWithData::new([p[0], p[1]], i))
            .collect(),
    );
    (0..graph.cells.len())
        .map(|c| {
            let rings = graph.ring_coords(c);
            let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
            for p in rings.iter().flatten() {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            let mut ids: Vec<usize> = tree
                .locate_in_envelope(&AABB::from_corners(lo, hi))
                .filter(|g| rings.iter().filter(|r| point_in_ring(*g.geom(), r)).count() % 2 == 1)
                .map(|g| g.data)
                .collect();
            ids.sort_unstable();
            ids
        })
        .collect()
}

/// Shared boundary length between adjacent cells, as sorted (a, b, length), a < b.
pub fn cell_adjacency(graph: &PlanarGraph) -> Vec<(usize, usize, f64)> {
    let mut he: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for (c, cell) in graph.cells.iter().enumerate() {
        for r in &cell.rings {
            for i in 0..r.len() {
                he.insert((r[i], r[(i + 1) % r.len()]), c);
            }
        }
    }
    let mut adj: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for (&(u, v), &a) in &he {
        if u > v {
            continue;
        }
        if let Some(&b) = he.get(&(v, u)) {
            if a != b {
                let (p, q) = (graph.verts[u], graph.verts[v]);
                *adj.entry((a.min(b), a.max(b))).or_default() += (q[0] - p[0]).hypot(q[1] - p[1]);
            }
        }
    }
    adj.into_iter().map(|((a, b), l)| (a, b, l)).collect()
}

/// Data cost of a plane that would put the cell's roof under the ground: more than any
/// fit (at most the residual cap times the points), finite so that a cell with no other choice still gets a label (and the
/// extrusion reports the fault).
const BELOW_GROUND_COST: f64 = 1e6;

/// Labels every cell with a plane index. `below_ground(c, p)` says whether plane `p`
/// passes under the ground somewhere on cell `c`; such labels cost
/// [`BELOW_GROUND_COST`].
pub fn select(
    graph: &PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    cells_pts: &[Vec<usize>],
    below_ground: &dyn Fn(usize, &RoofPlane) -> bool,
    cfg: &SelectConfig,
) -> (Vec<usize>, Solver) {
    let nc = graph.cells.len();
    let np = planes.len();
    if np <= 1 {
        return (vec![0; nc], Solver::Trivial);
    }
    let data: Vec<Vec<f64>> = cells_pts
        .iter()
        .enumerate()
        .map(|(c, ids)| {
            planes
                .iter()
                .map(|p| {
                    let fit: f64 = ids
                        .iter()
                        .map(|&i| {
                            (pts[i][2] - p.z(pts[i][0], pts[i][1]))
                                .abs()
                                .min(cfg.residual_cap_m)
                        })
                        .sum();
                    if below_ground(c, p) {
                        fit + BELOW_GROUND_COST
                    } else {
                        fit
                    }
                })
                .collect()
        })
        .collect();
    let adj = cell_adjacency(graph);
    let mut nbrs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nc];
    for &(a, b, l) in &adj {
        nbrs[a].push((b, l * cfg.lambda));
        nbrs[b].push((a, l * cfg.lambda));
    }

    // Greedy: best data label, empty cells from their neighbours, then ICM sweeps.
    let mut label: Vec<usize> = (0..nc)
        .map(|c| {
            if cells_pts[c].is_empty() {
                usize::MAX
            } else {
                (0..np)
                    .min_by(|&x, &y| data[c][x].total_cmp(&data[c][y]).then(x.cmp(&y)))
                    .unwrap_or(0)
            }
        })
        .collect();
    for _ in 0..nc {
        let mut changed = false;
        for c in 0..nc {
            if label[c] != usize::MAX {
                continue;
            }
            let mut votes: BTreeMap<usize, f64> = BTreeMap::new();
            for &(b, w) in &nbrs[c] {
                if label[b] != usize::MAX {
                    *votes.entry(label[b]).or_default() += w;
                }
            }
            if let Some((&l, _)) = votes
                .iter()
                .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
            {
                label[c] = l;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    for l in &mut label {
        if *l == usize::MAX {
            *l = 0;
        }
    }
    for _ in 0..30 {
        let mut changed = false;
        for c in 0..nc {
            let cost = |l: usize| {
                data[c][l]
                    + nbrs[c]
                        .iter()
                        .filter(|(b, _)| label[*b] != l)
                        .map(|(_, w)| w)
                        .sum::<f64>()
            };
            let cur = cost(label[c]);
            let mut best = (cur, label[c]);
            for l in 0..np {
                let v = cost(l);
                if v < best.0 - 1e-9 {
                    best = (v, l);
                }
            }
            if best.1 != label[c] {
                label[c] = best.1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }

    // Candidates: planes within reach of each cell's points or the greedy label.
    let cands: Vec<Vec<usize>> = (0..nc)
        .map(|c| {
            let mut v: Vec<usize> = (0..np)
                .filter(|&l| {
                    l == label[c]
                        || (!cells_pts[c].is_empty()
                            && data[c][l]
                                <= data[c][label[c]]
                                    + cfg.residual_cap_m * cells_pts[c].len() as f64 * 0.5)
                })
                .collect();
            for &(b, _) in &nbrs[c] {
                v.push(label[b]);
            }
            v.sort_unstable();
            v.dedup();
            // Labels under the ground stay out of the program (their huge cost would
            // only hurt its numerics), unless the cell has nothing else.
            if v.iter().any(|&l| data[c][l] < BELOW_GROUND_COST) {
                v.retain(|&l| data[c][l] < BELOW_GROUND_COST);
            }
            v
        })
        .collect();
    let nvars: usize = cands.iter().map(|v| v.len()).sum::<usize>() + adj.len() * 2;
    if cands.iter().all(|v| v.len() == 1) || nvars > cfg.max_vars {
        return (label, Solver::Greedy);
    }
    // The LP relaxation is usually integral (always for two planes); only when it is
    // not does the branch-and-bound run.
    match solve_ilp(&data, &cands, &adj, cfg, false) {
        Some((l, true)) => (l, Solver::Highs),
        _ => match solve_ilp(&data, &cands, &adj, cfg, true) {
            Some((l, _)) => (l, Solver::Highs),
            None => (label, Solver::Greedy),
        },
    }
}

fn solve_ilp(
    data: &[Vec<f64>],
    cands: &[Vec<usize>],
    adj: &[(usize, usize, f64)],
    cfg: &SelectConfig,
    integer: bool,
) -> Option<(Vec<usize>, bool)> {
    let mut pb = RowProblem::default();
    // Column indices are kept alongside the handles (HiGHS numbers columns in order).
    let mut x: Vec<BTreeMap<usize, (highs::Col, usize)>> = Vec::with_capacity(cands.len());
    let mut ncols = 0;
    for (c, cs) in cands.iter().enumerate() {
        let mut m = BTreeMap::new();
        for &l in cs {
            let col = pb.add_column_with_integrality(data[c][l], 0.0..=1.0, integer);
            m.insert(l, (col, ncols));
            ncols += 1;
        }
        x.push(m);
    }
    for m in &x {
        let row: Vec<(highs::Col, f64)> = m.values().map(|&(col, _)| (col, 1.0)).collect();
        if row.is_empty() {
            return None;
        }
        pb.add_row(1.0..=1.0, &row);
    }
    for &(a, b, len) in adj {
        let w = cfg.lambda * len / 2.0;
        let mut labels: Vec<usize> = cands[a].iter().chain(cands[b].iter()).copied().collect();
        labels.sort_unstable();
        labels.dedup();
        for l in labels {
            let y = pb.add_column(w, 0.0..=1.0);
            match (x[a].get(&l).map(|v| v.0), x[b].get(&l).map(|v| v.0)) {
                (Some(xa), Some(xb)) => {
                    pb.add_row(0.0.., [(y, 1.0), (xa, -1.0), (xb, 1.0)]);
                    pb.add_row(0.0.., [(y, 1.0), (xa, 1.0), (xb, -1.0)]);
                }
                (Some(xa), None) => {
                    pb.add_row(0.0.., [(y, 1.0), (xa, -1.0)]);
                }
                (None, Some(xb)) => {
                    pb.add_row(0.0.., [(y, 1.0), (xb, -1.0)]);
                }
                (None, None) => {}
            }
        }
    }
    let mut model = pb.optimise(Sense::Minimise);
    model.make_quiet();
    model.set_option("threads", 1);
    model.set_option("time_limit", cfg.time_limit_s);
    if integer {
        model.set_option("mip_rel_gap", cfg.mip_rel_gap);
    }
    model.set_option("random_seed", 0);
    let solved = model.try_solve().ok()?;
    let ok = matches!(
        solved.status(),
        HighsModelStatus::Optimal | HighsModelStatus::ReachedTimeLimit
    );
    if !ok {
        return None;
    }
    let sol = solved.get_solution();
    let cols = sol.columns();
    let mut out = Vec::with_capacity(cands.len());
    let integral = x.iter().flat_map(|m| m.values()).all(|&(_, i)| {
        let v = cols.get(i).copied().unwrap_or(0.5);
        v.min(1.0 - v).abs() < 1e-6
    });
    for m in &x {
        let best = m.iter().max_by(|a, b| {
            let va = cols.get(a.1 .1).copied().unwrap_or(0.0);
            let vb = cols.get(b.1 .1).copied().unwrap_or(0.0);
            va.total_cmp(&vb).then(b.0.cmp(a.0))
        })?;
        out.push(*best.0);
    }
    Some((out, integral))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recon::arrangement::Cell;

    #[test]
    fn a_plane_under_the_ground_is_not_chosen_where_another_fits() {
        // Two unit squares side by side; all points at 5 m; plane 0 fits them exactly
        // but passes under the ground on the right cell, plane 1 is 0.1 m higher.
        let graph = PlanarGraph {
            verts: vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [0.0, 1.0],
            ],
            cells: vec![
                Cell {
                    rings: vec![vec![0, 1, 4, 5]],
                },
                Cell {
                    rings: vec![vec![1, 2, 3, 4]],
                },
            ],
        };
        let pts: Vec<[f64; 3]> = (0..20).map(|i| [0.05 + 0.1 * i as f64, 0.5, 5.0]).collect();
        let cells_pts = points_per_cell(&graph, &pts);
        let planes = [RoofPlane::flat(5.0), RoofPlane::flat(5.1)];
        let cfg = SelectConfig {
            residual_cap_m: 0.6,
            lambda: 0.1,
            max_vars: 6000,
            time_limit_s: 2.0,
            mip_rel_gap: 1e-3,
        };
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (labels, _) = select(&graph, &planes, &pts, &cells_pts, &anywhere, &cfg);
        assert_eq!(labels, vec![0, 0]);
        let right_cell_low = |c: usize, p: &RoofPlane| c == 1 && p.c[2] < 5.05;
        let (labels, _) = select(&graph, &planes, &pts, &cells_pts, &right_cell_low, &cfg);
        assert_eq!(labels, vec![0, 1]);
    }
}
