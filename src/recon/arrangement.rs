//! The arrangement (stage 4): the footprint cut into cells by the roof lines, as a
//! planar graph whose cells share vertices and edges.
//!
//! Cutting is a binary space partition: lines in order of importance, each splits every
//! current cell it runs through (over at least `min(0.8 m, half its length)`) along its
//! whole supporting line, unless a side would be smaller than `min_cell_area_m2` or
//! thinner than [`MIN_CELL_WIDTH_M`].
//! Splits use geo's boolean operations against a half-plane; the resulting polygons are
//! then reconciled into a [`PlanarGraph`]: vertices closer than [`SNAP_TOL`] are merged,
//! vertices lying on another cell's edge are inserted into it (no T-junctions), spikes
//! and empty rings are dropped. The extruder relies on every interior edge appearing
//! once in each direction.

use geo::{Area, BooleanOps, Contains, Coord, LineString, MultiPolygon, Polygon};
use rstar::{primitives::GeomWithData, RTree, AABB};
use rustc_hash::FxHashMap;

use super::lines::Line2;
use crate::geom::predicates::{point_in_ring, ring_area, seg_point_dist, seg_point_param};

/// Vertices closer than this are one vertex, metres.
pub const SNAP_TOL: f64 = 2e-3;
/// No split leaves a cell thinner than this (twice its area over its perimeter, the
/// width of a long strip), metres. Why: a line a few centimetres inside the outline
/// and almost parallel to it cuts a strip that passes the area test (one Delft
/// building had five, 1 to 5 cm wide and 40 m long); the strip's ends are vertices
/// centimetres apart that [`super::solid::merge_close_vertices`] may not join (a
/// footprint corner and the inner vertex beside it), and the triangles there tilt past
/// val3dity's 20 degrees once a file rounds them to the millimetre (error 204). Wider
/// (3.5 cm and up) also refuses cuts Delft's RMSE needs (p90 0.291 -> 0.297 m).
pub const MIN_CELL_WIDTH_M: f64 = 0.03;

/// One cell: ring 0 counter-clockwise, holes clockwise, as vertex indices.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub rings: Vec<Vec<usize>>,
}

/// Cells sharing vertices; coordinates are local (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarGraph {
    pub verts: Vec<[f64; 2]>,
    pub cells: Vec<Cell>,
}

impl PlanarGraph {
    /// The cell's rings as coordinates.
    pub fn ring_coords(&self, c: usize) -> Vec<Vec<[f64; 2]>> {
        self.cells[c]
            .rings
            .iter()
            .map(|r| r.iter().map(|&i| self.verts[i]).collect())
            .collect()
    }
    /// Area of a cell in m2.
    pub fn cell_area(&self, c: usize) -> f64 {
        self.cells[c]
            .rings
            .iter()
            .map(|r| ring_area(r, &self.verts))
            .sum()
    }
}

/// Why the partition failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArrangementError {
    #[error("arrangement: edge {0}-{1} belongs to two cells")]
    Overlap(usize, usize),
    #[error("arrangement: no cell left")]
    Empty,
}

fn split(cell: &Polygon<f64>, line: &Line2, reach: f64) -> (MultiPolygon<f64>, MultiPolygon<f64>) {
    let (p, d) = (line.a, line.dir());
    let nrm = [-d[1], d[0]];
    let a = [p[0] - d[0] * reach, p[1] - d[1] * reach];
    let b = [p[0] + d[0] * reach, p[1] + d[1] * reach];
    let half = Polygon::new(
        LineString::from(vec![
            (a[0], a[1]),
            (b[0], b[1]),
            (b[0] + nrm[0] * reach, b[1] + nrm[1] * reach),
            (a[0] + nrm[0] * reach, a[1] + nrm[1] * reach),
            (a[0], a[1]),
        ]),
        vec![],
    );
    (cell.intersection(&half), cell.difference(&half))
}

/// Sampling step of [`length_inside`], m.
const LENGTH_STEP_M: f64 = 0.1;

