//! Cell labelling (stage 5): one label per arrangement cell, a roof plane or "no
//! roof" (an open yard or passage the footprint does not have as a hole).
//!
//! Cost of a labelling = data fit + complexity + roof preference, in metres of
//! residual (point counts times metres):
//! - roof plane `p` on cell `c`: `sum min(|z - p(x, y)|, cap)` over the roof points
//!   in `c`, plus `cap` per ground point in `c` (under a roof the scanner sees no
//!   ground, so a ground return is as wrong as the worst roof residual);
//! - "no roof" on `c`: `cap` per roof point in `c`, plus the roof preference
//!   `cost_per_m2 * area(c)` (City3D's roof preference). A cell without any
//!   return (a data gap: glass, water, dark roofing) therefore stays roofed, and a
//!   cell goes open only where its ground returns outnumber its roof returns by the
//!   preference's share of the density;
//! - complexity: `lambda * length` for every edge whose two cells take different
//!   labels, roof/no-roof boundaries included (PolyFit's term).
//!
//! The binary program (Potts model as an ILP: `x[c][l]` binary, one label per cell,
//! `y[e][l] >= |x[a][l] - x[b][l]|`) over each cell's candidate labels is solved by
//! parts, to the same optimum: labels no optimum can use are dropped (costing more
//! than the cell's cheapest label plus every edge they could save), cells left with one
//! candidate are fixed and their edges become label costs of their neighbours, and each
//! connected part of the other cells is searched exactly (depth first, bounded, the ICM
//! labelling as the incumbent). Only a part that search cannot settle within a node
//! budget goes to HiGHS (the LP relaxation, then branch-and-bound if it is fractional)
//! with a time limit and a relative gap. Above `max_vars` variables in the whole
//! program, or when HiGHS fails, the fallback is iterated
//! conditional modes from the best data label (deterministic sweeps in cell order),
//! which also supplies the answer for single-candidate problems. The no-roof label
//! is one more label in both.
//!
//! Noise guard: the open cells form regions (edge-connected); a region smaller than
//! `min_area_m2`, narrower than `min_width_m` (twice its area over its perimeter, the
//! width of a long strip) or with fewer ground points than `min_points` and
//! `min_points_per_m2` times its area is not believed: its cells lose the no-roof
//! label and the labelling is solved again. Where no roof is not offered, ground
//! points are not counted at all (they would cost every plane the same), so such a
//! labelling is the labelling of roof planes alone.

use std::collections::BTreeMap;

use highs::{HighsModelStatus, RowProblem, Sense};

use super::arrangement::PlanarGraph;
use super::grid::PointGrid;
use super::planes::RoofPlane;
use crate::geom::predicates::point_in_ring;

/// Settings of the labelling.
#[derive(Debug, Clone, Copy)]
pub struct SelectConfig {
    pub residual_cap_m: f64,
    /// Cost per metre of boundary between different labels.
    pub lambda: f64,
    pub max_vars: usize,
    pub time_limit_s: f64,
    pub mip_rel_gap: f64,
    /// The no-roof label and its guard; `None` offers roof planes only.
    pub open: Option<OpenConfig>,
}

/// Cost and noise guard of the no-roof label.
#[derive(Debug, Clone, Copy)]
pub struct OpenConfig {
    /// Roof preference: cost of a cell without roof per m2 of cell.
    pub cost_per_m2: f64,
    /// Smallest believable open region, m2.
    pub min_area_m2: f64,
    /// Narrowest believable open region (twice area over perimeter), m.
    pub min_width_m: f64,
    /// Fewest ground points in an open region, and per m2 of it.
    pub min_points: usize,
    pub min_points_per_m2: f64,
}

/// How the labels were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    Trivial,
    /// The binary program, by parts (searched, or by HiGHS where the search gives up).
    Highs,
    Greedy,
}

/// Indices of the points inside each cell, in increasing order.
pub fn points_per_cell(graph: &PlanarGraph, pts: &[[f64; 3]]) -> Vec<Vec<usize>> {
    let grid = PointGrid::new(pts);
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
            let mut ids: Vec<usize> = grid
                .cells_meeting(lo, hi)
                .filter(|&i| {
                    let q = [pts[i][0], pts[i][1]];
                    (0..2).all(|k| q[k] >= lo[k] && q[k] <= hi[k])
                        && rings.iter().filter(|r| point_in_ring(q, r)).count() % 2 == 1
                })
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
/// extrusion reports the fault). No roof costs as much on a cell the guard took it
/// from.
const BELOW_GROUND_COST: f64 = 1e6;

/// Labels every cell: `Some(plane index)` or `None` for no roof (only offered when
/// `cfg.open` is set). `ground_per_cell[c]` counts the ground points in cell `c`.
/// `below_ground(c, p)` says whether plane `p` passes under the ground somewhere on
/// cell `c`; such labels cost [`BELOW_GROUND_COST`].
pub fn select(
    graph: &PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    cells_pts: &[Vec<usize>],
    ground_per_cell: &[usize],
    below_ground: &dyn Fn(usize, &RoofPlane) -> bool,
    cfg: &SelectConfig,
) -> (Vec<Option<usize>>, Solver) {
    let nc = graph.cells.len();
    let mut open_allowed = vec![cfg.open.is_some(); nc];
    let adj = cell_adjacency(graph);
    // Each pass either keeps every open region or takes the label from at least one
    // region's cells, so this ends; the bound only caps the work.
    for _ in 0..8 {
        let (labels, how) = label_cells(
            graph,
            planes,
            pts,
            cells_pts,
            ground_per_cell,
            &open_allowed,
            &adj,
            below_ground,
            cfg,
        );
        let np = planes.len();
        let rejected = match &cfg.open {
            Some(open) => unbelievable_open_cells(graph, &adj, &labels, np, ground_per_cell, open),
            None => Vec::new(),
        };
        if rejected.is_empty() {
            let out = labels.iter().map(|&l| (l < np).then_some(l)).collect();
            return (out, how);
        }
        for c in rejected {
            open_allowed[c] = false;
        }
    }
    let (labels, how) = label_cells(
        graph,
        planes,
        pts,
        cells_pts,
        ground_per_cell,
        &vec![false; nc],
        &adj,
        below_ground,
        cfg,
    );
    (labels.into_iter().map(Some).collect(), how)
}

/// The cells of open regions (label `open_label`) that fail the noise guard.
fn unbelievable_open_cells(
    graph: &PlanarGraph,
    adj: &[(usize, usize, f64)],
    labels: &[usize],
    open_label: usize,
    ground_per_cell: &[usize],
    cfg: &OpenConfig,
) -> Vec<usize> {
    let nc = graph.cells.len();
    let is_open = |c: usize| labels[c] == open_label;
    let mut region = vec![usize::MAX; nc];
    let mut nbrs: Vec<Vec<usize>> = vec![Vec::new(); nc];
    for &(a, b, _) in adj {
        if is_open(a) && is_open(b) {
            nbrs[a].push(b);
            nbrs[b].push(a);
        }
    }
    let mut regions: Vec<Vec<usize>> = Vec::new();
    for c in 0..nc {
        if !is_open(c) || region[c] != usize::MAX {
            continue;
        }
        let id = regions.len();
        let mut members = vec![c];
        region[c] = id;
        let mut i = 0;
        while i < members.len() {
            for &d in &nbrs[members[i]] {
                if region[d] == usize::MAX {
                    region[d] = id;
                    members.push(d);
                }
            }
            i += 1;
        }
        regions.push(members);
    }
    let mut out = Vec::new();
    for (id, members) in regions.iter().enumerate() {
        let area: f64 = members.iter().map(|&c| graph.cell_area(c)).sum();
        let rim: f64 = members
            .iter()
            .map(|&c| cell_perimeter(graph, c))
            .sum::<f64>()
            - 2.0
                * adj
                    .iter()
                    .filter(|(a, b, _)| region[*a] == id && region[*b] == id)
                    .map(|(_, _, l)| l)
                    .sum::<f64>();
        let ground: usize = members.iter().map(|&c| ground_per_cell[c]).sum();
        let needed = (cfg.min_points as f64).max(cfg.min_points_per_m2 * area);
        let believable = area >= cfg.min_area_m2
            && 2.0 * area >= cfg.min_width_m * rim
            && ground as f64 >= needed;
        if !believable {
            out.extend_from_slice(members);
        }
    }
    out.sort_unstable();
    out
}

fn cell_perimeter(graph: &PlanarGraph, c: usize) -> f64 {
    graph
        .ring_coords(c)
        .iter()
        .map(|r| {
            (0..r.len())
                .map(|i| {
                    let (a, b) = (r[i], r[(i + 1) % r.len()]);
                    (b[0] - a[0]).hypot(b[1] - a[1])
                })
                .sum::<f64>()
        })
        .sum()
}

/// One labelling: labels `0..planes.len()` are the planes, `planes.len()` is no roof
/// (allowed on the cells where `open_allowed` holds).
#[allow(clippy::too_many_arguments)]
fn label_cells(
    graph: &PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    cells_pts: &[Vec<usize>],
    ground_per_cell: &[usize],
    open_allowed: &[bool],
    adj: &[(usize, usize, f64)],
    below_ground: &dyn Fn(usize, &RoofPlane) -> bool,
    cfg: &SelectConfig,
) -> (Vec<usize>, Solver) {
    let nc = graph.cells.len();
    let np = planes.len();
    let open_cost_per_m2 = match cfg.open {
        Some(o) if open_allowed.iter().any(|&a| a) => Some(o.cost_per_m2),
        _ => None,
    };
    let nl = np + usize::from(open_cost_per_m2.is_some());
    if nl <= 1 {
        return (vec![0; nc], Solver::Trivial);
    }
    let cap = cfg.residual_cap_m;
    // Ground evidence counts only where no roof is a choice: elsewhere it would add
    // the same to every label (and make a cell without roof points look observed).
    let ground_in = |c: usize| {
        if open_cost_per_m2.is_some() && open_allowed[c] {
            ground_per_cell[c]
        } else {
            0
        }
    };
    let data: Vec<Vec<f64>> = cells_pts
        .iter()
        .enumerate()
        .map(|(c, ids)| {
            let ground = cap * ground_in(c) as f64;
            let mut row: Vec<f64> = planes
                .iter()
                .map(|p| {
                    let fit: f64 = ids
                        .iter()
                        .map(|&i| (pts[i][2] - p.z(pts[i][0], pts[i][1])).abs().min(cap))
                        .sum();
                    if below_ground(c, p) {
                        fit + ground + BELOW_GROUND_COST
                    } else {
                        fit + ground
                    }
                })
                .collect();
            if let Some(per_m2) = open_cost_per_m2 {
                row.push(if open_allowed[c] {
                    cap * ids.len() as f64 + per_m2 * graph.cell_area(c)
                } else {
                    BELOW_GROUND_COST
                });
            }
            row
        })
        .collect();
    let evidence = |c: usize| cells_pts[c].len() + ground_in(c);
    let mut nbrs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nc];
    for &(a, b, l) in adj {
        nbrs[a].push((b, l * cfg.lambda));
        nbrs[b].push((a, l * cfg.lambda));
    }

    // Greedy: best data label, empty cells from their neighbours, then ICM sweeps.
    let mut label: Vec<usize> = (0..nc)
        .map(|c| {
            if evidence(c) == 0 {
                usize::MAX
            } else {
                (0..nl)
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
                if label[b] != usize::MAX && (label[b] < np || open_allowed[c]) {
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
    icm(&data, &nbrs, &mut label);

    // Candidates: labels within reach of each cell's evidence or the greedy label.
    let cands = candidates(&data, &nbrs, &label, &evidence, cfg.residual_cap_m);
    let nvars: usize = cands.iter().map(|v| v.len()).sum::<usize>() + adj.len() * 2;
    if cands.iter().all(|v| v.len() == 1) || nvars > cfg.max_vars {
        return (label, Solver::Greedy);
    }
    match solve_program(&data, cands, &nbrs, &label, cfg, SEARCH_NODES) {
        Some(l) => (l, Solver::Highs),
        None => (label, Solver::Greedy),
    }
}

/// Iterated conditional modes: each cell in turn takes the label of least data plus
/// boundary cost given its neighbours', until no cell changes (at most 30 sweeps).
fn icm(data: &[Vec<f64>], nbrs: &[Vec<(usize, f64)>], label: &mut [usize]) {
    let (nc, nl) = (data.len(), data.first().map_or(0, Vec::len));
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
            for l in 0..nl {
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
}

/// The labels the program considers per cell: the greedy label, those within half the
/// cap per point of the cell's best fit, and the neighbours' labels; labels under the
/// ground (or a forbidden no-roof) only when the cell has nothing else.
fn candidates(
    data: &[Vec<f64>],
    nbrs: &[Vec<(usize, f64)>],
    label: &[usize],
    evidence: &dyn Fn(usize) -> usize,
    residual_cap_m: f64,
) -> Vec<Vec<usize>> {
    let (nc, nl) = (data.len(), data.first().map_or(0, Vec::len));
    (0..nc)
        .map(|c| {
            let mut v: Vec<usize> = (0..nl)
                .filter(|&l| {
                    l == label[c]
                        || (evidence(c) > 0
                            && data[c][l]
                                <= data[c][label[c]] + residual_cap_m * evidence(c) as f64 * 0.5)
                })
                .collect();
            for &(b, _) in &nbrs[c] {
                v.push(label[b]);
            }
            v.sort_unstable();
            v.dedup();
            // Labels under the ground (or a forbidden no-roof) stay out of the
            // program (their huge cost would only hurt its numerics), unless the cell
            // has nothing else.
            if v.iter().any(|&l| data[c][l] < BELOW_GROUND_COST) {
                v.retain(|&l| data[c][l] < BELOW_GROUND_COST);
            }
            v
        })
        .collect()
}

/// Node budget of the exact search on one part of the program; a part it cannot settle
/// within it goes to HiGHS. Counted in nodes, not time, so the outcome is deterministic.
const SEARCH_NODES: usize = 20_000;

/// Largest part the exact search tries (its recursion goes one level per cell).
const SEARCH_CELLS: usize = 256;

/// The program restricted to one connected part of the cells that still have a choice:
/// the cells with a single candidate are fixed, their edges to the part became costs of
/// the part's labels.
struct Part {
    /// Cell indices in the whole labelling.
    cells: Vec<usize>,
    /// Candidate labels per cell of the part (sorted).
    cands: Vec<Vec<usize>>,
    /// Cost per candidate: data cost plus `lambda * length` of the edges to fixed cells
    /// of another label.
    cost: Vec<Vec<f64>>,
    /// Edges inside the part, as (a, b, lambda * length) in part indices.
    edges: Vec<(usize, usize, f64)>,
}

/// Whether `v` improves on `best` by more than rounding (sums of the same terms in
/// another order differ in the last bits); ties keep the incumbent.
fn improves(v: f64, best: f64) -> bool {
    !best.is_finite() || v < best - 1e-9 * best.abs().max(1.0)
}

/// The minimum of the binary program over `cands` (data costs `data`, boundary weights
/// `lambda * length` in `nbrs`), by parts: labels no optimum can use are dropped, the
/// cells left with one candidate are fixed, and every connected part of the others is
/// solved on its own (its optimum does not depend on the other parts once the fixed
/// cells are costs). A part is searched exactly (depth first, bounded, `start` as the
/// incumbent), and only when that takes more than `nodes` nodes goes to HiGHS: the LP
/// relaxation, and the branch-and-bound when the LP optimum is fractional. `None` when
/// HiGHS fails on a part.
fn solve_program(
    data: &[Vec<f64>],
    mut cands: Vec<Vec<usize>>,
    nbrs: &[Vec<(usize, f64)>],
    start: &[usize],
    cfg: &SelectConfig,
    nodes: usize,
) -> Option<Vec<usize>> {
    if cands.iter().any(Vec::is_empty) {
        return None;
    }
    prune_dominated(data, &mut cands, nbrs);
    let mut out: Vec<usize> = cands.iter().map(|v| v[0]).collect();
    for part in parts(data, &cands, nbrs) {
        let labels = match branch_and_bound(&part, start, nodes) {
            Some(l) => l,
            None => match solve_ilp(&part, cfg, false) {
                Some((l, true)) => l,
                _ => solve_ilp(&part, cfg, true)?.0,
            },
        };
        for (&c, l) in part.cells.iter().zip(labels) {
            out[c] = l;
        }
    }
    Some(out)
}

/// Drops labels no optimum uses, until none goes. Label `l` on cell `c` loses to the
/// cell's cheapest label `m` (data plus the edges to fixed cells) when it costs more
/// than `m` plus the weight of the edges to free neighbours that could take `l`: moving
/// `c` from `l` to `m` cuts at most those edges, so it would lower the cost.
fn prune_dominated(data: &[Vec<f64>], cands: &mut [Vec<usize>], nbrs: &[Vec<(usize, f64)>]) {
    loop {
        let mut changed = false;
        for c in 0..cands.len() {
            if cands[c].len() < 2 {
                continue;
            }
            let mut cost: Vec<f64> = cands[c].iter().map(|&l| data[c][l]).collect();
            let mut reach = vec![0.0; cost.len()];
            for &(b, w) in &nbrs[c] {
                let fixed = (cands[b].len() == 1).then(|| cands[b][0]);
                for (k, &l) in cands[c].iter().enumerate() {
                    match fixed {
                        Some(f) if f != l => cost[k] += w,
                        Some(_) => {}
                        None if cands[b].binary_search(&l).is_ok() => reach[k] += w,
                        None => {}
                    }
                }
            }
            let best = cost.iter().copied().fold(f64::INFINITY, f64::min);
            let keep: Vec<usize> = cands[c]
                .iter()
                .zip(cost.iter().zip(&reach))
                .filter(|(_, (&v, &r))| !improves(best + r, v))
                .map(|(&l, _)| l)
                .collect();
            if keep.len() < cands[c].len() {
                cands[c] = keep;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// The connected parts of the cells with more than one candidate, in cell order.
fn parts(data: &[Vec<f64>], cands: &[Vec<usize>], nbrs: &[Vec<(usize, f64)>]) -> Vec<Part> {
    let nc = cands.len();
    let free = |c: usize| cands[c].len() > 1;
    let mut local = vec![usize::MAX; nc];
    let mut out = Vec::new();
    for s in 0..nc {
        if !free(s) || local[s] != usize::MAX {
            continue;
        }
        let mut cells = vec![s];
        local[s] = 0;
        let mut i = 0;
        while i < cells.len() {
            for &(b, _) in &nbrs[cells[i]] {
                if free(b) && local[b] == usize::MAX {
                    local[b] = cells.len();
                    cells.push(b);
                }
            }
            i += 1;
        }
        let mut cost = Vec::with_capacity(cells.len());
        let mut edges = Vec::new();
        for (i, &c) in cells.iter().enumerate() {
            let mut row: Vec<f64> = cands[c].iter().map(|&l| data[c][l]).collect();
            for &(b, w) in &nbrs[c] {
                if free(b) {
                    if local[b] > i {
                        edges.push((i, local[b], w));
                    }
                } else {
                    for (k, &l) in cands[c].iter().enumerate() {
                        if l != cands[b][0] {
                            row[k] += w;
                        }
                    }
                }
            }
            cost.push(row);
        }
        let part_cands = cells.iter().map(|&c| cands[c].clone()).collect();
        out.push(Part {
            cells,
            cands: part_cands,
            cost,
            edges,
        });
    }
    out
}

/// The exact optimum of a part by depth-first branch and bound: cells in breadth-first
/// order (each meets its placed neighbours' edges early), the cheaper labels first, a
/// branch cut when its cost so far plus every later cell's cheapest label cannot beat
/// the incumbent (`start` where all its labels are candidates). `None` when that takes
/// more than `nodes` nodes.
fn branch_and_bound(part: &Part, start: &[usize], nodes: usize) -> Option<Vec<usize>> {
    let n = part.cells.len();
    if n > SEARCH_CELLS {
        return None;
    }
    let mut nbrs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for &(a, b, w) in &part.edges {
        nbrs[a].push((b, w));
        nbrs[b].push((a, w));
    }
    let mut order = vec![0];
    let mut pos = vec![usize::MAX; n];
    pos[0] = 0;
    let mut i = 0;
    while i < order.len() {
        for &(b, _) in &nbrs[order[i]] {
            if pos[b] == usize::MAX {
                pos[b] = order.len();
                order.push(b);
            }
        }
        i += 1;
    }
    let prev: Vec<Vec<(usize, f64)>> = order
        .iter()
        .enumerate()
        .map(|(t, &i)| {
            nbrs[i]
                .iter()
                .filter(|(b, _)| pos[*b] < t)
                .map(|&(b, w)| (pos[b], w))
                .collect()
        })
        .collect();
    let mut suffix = vec![0.0; n + 1];
    for t in (0..n).rev() {
        let cheapest = part.cost[order[t]]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        suffix[t] = suffix[t + 1] + cheapest;
    }
    let mut search = Search {
        cands: order.iter().map(|&i| part.cands[i].as_slice()).collect(),
        cost: order.iter().map(|&i| part.cost[i].as_slice()).collect(),
        prev,
        suffix,
        chosen: vec![0; n],
        best: f64::INFINITY,
        best_chosen: Vec::new(),
        nodes: 0,
        budget: nodes,
    };
    let incumbent: Option<Vec<usize>> = order
        .iter()
        .map(|&i| part.cands[i].binary_search(&start[part.cells[i]]).ok())
        .collect();
    if let Some(ks) = incumbent {
        let labels: Vec<usize> = ks
            .iter()
            .enumerate()
            .map(|(t, &k)| search.cands[t][k])
            .collect();
        search.best = ks
            .iter()
            .enumerate()
            .map(|(t, &k)| search.step_cost(t, &labels, k))
            .sum();
        search.best_chosen = labels;
    }
    if !search.descend(0, 0.0) {
        return None;
    }
    let mut out = vec![0; n];
    for (t, &i) in order.iter().enumerate() {
        out[i] = search.best_chosen[t];
    }
    Some(out)
}

/// State of [`branch_and_bound`], cells in search order.
struct Search<'a> {
    cands: Vec<&'a [usize]>,
    cost: Vec<&'a [f64]>,
    /// Edges to cells earlier in the order: (position, weight).
    prev: Vec<Vec<(usize, f64)>>,
    /// Sum of the cheapest label costs from each position on.
    suffix: Vec<f64>,
    chosen: Vec<usize>,
    best: f64,
    best_chosen: Vec<usize>,
    nodes: usize,
    budget: usize,
}

impl Search<'_> {
    /// Cost that candidate `k` at position `t` adds, given `labels` at earlier positions.
    fn step_cost(&self, t: usize, labels: &[usize], k: usize) -> f64 {
        let l = self.cands[t][k];
        self.cost[t][k]
            + self.prev[t]
                .iter()
                .filter(|(s, _)| labels[*s] != l)
                .map(|(_, w)| w)
                .sum::<f64>()
    }

    /// Tries every completion of positions `t..` after a cost of `so_far`; false when
    /// the node budget ran out.
    fn descend(&mut self, t: usize, so_far: f64) -> bool {
        if t == self.chosen.len() {
            // The bound let only improving completions down here.
            self.best = so_far;
            self.best_chosen.clone_from(&self.chosen);
            return true;
        }
        self.nodes += 1;
        if self.nodes > self.budget {
            return false;
        }
        let mut options: Vec<(f64, usize)> = (0..self.cands[t].len())
            .map(|k| (self.step_cost(t, &self.chosen, k), self.cands[t][k]))
            .collect();
        options.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (add, l) in options {
            if !improves(so_far + add + self.suffix[t + 1], self.best) {
                break;
            }
            self.chosen[t] = l;
            if !self.descend(t + 1, so_far + add) {
                return false;
            }
        }
        true
    }
}

/// One part as a binary program for HiGHS (`integer` false: its LP relaxation). The
/// labels and whether the solution was integral.
fn solve_ilp(part: &Part, cfg: &SelectConfig, integer: bool) -> Option<(Vec<usize>, bool)> {
    let mut pb = RowProblem::default();
    // Column indices are kept alongside the handles (HiGHS numbers columns in order).
    let mut x: Vec<BTreeMap<usize, (highs::Col, usize)>> = Vec::with_capacity(part.cands.len());
    let mut ncols = 0;
    for (cs, costs) in part.cands.iter().zip(&part.cost) {
        let mut m = BTreeMap::new();
        for (&l, &cost) in cs.iter().zip(costs) {
            let col = pb.add_column_with_integrality(cost, 0.0..=1.0, integer);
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
    for &(a, b, weight) in &part.edges {
        let w = weight / 2.0;
        let mut labels: Vec<usize> = part.cands[a]
            .iter()
            .chain(part.cands[b].iter())
            .copied()
            .collect();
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
    let mut out = Vec::with_capacity(part.cands.len());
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

    /// Two unit squares side by side, sharing the edge x = 1.
    fn two_unit_squares() -> PlanarGraph {
        PlanarGraph {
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
        }
    }

    #[test]
    fn a_plane_under_the_ground_is_not_chosen_where_another_fits() {
        // Two unit squares side by side; all points at 5 m; plane 0 fits them exactly
        // but passes under the ground on the right cell, plane 1 is 0.1 m higher.
        let graph = two_unit_squares();
        let pts: Vec<[f64; 3]> = (0..20).map(|i| [0.05 + 0.1 * i as f64, 0.5, 5.0]).collect();
        let cells_pts = points_per_cell(&graph, &pts);
        let planes = [RoofPlane::flat(5.0), RoofPlane::flat(5.1)];
        let cfg = SelectConfig {
            residual_cap_m: 0.6,
            lambda: 0.1,
            max_vars: 6000,
            time_limit_s: 2.0,
            mip_rel_gap: 1e-3,
            open: None,
        };
        let anywhere = |_: usize, _: &RoofPlane| false;
        let no_ground = [0, 0];
        let (labels, _) = select(
            &graph, &planes, &pts, &cells_pts, &no_ground, &anywhere, &cfg,
        );
        assert_eq!(labels, vec![Some(0), Some(0)]);
        let right_cell_low = |c: usize, p: &RoofPlane| c == 1 && p.c[2] < 5.05;
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells_pts,
            &no_ground,
            &right_cell_low,
            &cfg,
        );
        assert_eq!(labels, vec![Some(0), Some(1)]);
    }

    /// A 3 x 1 strip of 4 m x 4 m cells.
    fn strip() -> PlanarGraph {
        let xs = [0.0, 4.0, 8.0, 12.0];
        let mut verts: Vec<[f64; 2]> = xs.iter().map(|&x| [x, 0.0]).collect();
        verts.extend(xs.iter().rev().map(|&x| [x, 4.0]));
        // bottom 0..3 left to right, top 4..7 right to left
        PlanarGraph {
            verts,
            cells: (0..3)
                .map(|i| Cell {
                    rings: vec![vec![i, i + 1, 6 - i, 7 - i]],
                })
                .collect(),
        }
    }

    fn open_cfg() -> SelectConfig {
        SelectConfig {
            residual_cap_m: 0.6,
            lambda: 0.06 * 8.0,
            max_vars: 6000,
            time_limit_s: 2.0,
            mip_rel_gap: 1e-3,
            open: Some(OpenConfig {
                cost_per_m2: 0.4 * 0.6 * 8.0,
                min_area_m2: 4.0,
                min_width_m: 1.0,
                min_points: 5,
                min_points_per_m2: 0.4 * 8.0,
            }),
        }
    }

    /// Roof points at 8 per m2 and 6 m in the cells `roofed`, none elsewhere.
    fn roof_points(graph: &PlanarGraph, roofed: &[usize]) -> (Vec<[f64; 3]>, Vec<Vec<usize>>) {
        let mut pts = Vec::new();
        for &c in roofed {
            let x0 = graph.verts[c][0];
            for i in 0..11 {
                for j in 0..11 {
                    pts.push([x0 + 0.2 + 0.36 * i as f64, 0.2 + 0.36 * j as f64, 6.0]);
                }
            }
        }
        let cells = points_per_cell(graph, &pts);
        (pts, cells)
    }

    #[test]
    fn a_cell_full_of_ground_points_has_no_roof_and_an_empty_cell_keeps_its_roof() {
        let graph = strip();
        let planes = [RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (pts, cells) = roof_points(&graph, &[0, 2]);
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &[0, 128, 0],
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![Some(0), None, Some(0)]);
        // No returns at all in the middle: a data gap, roofed.
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &[0, 0, 0],
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![Some(0); 3]);
        // A few stray ground returns among the roof points: roofed.
        let (pts, cells) = roof_points(&graph, &[0, 1, 2]);
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &[0, 6, 0],
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![Some(0); 3]);
    }

    #[test]
    fn an_empty_cell_between_open_cells_keeps_its_roof_by_the_roof_preference() {
        let graph = strip();
        let planes = [RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (pts, cells) = roof_points(&graph, &[]);
        let ground = [128, 0, 128];
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &ground,
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![None, Some(0), None]);
        // Without the preference the walls decide, and the gap goes open too.
        let mut free = open_cfg();
        if let Some(o) = free.open.as_mut() {
            o.cost_per_m2 = 0.0;
        }
        let (labels, _) = select(&graph, &planes, &pts, &cells, &ground, &anywhere, &free);
        assert_eq!(labels, vec![None; 3]);
    }

    #[test]
    fn an_open_region_failing_the_guard_is_roofed() {
        let graph = strip();
        let planes = [RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (pts, cells) = roof_points(&graph, &[0, 2]);
        // 80 ground points on 16 m2 win the cost (48 against 30.7 + 3.8 of walls).
        let ground = [0, 80, 0];
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &ground,
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![Some(0), None, Some(0)]);
        let guarded = |f: &dyn Fn(&mut OpenConfig)| {
            let mut cfg = open_cfg();
            if let Some(o) = cfg.open.as_mut() {
                f(o);
            }
            select(&graph, &planes, &pts, &cells, &ground, &anywhere, &cfg).0
        };
        assert_eq!(guarded(&|o| o.min_points_per_m2 = 6.0), vec![Some(0); 3]);
        assert_eq!(guarded(&|o| o.min_area_m2 = 20.0), vec![Some(0); 3]);
        assert_eq!(guarded(&|o| o.min_width_m = 2.5), vec![Some(0); 3]);
        assert_eq!(
            guarded(&|o| o.min_width_m = 1.9),
            vec![Some(0), None, Some(0)]
        );
    }

    #[test]
    fn the_open_guard_measures_a_region_by_its_area_and_its_outer_rim() {
        // cargo mutants: the region's rim taken with the shared edge added or divided
        // instead of taken off twice, and cell perimeters walked to the wrong next
        // vertex, survived every test; on the 4 m cells of the strip they move the
        // width 2 x area / rim by a few per cent, so the guard is tried at its edge.
        let graph = strip();
        let adj = cell_adjacency(&graph);
        let open = 1; // one plane, so label 1 is no roof
        let guard = |labels: &[usize], ground: &[usize], min_width_m: f64| {
            let mut cfg = open_cfg();
            let o = cfg.open.as_mut().expect("open_cfg allows open cells");
            o.min_width_m = min_width_m;
            unbelievable_open_cells(&graph, &adj, labels, open, ground, o)
        };
        let none = Vec::<usize>::new();
        // Cells 1 and 2 open: one region of 32 m2 inside a rim of 24 m (their shared
        // edge is not rim), 2.667 m wide.
        let (labels, ground) = ([0, open, open], [0, 200, 200]);
        assert_eq!(guard(&labels, &ground, 2.66), none);
        assert_eq!(guard(&labels, &ground, 2.67), vec![1, 2]);
        // Cell 1 alone: 16 m2 inside 16 m, exactly 2 m wide.
        let (labels, ground) = ([0, open, 0], [0, 200, 0]);
        assert_eq!(guard(&labels, &ground, 2.0), none);
        assert_eq!(guard(&labels, &ground, 2.01), vec![1]);
    }

    #[test]
    fn ground_returns_outweigh_a_roof_at_the_cap_each() {
        // cargo mutants: the cap added to the ground count instead of multiplying it
        // survived; 80 ground points decided the other tests either way. A roofed
        // cell with n ground returns costs 0.6 n; open costs 1.92 per m2 (30.72 on
        // 16 m2) plus the walls it adds (3.8): open from 58 returns on.
        let graph = strip();
        let planes = [RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (pts, cells) = roof_points(&graph, &[0, 2]);
        let labels = |n: usize| {
            select(
                &graph,
                &planes,
                &pts,
                &cells,
                &[0, n, 0],
                &anywhere,
                &open_cfg(),
            )
            .0
        };
        assert_eq!(labels(60), vec![Some(0), None, Some(0)]);
        assert_eq!(labels(55), vec![Some(0); 3]);
    }

    #[test]
    fn candidates_are_the_labels_within_half_the_cap_per_point_and_the_neighbours() {
        // Cell 0: 4 points, best fit 0; half the cap per point is 4 * 0.25 = 1.0, so
        // label 1 (1.0) is in, label 2 (1.5) only as the neighbour's label, label 3
        // (under the ground) never. Cell 1 has no points: its label and cell 0's.
        let data = vec![
            vec![0.0, 1.0, 1.5, BELOW_GROUND_COST],
            vec![0.0, 0.0, 0.0, BELOW_GROUND_COST],
            vec![BELOW_GROUND_COST; 4],
        ];
        let nbrs = vec![vec![(1, 1.0)], vec![(0, 1.0), (2, 1.0)], vec![(1, 1.0)]];
        let points = [4, 0, 3];
        let evidence = |c: usize| points[c];
        let cands = candidates(&data, &nbrs, &[0, 2, 3], &evidence, 0.5);
        assert_eq!(cands[0], vec![0, 1, 2]);
        assert_eq!(cands[1], vec![0, 2]);
        // A cell whose every label is under the ground keeps them: it has nothing else.
        assert_eq!(cands[2], vec![0, 1, 2, 3]);
        let cands = candidates(&data, &nbrs, &[0, 0, 3], &evidence, 0.5);
        assert_eq!(cands[0], vec![0, 1]);
        assert_eq!(cands[1], vec![0]);
    }

    #[test]
    fn an_optimal_start_is_proved_optimal_in_one_node() {
        // Nine cells, each cheapest at label 0: the bound (cost so far plus the
        // cheapest label of every later cell) equals the start's cost at the root, so
        // the search ends there. Without the bound it would need hundreds of nodes.
        let graph = grid(3, 3);
        let edges: Vec<(usize, usize, f64)> = cell_adjacency(&graph)
            .into_iter()
            .map(|(a, b, l)| (a, b, 0.1 * l))
            .collect();
        let part = Part {
            cells: (0..9).collect(),
            cands: vec![vec![0, 1, 2]; 9],
            cost: vec![vec![1.0, 1.6, 1.8]; 9],
            edges,
        };
        assert_eq!(branch_and_bound(&part, &[0; 9], 1), Some(vec![0; 9]));
        // From a worse start the search needs more than one node, and finds the same.
        assert_eq!(branch_and_bound(&part, &[1; 9], 1), None);
        assert_eq!(
            branch_and_bound(&part, &[1; 9], SEARCH_NODES),
            Some(vec![0; 9])
        );
    }

    #[test]
    fn the_greedy_labelling_gives_each_cell_the_plane_its_points_fit() {
        // Three cells, all points on the 6 m plane; the 6.1 m plane is cheaper for no
        // cell. With strong boundaries a labelling that starts anywhere else cannot
        // move one cell at a time; the greedy start is already right, and it is the
        // answer when the program is over its size limit (max_vars 0).
        let graph = strip();
        let planes = [RoofPlane::flat(6.1), RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (pts, cells) = roof_points(&graph, &[0, 1, 2]);
        let mut cfg = open_cfg();
        cfg.open = None;
        cfg.lambda = 10.0;
        for max_vars in [0, 6000] {
            cfg.max_vars = max_vars;
            let (labels, how) = select(&graph, &planes, &pts, &cells, &[0; 3], &anywhere, &cfg);
            assert_eq!(labels, vec![Some(1); 3], "max_vars {max_vars}");
            if max_vars == 0 {
                assert_eq!(how, Solver::Greedy);
            }
        }
    }

    #[test]
    fn a_cell_of_ground_and_stray_returns_has_no_roof() {
        // The middle cell holds 80 ground points and 100 returns 3 m under the roof
        // (a tree, a pergola): each return costs the cap under a roof and without
        // one, so the ground decides (48 against 30.7 and the walls), not their count.
        let graph = strip();
        let planes = [RoofPlane::flat(6.0)];
        let anywhere = |_: usize, _: &RoofPlane| false;
        let (mut pts, _) = roof_points(&graph, &[0, 2]);
        for i in 0..10 {
            for j in 0..10 {
                pts.push([4.2 + 0.36 * i as f64, 0.2 + 0.36 * j as f64, 3.0]);
            }
        }
        let cells = points_per_cell(&graph, &pts);
        assert_eq!(cells[1].len(), 100);
        let (labels, _) = select(
            &graph,
            &planes,
            &pts,
            &cells,
            &[0, 80, 0],
            &anywhere,
            &open_cfg(),
        );
        assert_eq!(labels, vec![Some(0), None, Some(0)]);
    }

    #[test]
    fn adjacent_cells_share_their_edge_length_once() {
        // Two unit squares side by side: one shared edge of 1 m, seen from both cells
        // (cargo mutants: counting it from both sides doubled every boundary cost).
        let graph = two_unit_squares();
        assert_eq!(cell_adjacency(&graph), vec![(0, 1, 1.0)]);
    }

    /// The square [0, 2] x [1, 3] cut along its diagonal from (2, 1) to (0, 3): two
    /// triangles (three-sided cells, and no edge on an axis through the origin).
    fn two_triangles() -> PlanarGraph {
        PlanarGraph {
            verts: vec![[0.0, 1.0], [2.0, 1.0], [0.0, 3.0], [2.0, 3.0]],
            cells: vec![
                Cell {
                    rings: vec![vec![0, 1, 2]],
                },
                Cell {
                    rings: vec![vec![1, 3, 2]],
                },
            ],
        }
    }

    #[test]
    fn a_point_in_a_cells_box_but_outside_the_cell_is_not_its_point() {
        // (cargo mutants: keeping every point of the bounding box survived this
        // module's tests, whose cells were rectangles; only whole buildings caught it.)
        let graph = two_triangles();
        let pts = [[0.5, 1.5, 4.0], [1.5, 2.5, 4.0]];
        assert_eq!(points_per_cell(&graph, &pts), vec![vec![0], vec![1]]);
    }

    #[test]
    fn three_sided_cells_share_their_diagonal_at_its_length() {
        // (cargo mutants: walking the rings backwards and a length summed where it
        // should be differenced survived on squares.)
        let adj = cell_adjacency(&two_triangles());
        assert_eq!(adj.len(), 1, "{adj:?}");
        let (a, b, length) = adj[0];
        assert_eq!((a, b), (0, 1));
        assert!((length - 8f64.sqrt()).abs() < 1e-12, "{length}");
    }

    /// A grid of `nx` x `ny` cells, columns and rows of uneven widths.
    fn grid(nx: usize, ny: usize) -> PlanarGraph {
        let at = |i: usize| i as f64 + 0.3 * ((i * 7) % 3) as f64;
        let mut verts = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                verts.push([at(i), at(j)]);
            }
        }
        let v = |i: usize, j: usize| j * (nx + 1) + i;
        let mut cells = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                cells.push(Cell {
                    rings: vec![vec![v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)]],
                });
            }
        }
        PlanarGraph { verts, cells }
    }

    /// Deterministic numbers in [0, 1) (a linear congruential generator).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Data costs and candidate sets on a grid: about a third of the cells with one
    /// candidate, the others with two to all labels, costs close enough for the
    /// boundaries to matter.
    fn random_program(
        graph: &PlanarGraph,
        nl: usize,
        seed: u64,
    ) -> (Vec<Vec<f64>>, Vec<Vec<usize>>) {
        let mut rng = Lcg(seed);
        let nc = graph.cells.len();
        let data: Vec<Vec<f64>> = (0..nc)
            .map(|_| (0..nl).map(|_| 3.0 * rng.next()).collect())
            .collect();
        let cands = (0..nc)
            .map(|_| {
                let first = (rng.next() * nl as f64) as usize;
                if rng.next() < 0.3 {
                    return vec![first];
                }
                (0..nl)
                    .filter(|&l| l == first || rng.next() < 0.6)
                    .collect()
            })
            .collect();
        (data, cands)
    }

    fn labelling_cost(
        data: &[Vec<f64>],
        adj: &[(usize, usize, f64)],
        lambda: f64,
        labels: &[usize],
    ) -> f64 {
        let fit: f64 = labels.iter().enumerate().map(|(c, &l)| data[c][l]).sum();
        let cut: f64 = adj
            .iter()
            .filter(|(a, b, _)| labels[*a] != labels[*b])
            .map(|(_, _, len)| lambda * len)
            .sum();
        fit + cut
    }

    #[test]
    fn the_program_solved_by_parts_has_the_cost_of_the_whole_program() {
        let cfg = SelectConfig {
            residual_cap_m: 1.0,
            lambda: 0.9,
            max_vars: usize::MAX,
            time_limit_s: 60.0,
            mip_rel_gap: 0.0,
            open: None,
        };
        let mut parts_seen = 0;
        for (k, &(nx, ny, nl)) in [(3, 3, 3), (5, 4, 4), (6, 6, 4), (8, 5, 6)]
            .iter()
            .enumerate()
        {
            let graph = grid(nx, ny);
            let adj = cell_adjacency(&graph);
            let nc = graph.cells.len();
            let mut nbrs: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nc];
            for &(a, b, l) in &adj {
                nbrs[a].push((b, l * cfg.lambda));
                nbrs[b].push((a, l * cfg.lambda));
            }
            for seed in 0..6 {
                let (data, cands) = random_program(&graph, nl, 1000 * k as u64 + seed);
                let whole = Part {
                    cells: (0..nc).collect(),
                    cands: cands.clone(),
                    cost: (0..nc)
                        .map(|c| cands[c].iter().map(|&l| data[c][l]).collect())
                        .collect(),
                    edges: adj
                        .iter()
                        .map(|&(a, b, l)| (a, b, l * cfg.lambda))
                        .collect(),
                };
                let (plain, _) =
                    solve_ilp(&whole, &cfg, true).expect("HiGHS solves the whole program");
                let optimum = labelling_cost(&data, &adj, cfg.lambda, &plain);
                let start: Vec<usize> = cands.iter().map(|v| v[0]).collect();
                // Searched where the budget allows, and every part through HiGHS.
                for nodes in [SEARCH_NODES, 0] {
                    let labels = solve_program(&data, cands.clone(), &nbrs, &start, &cfg, nodes)
                        .expect("every part solves");
                    for (c, l) in labels.iter().enumerate() {
                        assert!(
                            cands[c].contains(l),
                            "cell {c} got label {l} outside its candidates"
                        );
                    }
                    let cost = labelling_cost(&data, &adj, cfg.lambda, &labels);
                    assert!(
                        (cost - optimum).abs() < 1e-6,
                        "{nx}x{ny}, {nl} labels, seed {seed}, nodes {nodes}: {cost} against the whole program's {optimum}"
                    );
                }
                let mut pruned = cands.clone();
                prune_dominated(&data, &mut pruned, &nbrs);
                parts_seen += parts(&data, &pruned, &nbrs).len();
            }
        }
        // The instances do split (the test would not see a wrong split otherwise).
        assert!(parts_seen > 24, "only {parts_seen} parts");
    }
}