/// Length of `line` inside `cell`, sampled every [`LENGTH_STEP_M`] (so good to a step
/// at each end of each piece).
///
/// The samples are counted, not tested one by one: between two consecutive places
/// where the line meets the cell's boundary every sample is inside or every one is
/// outside, so one point-in-polygon test per stretch decides them all (per-sample tests
/// were a twentieth of the reconstruction).
fn length_inside(cell: &Polygon<f64>, line: &Line2) -> f64 {
    use geo::BoundingRect;
    let Some(rect) = cell.bounding_rect() else {
        return 0.0;
    };
    let (lo, hi) = (rect.min(), rect.max());
    // Most lines miss most cells: a line beside the bounding box misses the cell.
    let beside = |v: [f64; 2], w: [f64; 2], k: usize, lo: f64, hi: f64| {
        (v[k] < lo && w[k] < lo) || (v[k] > hi && w[k] > hi)
    };
    if beside(line.a, line.b, 0, lo.x, hi.x) || beside(line.a, line.b, 1, lo.y, hi.y) {
        return 0.0;
    }
    let len = line.len();
    let n = ((len / LENGTH_STEP_M).ceil() as usize).max(1);
    let step = len / n as f64;
    let at = |t: f64| Coord {
        x: line.a[0] + t * (line.b[0] - line.a[0]),
        y: line.a[1] + t * (line.b[1] - line.a[1]),
    };
    let mut cuts = boundary_params(cell, line);
    cuts.push(0.0);
    cuts.push(1.0);
    cuts.sort_by(f64::total_cmp);
    let mut inside = 0usize;
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        // Samples sit at t = (i + 0.5) / n: those strictly between t0 and t1.
        let first = ((t0 * n as f64 - 0.5).floor() + 1.0).max(0.0) as usize;
        let end = ((t1 * n as f64 - 0.5).ceil().max(0.0) as usize).min(n);
        if end <= first {
            continue;
        }
        let mid = at(0.5 * (t0 + t1));
        let in_box = mid.x >= lo.x && mid.x <= hi.x && mid.y >= lo.y && mid.y <= hi.y;
        if in_box && !on_boundary(cell, [mid.x, mid.y]) && cell.contains(&mid) {
            inside += end - first;
        }
    }
    inside as f64 * step
}

/// How near to an edge a point or an edge's end counts as on it, m: a line snapped onto
/// a footprint edge runs along it within rounding, and the samples along it came out in
/// and out by that rounding.
const ON_EDGE_M: f64 = 1e-6;

/// Whether `p` lies within [`ON_EDGE_M`] of an edge of `poly`.
fn on_boundary(poly: &Polygon<f64>, p: [f64; 2]) -> bool {
    std::iter::once(poly.exterior())
        .chain(poly.interiors())
        .flat_map(|r| r.0.windows(2))
        .any(|e| seg_point_dist(p, [e[0].x, e[0].y], [e[1].x, e[1].y]) <= ON_EDGE_M)
}

/// Where on `line` (as t in 0..1 from `a` to `b`) it meets the boundary of `poly`:
/// crossings, touches, and the ends of stretches along an edge (both ends of the edge
/// within [`ON_EDGE_M`] of the line).
fn boundary_params(poly: &Polygon<f64>, line: &Line2) -> Vec<f64> {
    let (p, r) = (line.a, [line.b[0] - line.a[0], line.b[1] - line.a[1]]);
    let rr = r[0] * r[0] + r[1] * r[1];
    let mut out = Vec::new();
    if rr == 0.0 {
        return out;
    }
    let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
    for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
        for e in ring.0.windows(2) {
            let (c, d) = ([e[0].x, e[0].y], [e[1].x, e[1].y]);
            let sv = [d[0] - c[0], d[1] - c[1]];
            let qp = [c[0] - p[0], c[1] - p[1]];
            let off_line = |q: [f64; 2]| cross([q[0] - p[0], q[1] - p[1]], r).abs() / rr.sqrt();
            if off_line(c) <= ON_EDGE_M && off_line(d) <= ON_EDGE_M {
                // Along the line: the edge's ends, where they fall on it.
                for q in [c, d] {
                    let t = ((q[0] - p[0]) * r[0] + (q[1] - p[1]) * r[1]) / rr;
                    if (0.0..=1.0).contains(&t) {
                        out.push(t);
                    }
                }
                continue;
            }
            let denom = cross(r, sv);
            if denom != 0.0 {
                let t = cross(qp, sv) / denom;
                let u = cross(qp, r) / denom;
                if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
                    out.push(t);
                }
            }
        }
    }
    out
}

/// How lines cut cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutRules {
    /// No split leaves a cell smaller than this, m2.
    pub min_cell_area_m2: f64,
    /// A line crossing a cell from side to side cuts it however short the crossing
    /// (a thin strip between two parallel lines); otherwise a line must run through a
    /// cell over `min(0.8 m, half its length)`.
    pub cross_strips: bool,
}

/// Cuts `footprint` (local coordinates) with `lines`, most important first.
pub fn partition(
    footprint: &MultiPolygon<f64>,
    lines: &[Line2],
    rules: &CutRules,
) -> Vec<Polygon<f64>> {
    let reach = reach_of(footprint);
    let mut cells: Vec<Polygon<f64>> = footprint.0.clone();
    for line in lines {
        cells = cut(cells, line, reach, rules);
    }
    cells
}

/// Like [`partition`] followed by [`reconcile`], but a line whose cut leaves cells that
/// do not reconcile is skipped and the next one tried: one bad line (at a sliver of
/// the footprint, say) then costs that line only, not the whole roof. Slower (one
/// reconciliation per line), so for when the plain partition has failed.
pub fn partition_line_by_line(
    footprint: &MultiPolygon<f64>,
    lines: &[Line2],
    rules: &CutRules,
) -> Result<PlanarGraph, ArrangementError> {
    let reach = reach_of(footprint);
    let mut cells: Vec<Polygon<f64>> = footprint.0.clone();
    let mut graph = reconcile(&cells)?;
    for line in lines {
        let next = cut(cells.clone(), line, reach, rules);
        if next.len() == cells.len() {
            continue;
        }
        if let Ok(g) = reconcile(&next) {
            cells = next;
            graph = g;
        }
    }
    Ok(graph)
}

/// Half-plane size that covers the footprint whatever the line.
fn reach_of(footprint: &MultiPolygon<f64>) -> f64 {
    use geo::BoundingRect;
    footprint
        .bounding_rect()
        .map(|r| r.width() + r.height() + 10.0)
        .unwrap_or(100.0)
        * 2.0
}

/// Length of the chord that `line`'s supporting line cuts through `cell` (within its
/// bounding box), m.
fn chord_inside(cell: &Polygon<f64>, line: &Line2) -> f64 {
    use geo::BoundingRect;
    let Some(r) = cell.bounding_rect() else {
        return 0.0;
    };
    let (p, d) = (line.a, line.dir());
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (k, (lo, hi)) in [(r.min().x, r.max().x), (r.min().y, r.max().y)]
        .into_iter()
        .enumerate()
    {
        if d[k].abs() < 1e-12 {
            if p[k] < lo || p[k] > hi {
                return 0.0;
            }
            continue;
        }
        let (a, b) = ((lo - p[k]) / d[k], (hi - p[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    if t1 <= t0 {
        return 0.0;
    }
    let chord = Line2 {
        a: [p[0] + d[0] * t0, p[1] + d[1] * t0],
        b: [p[0] + d[0] * t1, p[1] + d[1] * t1],
    };
    length_inside(cell, &chord)
}

/// Splits every cell `line` runs through (over at least `min(0.8 m, half its length)`,
/// or across the whole cell: a thin strip that a line crosses from side to side is
/// cut however narrow) unless a side would be smaller than `min_cell_area_m2` or a
/// piece thinner than [`MIN_CELL_WIDTH_M`].
fn cut(cells: Vec<Polygon<f64>>, line: &Line2, reach: f64, rules: &CutRules) -> Vec<Polygon<f64>> {
    let min_cell_area_m2 = rules.min_cell_area_m2;
    let mut next = Vec::with_capacity(cells.len() + 2);
    for cell in cells {
        let inside = length_inside(&cell, line);
        // Both lengths are sampled: a step at each end of the crossing is within
        // their error (a 0.7 m crossing of a strip measured 0.7 against a 0.8 chord).
        let crosses = |inside: f64| {
            let chord = chord_inside(&cell, line);
            chord > 0.0 && inside + 2.0 * LENGTH_STEP_M >= 0.9 * chord
        };
        let short = inside < (0.5 * line.len()).min(0.8);
        if short && !(rules.cross_strips && inside > 0.0 && crosses(inside)) {
            next.push(cell);
            continue;
        }
        let (l, r) = split(&cell, line, reach);
        let Some((l, r)) = fold_thin_pieces(l, r) else {
            next.push(cell);
            continue;
        };
        let (al, ar) = (l.unsigned_area(), r.unsigned_area());
        let pieces = || l.0.iter().chain(r.0.iter());
        let smallest = pieces().map(|p| p.unsigned_area()).fold(f64::MAX, f64::min);
        let thinnest = pieces().map(width).fold(f64::MAX, f64::min);
        if al < min_cell_area_m2
            || ar < min_cell_area_m2
            || smallest < min_cell_area_m2 / 4.0
            || thinnest < MIN_CELL_WIDTH_M
        {
            next.push(cell);
            continue;
        }
        next.extend(l.0);
        next.extend(r.0);
    }
    next
}

/// The two sides of a cut with every piece thinner than [`MIN_CELL_WIDTH_M`] joined
/// to the largest piece across the cut that it touches, or `None` when a thin piece
/// touches none (the cut is then refused). Why: a line a few centimetres inside an
/// outline edge cuts off a strip along it whose end vertices the vertex cleaning
/// cannot join (footprint corners), and val3dity's 204 fails there at mm
/// coordinates. A thin piece beside larger ones on its side is folded rather than
/// the whole cut refused, which would lose the line over the rest of the cell.
fn fold_thin_pieces(
    l: MultiPolygon<f64>,
    r: MultiPolygon<f64>,
) -> Option<(MultiPolygon<f64>, MultiPolygon<f64>)> {
    use geo::Intersects;
    let mut sides = [l.0, r.0];
    for from in 0..2 {
        let to = 1 - from;
        let (thin, kept): (Vec<_>, Vec<_>) = std::mem::take(&mut sides[from])
            .into_iter()
            .partition(|p| width(p) < MIN_CELL_WIDTH_M);
        sides[from] = kept;
        for piece in thin {
            let host = (0..sides[to].len())
                .filter(|&i| sides[to][i].intersects(&piece))
                .max_by(|&a, &b| {
                    let (aa, ab) = (sides[to][a].unsigned_area(), sides[to][b].unsigned_area());
                    aa.total_cmp(&ab).then(b.cmp(&a))
                })?;
            let joined = sides[to][host].union(&piece);
            let [one] = joined.0.as_slice() else {
                return None;
            };
            sides[to][host] = one.clone();
        }
    }
    let [l, r] = sides;
    Some((MultiPolygon(l), MultiPolygon(r)))
}

/// Splits every cell pinched to a neck narrower than [`MIN_CELL_WIDTH_M`] between two
/// of its vertices into the two cells the neck joins, along the neck. Why: a cut is
/// refused where its line runs through a cell for a few centimetres only, so a line
/// passing 2 cm beside a footprint corner leaves one cell of two regions, a strip of
/// the main roof and an annex's face (synth-000177), and the selection can give that
/// cell one plane only: the strip took the annex's plane, 5 m too low. Cells thinner
/// than that width are not made at all ([`cut`]), so a neck that thin is no
/// boundary the reconstruction can mean. Both new cells use existing vertices: no
/// neighbour's edges change.
pub fn split_necks(graph: &mut PlanarGraph) {
    let mut c = 0;
    while c < graph.cells.len() {
        match neck_split(graph, c) {
            Some((a, b)) => {
                graph.cells[c] = a;
                graph.cells.push(b);
            }
            None => c += 1,
        }
    }
}

/// Cell `c` split at its narrowest neck between two vertices (closer than
/// [`MIN_CELL_WIDTH_M`], the chord between them inside the cell, both parts
/// counter-clockwise and no thinner than that width), or `None`.
fn neck_split(graph: &PlanarGraph, c: usize) -> Option<(Cell, Cell)> {
    let rings = &graph.cells[c].rings;
    let ring = rings.first()?;
    let n = ring.len();
    let coords: Vec<[f64; 2]> = ring.iter().map(|&v| graph.verts[v]).collect();
    // Counter-clockwise (a part on the inside of the chord) and wide enough.
    let wide = |r: &[usize]| {
        let coords: Vec<(f64, f64)> = r
            .iter()
            .map(|&v| (graph.verts[v][0], graph.verts[v][1]))
            .collect();
        ring_area(r, &graph.verts) > 0.0
            && width(&Polygon::new(LineString::from(coords), vec![])) >= MIN_CELL_WIDTH_M
    };
    let mut best: Option<(f64, Vec<usize>, Vec<usize>)> = None;
    for i in 0..n {
        for j in i + 2..n {
            if n - (j - i) < 2 || ring[i] == ring[j] {
                continue;
            }
            let (p, q) = (coords[i], coords[j]);
            let d = (q[0] - p[0]).hypot(q[1] - p[1]);
            if d >= MIN_CELL_WIDTH_M || best.as_ref().is_some_and(|b| b.0 <= d) {
                continue;
            }
            let mid = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
            if !point_in_ring(mid, &coords) {
                continue;
            }
            let a: Vec<usize> = ring[i..=j].to_vec();
            let b: Vec<usize> = ring[j..].iter().chain(&ring[..=i]).copied().collect();
            if !wide(&a) || !wide(&b) {
                continue;
            }
            best = Some((d, a, b));
        }
    }
    let (_, a, b) = best?;
    let a_coords: Vec<[f64; 2]> = a.iter().map(|&v| graph.verts[v]).collect();
    let (mut ca, mut cb) = (Cell { rings: vec![a] }, Cell { rings: vec![b] });
    for hole in &rings[1..] {
        let inside_a = hole
            .first()
            .is_some_and(|&v| point_in_ring(graph.verts[v], &a_coords));
        if inside_a {
            ca.rings.push(hole.clone());
        } else {
            cb.rings.push(hole.clone());
        }
    }
    Some((ca, cb))
}

/// Twice the area of `poly` over its perimeter (holes included): the width of a long
/// strip, half the base of a long wedge, metres.
fn width(poly: &Polygon<f64>) -> f64 {
    let perimeter: f64 = std::iter::once(poly.exterior())
        .chain(poly.interiors())
        .flat_map(|r| r.lines())
        .map(|s| (s.end.x - s.start.x).hypot(s.end.y - s.start.y))
        .sum();
    if perimeter > 0.0 {
        2.0 * poly.unsigned_area() / perimeter
    } else {
        0.0
    }
}

fn clean_ring(ring: &mut Vec<usize>) {
    loop {
        let before = ring.len();
        ring.dedup();
        while ring.len() > 1 && ring.first() == ring.last() {
            ring.pop();
        }
        // Spikes a -> b -> a.
        let n = ring.len();
        if n >= 3 {
            for i in 0..n {
                if ring[i] == ring[(i + 2) % n] {
                    let j = (i + 1) % n;
                    let k = (i + 2) % n;
                    let (hi, lo) = (j.max(k), j.min(k));
                    ring.remove(hi);
                    ring.remove(lo);
                    break;
                }
            }
        }
        if ring.len() == before || ring.len() < 3 {
            break;
        }
    }
}

/// Reconciles polygons that tile a region into a planar graph.
pub fn reconcile(polys: &[Polygon<f64>]) -> Result<PlanarGraph, ArrangementError> {
    let mut verts: Vec<[f64; 2]> = Vec::new();
    // Vertices by grid cell of side SNAP_TOL: any vertex within SNAP_TOL of a point
    // lies in the 3 x 3 cells around it. (An R-tree grown by single inserts was three
    // quarters of this function's time, and the line-by-line partition calls it once
    // per line.)
    let cell_of = |p: [f64; 2]| {
        (
            (p[0] / SNAP_TOL).floor() as i64,
            (p[1] / SNAP_TOL).floor() as i64,
        )
    };
    let mut grid: FxHashMap<(i64, i64), Vec<usize>> = FxHashMap::default();
    let snap = |p: [f64; 2],
                verts: &mut Vec<[f64; 2]>,
                grid: &mut FxHashMap<(i64, i64), Vec<usize>>|
     -> usize {
        let (cx, cy) = cell_of(p);
        let mut nearest: Option<(f64, usize)> = None;
        for gx in cx - 1..=cx + 1 {
            for gy in cy - 1..=cy + 1 {
                for &id in grid.get(&(gx, gy)).into_iter().flatten() {
                    let q = verts[id];
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    if nearest.is_none_or(|(b, _)| d < b) {
                        nearest = Some((d, id));
                    }
                }
            }
        }
        if let Some((d, id)) = nearest {
            if d < SNAP_TOL {
                return id;
            }
        }
        let id = verts.len();
        verts.push(p);
        grid.entry((cx, cy)).or_default().push(id);
        id
    };
    let mut rings_of: Vec<Vec<Vec<usize>>> = Vec::new();
    for poly in polys {
        let mut rings = Vec::new();
        for ls in std::iter::once(poly.exterior()).chain(poly.interiors().iter()) {
            let mut r: Vec<usize> = Vec::new();
            let coords = &ls.0;
            let n = if coords.len() > 1 && coords.first() == coords.last() {
                coords.len() - 1
            } else {
                coords.len()
            };
            for c in &coords[..n] {
                r.push(snap([c.x, c.y], &mut verts, &mut grid));
            }
            clean_ring(&mut r);
            rings.push(r);
        }
        rings_of.push(rings);
    }
    // T-junctions: put every vertex lying on an edge into that edge.
    let tree: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        verts
            .iter()
            .enumerate()
            .map(|(id, &p)| GeomWithData::new(p, id))
            .collect(),
    );
    for rings in &mut rings_of {
        for ring in rings.iter_mut() {
            let mut out = Vec::with_capacity(ring.len());
            for i in 0..ring.len() {
                let (u, v) = (ring[i], ring[(i + 1) % ring.len()]);
                out.push(u);
                let (a, b) = (verts[u], verts[v]);
                let env = AABB::from_corners(
                    [a[0].min(b[0]) - SNAP_TOL, a[1].min(b[1]) - SNAP_TOL],
                    [a[0].max(b[0]) + SNAP_TOL, a[1].max(b[1]) + SNAP_TOL],
                );
                let mut on: Vec<(f64, usize)> = tree
                    .locate_in_envelope(&env)
                    .filter(|g| g.data != u && g.data != v)
                    .filter_map(|g| {
                        let (p, t) = (*g.geom(), seg_point_param(*g.geom(), a, b));
                        (seg_point_dist(p, a, b) < SNAP_TOL && t > 0.0 && t < 1.0)
                            .then_some((t, g.data))
                    })
                    .collect();
                on.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
                out.extend(on.into_iter().map(|(_, w)| w));
            }
            *ring = out;
            clean_ring(ring);
        }
    }
    let mut cells = Vec::new();
    for rings in rings_of {
        let mut it = rings.into_iter();
        let Some(mut ext) = it.next() else { continue };
        if ext.len() < 3 || ring_area(&ext, &verts).abs() < 1e-6 {
            continue;
        }
        if ring_area(&ext, &verts) < 0.0 {
            ext.reverse();
        }
        let mut out = vec![ext];
        for mut h in it {
            if h.len() < 3 || ring_area(&h, &verts).abs() < 1e-6 {
                continue;
            }
            if ring_area(&h, &verts) > 0.0 {
                h.reverse();
            }
            out.push(h);
        }
        cells.push(Cell { rings: out });
    }
    if cells.is_empty() {
        return Err(ArrangementError::Empty);
    }
    let mut seen = std::collections::BTreeSet::new();
    for c in &cells {
        for r in &c.rings {
            for i in 0..r.len() {
                let e = (r[i], r[(i + 1) % r.len()]);
                if !seen.insert(e) {
                    return Err(ArrangementError::Overlap(e.0, e.1));
                }
            }
        }
    }
    Ok(PlanarGraph { verts, cells })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `length_inside` as it was: every sample tested on its own.
    fn length_inside_by_samples(cell: &Polygon<f64>, line: &Line2) -> f64 {
        let n = ((line.len() / LENGTH_STEP_M).ceil() as usize).max(1);
        let step = line.len() / n as f64;
        (0..n)
            .map(|i| {
                let t = (i as f64 + 0.5) / n as f64;
                Coord {
                    x: line.a[0] + t * (line.b[0] - line.a[0]),
                    y: line.a[1] + t * (line.b[1] - line.a[1]),
                }
            })
            .filter(|q| cell.contains(q))
            .count() as f64
            * step
    }

    #[test]
    fn the_length_inside_counts_the_samples_in_each_stretch_and_none_along_an_edge() {
        // A 10 x 6 m cell with a 2 x 2 m courtyard.
        let cell = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (0.0, 6.0)]),
            vec![LineString::from(vec![
                (4.0, 2.0),
                (6.0, 2.0),
                (6.0, 4.0),
                (4.0, 4.0),
            ])],
        );
        let line = |a: [f64; 2], b: [f64; 2]| Line2 { a, b };
        let cases = [
            // across the cell and its courtyard: 10 m of cell minus 2 m of courtyard
            (line([-1.0, 3.0], [11.0, 3.0]), 8.0),
            // diagonal from outside to inside
            (line([-3.0, -3.0], [3.0, 3.0]), 18f64.sqrt()),
            // wholly inside, wholly outside
            (line([1.0, 1.0], [3.0, 1.5]), 4.25f64.sqrt()),
            (line([11.0, 1.0], [12.0, 5.0]), 0.0),
        ];
        for (l, want) in cases {
            let got = length_inside(&cell, &l);
            assert!(
                (got - want).abs() <= 2.0 * LENGTH_STEP_M,
                "{l:?}: {got} != {want}"
            );
            assert!(
                (got - length_inside_by_samples(&cell, &l)).abs() < 1e-9,
                "{l:?}: {got} differs from the per-sample count"
            );
        }
        // Along the bottom edge and along the courtyard's side, a rounding off the edge:
        // on the boundary, not inside, where samples came out in and out.
        for l in [
            line([-2.0, 1e-9], [12.0, -1e-9]),
            line([4.0 + 1e-10, 1.0], [4.0 - 1e-10, 5.0]),
        ] {
            let inside = length_inside(&cell, &l);
            // The courtyard line is inside the cell below and above the courtyard.
            let want = if l.a[0] > 1.0 { 2.0 } else { 0.0 };
            assert!(
                (inside - want).abs() <= 2.0 * LENGTH_STEP_M,
                "{l:?}: {inside} m inside"
            );
        }
    }

    #[test]
    fn a_cell_pinched_to_a_two_centimetre_neck_is_split_there() {
        // Two halves joined between (1, 0.99) and (1, 1.01), as where a hip line
        // passed 2 cm beside a footprint corner (synth-000177).
        let verts = vec![
            [0.0, 0.0],
            [1.0, 0.99],
            [2.0, 0.0],
            [2.0, 2.0],
            [1.0, 1.01],
            [0.0, 2.0],
        ];
        let mut g = PlanarGraph {
            verts,
            cells: vec![Cell {
                rings: vec![vec![0, 1, 2, 3, 4, 5]],
            }],
        };
        split_necks(&mut g);
        assert_eq!(g.cells.len(), 2, "{g:?}");
        for c in 0..2 {
            assert!((g.cell_area(c) - 1.01).abs() < 1e-9, "{g:?}");
        }
        // A notch 2 cm wide from outside is no neck: the chord is outside the cell.
        let mut u = PlanarGraph {
            verts: vec![
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 2.0],
                [1.01, 2.0],
                [1.01, 0.5],
                [0.99, 0.5],
                [0.99, 2.0],
                [0.0, 2.0],
            ],
            cells: vec![Cell {
                rings: vec![(0..8).collect()],
            }],
        };
        split_necks(&mut u);
        assert_eq!(u.cells.len(), 1, "{u:?}");
    }

    #[test]
    fn line_by_line_partition_equals_the_plain_one_when_every_cut_is_good() {
        let fp = MultiPolygon(vec![Polygon::new(
            LineString::from(vec![
                (0.0, 0.0),
                (10.0, 0.0),
                (10.0, 6.0),
                (0.0, 6.0),
                (0.0, 0.0),
            ]),
            vec![],
        )]);
        let lines = [
            Line2 {
                a: [-1.0, 3.0],
                b: [11.0, 3.0],
            },
            Line2 {
                a: [4.0, -1.0],
                b: [4.0, 7.0],
            },
        ];
        let rules = CutRules {
            min_cell_area_m2: 0.3,
            cross_strips: true,
        };
        let plain = reconcile(&partition(&fp, &lines, &rules)).expect("plain partition");
        let stepwise = partition_line_by_line(&fp, &lines, &rules).expect("stepwise partition");
        assert_eq!(plain.cells.len(), 4);
        assert_eq!(plain, stepwise);
    }

    #[test]
    fn a_line_crossing_a_thin_strip_cuts_it_though_the_sampled_crossing_is_short() {
        // A 0.5 m strip along a hip, 11 m long, kinked where lines cut it, and a line
        // across it (Real-stock building synth-000000, where the strip kept the wrong
        // plane at one end): the crossing samples 0.70 m against a 0.79 m chord.
        let strip = Polygon::new(
            LineString::from(vec![
                (5.1, 11.0),
                (3.6, 8.3),
                (2.4, 6.1),
                (-0.4, 1.1),
                (-0.2, 0.4),
                (2.8, 5.8),
                (5.3, 10.3),
            ]),
            vec![],
        );
        let line = Line2 {
            a: [-1.7315, 4.608],
            b: [6.6785, 7.0438],
        };
        let (inside, chord) = (length_inside(&strip, &line), chord_inside(&strip, &line));
        assert!(
            inside < 0.9 * chord,
            "{inside} {chord}: not the sampling case"
        );
        let rules = CutRules {
            min_cell_area_m2: 0.3,
            cross_strips: true,
        };
        let cells = cut(vec![strip], &line, 100.0, &rules);
        assert_eq!(cells.len(), 2, "{cells:?}");
    }

    #[test]
    fn a_line_centimetres_inside_the_outline_cuts_no_strip() {
        // Delft 503100000000035: a 40 m outline edge and a line 2 cm inside it at one
        // end, 3 cm at the other (local coordinates typed in from the arrangement).
        // The 1.03 m2 strip passes the area test; its ends, a footprint corner and the
        // inner vertex 3 cm from it, failed 204 at mm coordinates.
        let fp = Polygon::new(
            LineString::from(vec![
                (5.56664, 19.12945),
                (-27.3130, -4.2690),
                (-24.0, -9.0),
                (9.0, 14.5),
                (5.56664, 19.12945),
            ]),
            vec![],
        );
        let line = Line2 {
            a: [5.56155, 19.10058],
            b: [-27.2947, -4.2941],
        };
        let rules = CutRules {
            min_cell_area_m2: 0.3,
            cross_strips: true,
        };
        // Without the width rule the cut is made: both pieces pass the area tests.
        let (l, r) = split(&fp, &line, 200.0);
        let strip =
            l.0.iter()
                .chain(&r.0)
                .min_by(|a, b| width(a).total_cmp(&width(b)));
        let strip = strip.expect("two pieces");
        assert!(strip.unsigned_area() > rules.min_cell_area_m2, "{strip:?}");
        assert!(width(strip) < MIN_CELL_WIDTH_M, "{}", width(strip));
        let cells = cut(vec![fp], &line, 200.0, &rules);
        assert_eq!(cells.len(), 1, "{cells:?}");
    }
}
