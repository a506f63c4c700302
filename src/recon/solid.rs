//! Extrusion of a labelled planar partition into a closed solid (stage 6).
//!
//! Input: a [`PlanarGraph`] (cells sharing vertices and edges, in local coordinates),
//! one [`RoofPlane`] per cell and the ground. Output: a [`Solid`] whose roof faces are
//! the unions of same-plane cells lifted onto their plane, whose walls stand wherever
//! the two sides of an edge differ in height (outer edges go down to the terrain), and
//! whose base follows the terrain: every outer edge is densified at the ground's grid
//! crossings, every base vertex takes the ground height, and a base that is not planar
//! within [`BASE_PLANAR_TOL`] is triangulated (constrained Delaunay, holes kept).
//!
//! Watertightness holds by construction: at every graph vertex the heights of all faces
//! meeting there are collected and clustered ([`HEIGHT_TOL`]), and each wall's vertical
//! side carries every height between its two ends, so each edge is used by exactly two
//! faces. Where two planes cross along an edge a vertex is inserted first, so a wall
//! never changes side. Failure modes (a roof at or below the ground) are errors the
//! caller turns into a fallback.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::{Point3, Vector3};

use super::arrangement::PlanarGraph;
use super::planes::RoofPlane;
use crate::geom::predicates::{
    face_area_vector, point_in_ring, ring_area, seg_point_dist, seg_point_dist3,
};
use crate::geom::triangulate::{self, TriangulateError};
use crate::geom::{Face, Ground, Solid, SurfaceKind};

/// Heights at one vertex closer than this become one vertex, in metres.
pub const HEIGHT_TOL: f64 = 1e-3;
/// A base whose vertices stay within this distance of one plane is one face, in metres.
pub const BASE_PLANAR_TOL: f64 = 5e-4;
/// The smallest roof height above the ground the extrusion accepts, in metres.
pub const MIN_ROOF_ABOVE_GROUND: f64 = 0.05;
/// A vertex with two neighbours closer than this to the segment between them is
/// dropped before extrusion, in metres (see [`drop_straight_vertices`]).
pub const STRAIGHT_TOL: f64 = 5e-3;
/// Graph vertices joined by an edge shorter than this become one vertex before
/// extrusion, in metres (see [`merge_close_vertices`]).
pub const MERGE_TOL: f64 = 0.1;
/// A path that turns at a vertex by more than this (the sine of the angle, 30
/// degrees) has a corner there, however close the vertex is to its neighbours.
pub const MAX_STRAIGHT_TURN_SIN: f64 = 0.5;
/// A vertex where a roof meets another plane, closer than this to an outline edge of
/// its own cell, gets its foot on that edge as a vertex before extrusion, in metres
/// (see [`foot_spike_vertices`]).
pub const SPIKE_TOL: f64 = 0.06;
/// The smallest distance of such a foot from the edge's ends and from another foot,
/// in metres: ten times val3dity's snap tolerance.
const FOOT_GAP: f64 = 0.01;

/// Why a labelled partition could not be extruded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolidError {
    #[error("extrusion: roof at ({x:.2}, {y:.2}) is {gap:.2} m above the ground, needs {MIN_ROOF_ABOVE_GROUND} m")]
    RoofBelowGround { x: f64, y: f64, gap: f64 },
    #[error("extrusion: partition is inconsistent: {0}")]
    Partition(String),
    #[error("extrusion: base triangulation failed: {0}")]
    Base(String),
}

/// The heights present at each vertex, clustered.
struct Stacks {
    levels: Vec<Vec<f64>>,
}

impl Stacks {
    fn new(raw: Vec<Vec<f64>>) -> Self {
        let levels = raw
            .into_iter()
            .map(|mut zs| {
                zs.sort_by(f64::total_cmp);
                let mut out: Vec<f64> = Vec::new();
                let mut group: Vec<f64> = Vec::new();
                for z in zs {
                    if let Some(&last) = group.last() {
                        if z - last >= HEIGHT_TOL {
                            out.push((group[0] + last) / 2.0);
                            group.clear();
                        }
                    }
                    group.push(z);
                }
                if let (Some(&a), Some(&b)) = (group.first(), group.last()) {
                    out.push((a + b) / 2.0);
                }
                out
            })
            .collect();
        Stacks { levels }
    }

    /// The clustered level nearest to `z` at vertex `v`.
    fn level(&self, v: usize, z: f64) -> f64 {
        let ls = &self.levels[v];
        let mut best = z;
        let mut bd = f64::MAX;
        for &l in ls {
            let d = (l - z).abs();
            if d < bd {
                bd = d;
                best = l;
            }
        }
        best
    }

    /// The levels strictly between `from` and `to`, ordered from `from` towards `to`.
    fn between(&self, v: usize, from: f64, to: f64) -> Vec<f64> {
        let (lo, hi) = if from < to { (from, to) } else { (to, from) };
        let mut out: Vec<f64> = self.levels[v]
            .iter()
            .copied()
            .filter(|&l| l > lo && l < hi)
            .collect();
        if from > to {
            out.reverse();
        }
        out
    }
}

/// Drops every vertex that has exactly two neighbours in the graph and lies within
/// `tol` of the segment between them, from every ring that uses it, so both faces of
/// each edge lose it alike and the solid stays closed.
///
/// Why: such a vertex (a footprint vertex a few millimetres out of line, or one a
/// centimetre from the next) makes a sliver triangle when val3dity triangulates the
/// roof or wall ring, and a sliver's normal swings far off the face's normal when a
/// vertex moves by the millimetre a file's rounding or the height clustering moves it
/// (error 204). A vertex with three or more neighbours is a corner of some face and
/// stays. A vertex is kept too when dropping it would leave a ring with fewer than
/// three vertices, join two vertices that are already joined, or pass the new edge
/// over another vertex.
pub fn drop_straight_vertices(graph: &mut PlanarGraph, tol: f64) {
    let nv = graph.verts.len();
    let mut nbrs: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); nv];
    for ring in graph.cells.iter().flat_map(|c| c.rings.iter()) {
        for i in 0..ring.len() {
            let (u, v) = (ring[i], ring[(i + 1) % ring.len()]);
            nbrs[u].insert(v);
            nbrs[v].insert(u);
        }
    }
    let mut dropped = vec![false; nv];
    let mut changed = true;
    while changed {
        changed = false;
        for v in 0..nv {
            if dropped[v] || nbrs[v].len() != 2 {
                continue;
            }
            let mut it = nbrs[v].iter().copied();
            let (Some(a), Some(b)) = (it.next(), it.next()) else {
                continue;
            };
            let (pa, pv, pb) = (graph.verts[a], graph.verts[v], graph.verts[b]);
            if nbrs[a].contains(&b) || !runs_straight(pv, pa, pb, tol) {
                continue;
            }
            let rings_using_v = graph.cells.iter().flat_map(|c| c.rings.iter());
            if rings_using_v
                .filter(|r| r.contains(&v))
                .any(|r| r.len() <= 3)
            {
                continue;
            }
            let inside_sliver = (0..nv).any(|w| {
                !dropped[w] && w != a && w != b && w != v && in_triangle(graph.verts[w], pa, pv, pb)
            });
            if inside_sliver {
                continue;
            }
            for ring in graph.cells.iter_mut().flat_map(|c| c.rings.iter_mut()) {
                ring.retain(|&w| w != v);
            }
            nbrs[a].remove(&v);
            nbrs[b].remove(&v);
            nbrs[a].insert(b);
            nbrs[b].insert(a);
            nbrs[v].clear();
            dropped[v] = true;
            changed = true;
        }
    }
}

/// Joins the two ends of every edge shorter than `tol` into one vertex, in every ring
/// that uses either, so the cells stay a partition and the solid stays closed.
///
/// Why: where three or more lines cross almost at one point, or meet the outline a few
/// centimetres apart, the arrangement leaves vertices that close together, corners of
/// several cells, which [`drop_straight_vertices`] must keep. On a sloped roof ring or
/// a wall such a cluster makes triangles a few millimetres wide, and once a file rounds
/// them to the millimetre their normals swing past val3dity's 20 degrees (error 204;
/// two Delft buildings, one generated one with lines meeting the outline 7 and 10 cm
/// apart).
///
/// The survivor keeps its place: a vertex on the footprint outline survives an inner
/// one, and along the outline only a vertex the outline runs straight through (where a
/// line meets it) goes, so the outline stays where it was; between inner vertices the
/// one with more neighbours survives, else the lower id. A cell of one ring that
/// shrinks to an edge (a sliver between two such lines) disappears into it. A merge
/// is skipped when it would leave any other ring with fewer than three vertices or a
/// vertex twice, flip or flatten a ring, put a directed edge in two rings, join two
/// outline vertices across the inside or two footprint corners, or sweep an edge over
/// another vertex.
pub fn merge_close_vertices(graph: &mut PlanarGraph, tol: f64) {
    let directed = directed_edges(graph);
    let outline: BTreeSet<usize> = directed
        .iter()
        .filter(|(u, v)| !directed.contains(&(*v, *u)))
        .flat_map(|&(u, v)| [u, v])
        .collect();
    let undirected: BTreeSet<(usize, usize)> = directed
        .iter()
        .map(|&(u, v)| (u.min(v), u.max(v)))
        .collect();
    let mut short: Vec<(usize, usize)> = undirected
        .into_iter()
        .filter(|&(u, v)| dist2(graph.verts[u], graph.verts[v]) < tol * tol)
        .collect();
    if short.is_empty() {
        return;
    }
    short.sort_by(|a, b| {
        let la = dist2(graph.verts[a.0], graph.verts[a.1]);
        let lb = dist2(graph.verts[b.0], graph.verts[b.1]);
        la.total_cmp(&lb).then(a.cmp(b))
    });
    let mut gone = vec![false; graph.verts.len()];
    // The edges as they are now: the graph changes only at a merge.
    let mut now = directed_edges(graph);
    for (a, b) in short {
        if gone[a] || gone[b] {
            continue;
        }
        if !now.contains(&(a, b)) && !now.contains(&(b, a)) {
            continue;
        }
        let (on_a, on_b) = (outline.contains(&a), outline.contains(&b));
        let degree = |v: usize| now.iter().filter(|&&(p, q)| p == v || q == v).count();
        let keep_a = match (on_a, on_b) {
            (true, false) => true,
            (false, true) => false,
            (false, false) => (degree(a), b) >= (degree(b), a),
            // Along the outline only a vertex the outline runs straight through (where
            // a line meets it) may go: the footprint's own corners stay.
            (true, true) if straight_on_outline(graph, &directed, b) => true,
            (true, true) if straight_on_outline(graph, &directed, a) => false,
            (true, true) => continue,
        };
        let (keep, drop) = if keep_a { (a, b) } else { (b, a) };
        if let Some(merged) = merged_cells(graph, &now, &gone, keep, drop) {
            for (cell, rings) in graph.cells.iter_mut().zip(merged) {
                cell.rings = rings;
            }
            gone[drop] = true;
            now = directed_edges(graph);
        }
    }
}

/// Whether moving vertex `v` to `to` swings one of its edges over another vertex (one
/// not `gone`, not `v`, not `joining`, the vertex `v` merges into).
fn sweeps_a_vertex(
    graph: &PlanarGraph,
    edges: &BTreeSet<(usize, usize)>,
    gone: &[bool],
    v: usize,
    to: [f64; 2],
    joining: Option<usize>,
) -> bool {
    let from = graph.verts[v];
    let far_ends: BTreeSet<usize> = edges
        .iter()
        .filter_map(|&(a, b)| (a == v).then_some(b).or((b == v).then_some(a)))
        .filter(|&w| Some(w) != joining)
        .collect();
    far_ends.iter().any(|&w| {
        let pw = graph.verts[w];
        (0..graph.verts.len()).any(|x| {
            !gone[x]
                && x != v
                && x != w
                && Some(x) != joining
                && in_triangle(graph.verts[x], to, from, pw)
        })
    })
}

fn directed_edges(graph: &PlanarGraph) -> BTreeSet<(usize, usize)> {
    let mut out = BTreeSet::new();
    for ring in graph.cells.iter().flat_map(|c| c.rings.iter()) {
        for i in 0..ring.len() {
            out.insert((ring[i], ring[(i + 1) % ring.len()]));
        }
    }
    out
}

/// Whether the outline passes straight through outline vertex `v` (within
/// [`STRAIGHT_TOL`] of the segment between its outline neighbours), so that dropping
/// it leaves the outline where it was; `directed` holds the graph's directed edges.
fn straight_on_outline(graph: &PlanarGraph, directed: &BTreeSet<(usize, usize)>, v: usize) -> bool {
    // The far ends of the outline edges that come into `v` (`end` 1) or leave it (0).
    let outline_ends = |end: usize| -> Vec<usize> {
        let pair = |e: &(usize, usize)| [e.0, e.1];
        directed
            .iter()
            .filter(|&&(p, q)| !directed.contains(&(q, p)) && pair(&(p, q))[end] == v)
            .map(|e| pair(e)[1 - end])
            .collect()
    };
    let (into, out) = (outline_ends(1), outline_ends(0));
    match (into.as_slice(), out.as_slice()) {
        ([p], [n]) => runs_straight(
            graph.verts[v],
            graph.verts[*p],
            graph.verts[*n],
            STRAIGHT_TOL,
        ),
        _ => false,
    }
}

/// Whether a path from `a` through `v` to `b` runs straight through `v`: `v` within
/// `tol` of the segment `a b` and the path turning there by less than
/// [`MAX_STRAIGHT_TURN_SIN`]. Why the turn: a corner whose next vertex is 2.6 mm
/// away (where a hip line meets the outline beside it) is within millimetres of the
/// segment to that vertex, yet dropping it, or merging it into that vertex, cuts the
/// corner off the footprint (synth-000010). A path that turns back (a spike) turns
/// by a small sine too, and goes.
fn runs_straight(v: [f64; 2], a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    let (u, w) = ([v[0] - a[0], v[1] - a[1]], [b[0] - v[0], b[1] - v[1]]);
    // |u x w| = |u| |w| sin(turn), compared without dividing by the lengths.
    let cross = (u[0] * w[1] - u[1] * w[0]).abs();
    let lengths = u[0].hypot(u[1]) * w[0].hypot(w[1]);
    seg_point_dist(v, a, b) < tol && (lengths == 0.0 || cross < MAX_STRAIGHT_TURN_SIN * lengths)
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Every cell's rings with `drop` replaced by `keep`, or `None` when the merge would
/// break the partition (see [`merge_close_vertices`]).
fn merged_cells(
    graph: &PlanarGraph,
    edges: &BTreeSet<(usize, usize)>,
    gone: &[bool],
    keep: usize,
    drop: usize,
) -> Option<Vec<Vec<Vec<usize>>>> {
    if sweeps_a_vertex(graph, edges, gone, drop, graph.verts[keep], Some(keep)) {
        return None;
    }
    let mut out = Vec::with_capacity(graph.cells.len());
    let mut seen: BTreeSet<(usize, usize)> = BTreeSet::new();
    for cell in &graph.cells {
        let mut rings = Vec::with_capacity(cell.rings.len());
        for (k, ring) in cell.rings.iter().enumerate() {
            if !ring.contains(&drop) {
                rings.push(ring.clone());
                continue;
            }
            let mut r: Vec<usize> = Vec::with_capacity(ring.len());
            for &v in ring {
                let v = if v == drop { keep } else { v };
                if r.last() != Some(&v) {
                    r.push(v);
                }
            }
            while r.len() > 1 && r.first() == r.last() {
                r.pop();
            }
            let distinct: BTreeSet<usize> = r.iter().copied().collect();
            if r.len() < 3 && k == 0 && cell.rings.len() == 1 {
                // A sliver cell between two lines that meet the outline (or each
                // other) within `tol`: it becomes the edge its neighbours now share.
                break;
            }
            if r.len() < 3 || distinct.len() != r.len() {
                return None;
            }
            let (before, after) = (ring_area(ring, &graph.verts), ring_area(&r, &graph.verts));
            if before.signum() != after.signum() || after.abs() < 1e-9 {
                return None;
            }
            rings.push(r);
        }
        for ring in &rings {
            for i in 0..ring.len() {
                if !seen.insert((ring[i], ring[(i + 1) % ring.len()])) {
                    return None;
                }
            }
        }
        out.push(rings);
    }
    Some(out)
}

/// Whether `p` lies in the closed triangle `a b c` (either orientation; a flat
/// triangle is the segment it covers).
fn in_triangle(p: [f64; 2], a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    let in_box =
        (0..2).all(|k| p[k] >= a[k].min(b[k]).min(c[k]) && p[k] <= a[k].max(b[k]).max(c[k]));
    let side =
        |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
    let (d1, d2, d3) = (side(a, b), side(b, c), side(c, a));
    in_box && !((d1 < 0.0 || d2 < 0.0 || d3 < 0.0) && (d1 > 0.0 || d2 > 0.0 || d3 > 0.0))
}

/// A directed edge of a cell ring: (from, to) vertex ids -> cell.
type HalfEdges = BTreeMap<(usize, usize), usize>;

fn half_edges(graph: &PlanarGraph) -> Result<HalfEdges, SolidError> {
    let mut he = BTreeMap::new();
    for (ci, cell) in graph.cells.iter().enumerate() {
        for ring in &cell.rings {
            for i in 0..ring.len() {
                let e = (ring[i], ring[(i + 1) % ring.len()]);
                if he.insert(e, ci).is_some() {
                    return Err(SolidError::Partition(format!(
                        "edge {}-{} belongs to two cells",
                        e.0, e.1
                    )));
                }
            }
        }
    }
    Ok(he)
}

/// Inserts a vertex wherever the planes of the two cells along an edge cross, so that
/// each wall has the same side up along its whole length.
fn split_crossings(
    graph: &mut PlanarGraph,
    labels: &[usize],
    planes: &[RoofPlane],
    near_end: f64,
) -> Result<(), SolidError> {
    move_ends_onto_near_crossings(graph, labels, planes, near_end)?;
    let he = half_edges(graph)?;
    let mut splits: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for (&(u, v), &cl) in &he {
        if u > v {
            continue;
        }
        let Some(&cr) = he.get(&(v, u)) else { continue };
        if labels[cl] == labels[cr] {
            continue;
        }
        let (pl, pr) = (&planes[labels[cl]], &planes[labels[cr]]);
        let (a, b) = (graph.verts[u], graph.verts[v]);
        let du = pl.z(a[0], a[1]) - pr.z(a[0], a[1]);
        let dv = pl.z(b[0], b[1]) - pr.z(b[0], b[1]);
        if (du > HEIGHT_TOL && dv < -HEIGHT_TOL) || (du < -HEIGHT_TOL && dv > HEIGHT_TOL) {
            let t = du / (du - dv);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            // A crossing within a millimetre of an end is that end.
            if t * len < 1e-3 || (1.0 - t) * len < 1e-3 {
                continue;
            }
            let w = graph.verts.len();
            graph
                .verts
                .push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            splits.insert((u, v), w);
            splits.insert((v, u), w);
        }
    }
    if splits.is_empty() {
        return Ok(());
    }
    for cell in &mut graph.cells {
        for ring in &mut cell.rings {
            let mut out = Vec::with_capacity(ring.len() + 2);
            for i in 0..ring.len() {
                let (u, v) = (ring[i], ring[(i + 1) % ring.len()]);
                out.push(u);
                if let Some(&w) = splits.get(&(u, v)) {
                    out.push(w);
                }
            }
            *ring = out;
        }
    }
    Ok(())
}

/// Where two planes cross along an edge less than `tol` from one of its ends, moves
/// that end onto the crossing, so the planes meet at the vertex instead of at a second
/// vertex millimetres away (the short edge and sliver triangles that
/// [`merge_close_vertices`] removes elsewhere; one Delft building had one 5 mm long).
/// Outline vertices stay, and so does a vertex whose move would flip or flatten a ring
/// or swing an edge over another vertex; each vertex moves once.
fn move_ends_onto_near_crossings(
    graph: &mut PlanarGraph,
    labels: &[usize],
    planes: &[RoofPlane],
    tol: f64,
) -> Result<(), SolidError> {
    let he = half_edges(graph)?;
    let outline: BTreeSet<usize> = he
        .keys()
        .filter(|(u, v)| !he.contains_key(&(*v, *u)))
        .flat_map(|&(u, v)| [u, v])
        .collect();
    let edges: BTreeSet<(usize, usize)> = he.keys().copied().collect();
    let none_gone = vec![false; graph.verts.len()];
    let mut moved = vec![false; graph.verts.len()];
    for (&(u, v), &cl) in &he {
        let Some(&cr) = he.get(&(v, u)) else { continue };
        if u > v || labels[cl] == labels[cr] || moved[u] || moved[v] {
            continue;
        }
        let (pl, pr) = (&planes[labels[cl]], &planes[labels[cr]]);
        let (a, b) = (graph.verts[u], graph.verts[v]);
        let du = pl.z(a[0], a[1]) - pr.z(a[0], a[1]);
        let dv = pl.z(b[0], b[1]) - pr.z(b[0], b[1]);
        if !((du > HEIGHT_TOL && dv < -HEIGHT_TOL) || (du < -HEIGHT_TOL && dv > HEIGHT_TOL)) {
            continue;
        }
        let t = du / (du - dv);
        let len = dist2(a, b).sqrt();
        let x = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let end = if t * len < tol {
            u
        } else if (1.0 - t) * len < tol {
            v
        } else {
            continue;
        };
        if outline.contains(&end) || sweeps_a_vertex(graph, &edges, &none_gone, end, x, None) {
            continue;
        }
        let before = graph.verts[end];
        let rings_of_end = |g: &PlanarGraph| -> Vec<f64> {
            g.cells
                .iter()
                .flat_map(|c| c.rings.iter())
                .filter(|r| r.contains(&end))
                .map(|r| ring_area(r, &g.verts))
                .collect()
        };
        let areas = rings_of_end(graph);
        graph.verts[end] = x;
        let kept_sides = areas
            .iter()
            .zip(rings_of_end(graph))
            .all(|(a0, a1)| a0.signum() == a1.signum() && a1.abs() > 1e-9);
        if kept_sides {
            moved[end] = true;
        } else {
            graph.verts[end] = before;
        }
    }
    Ok(())
}

/// Traces closed rings from directed edges, keeping the region on the left; at a vertex
/// with several ways out it takes the first one clockwise from the way back, so rings
/// touching at a vertex stay apart.
pub(crate) fn trace_rings(edges: &[(usize, usize)], verts: &[[f64; 2]]) -> Vec<Vec<usize>> {
    let mut out_edges: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for &(u, v) in edges {
        out_edges.entry(u).or_default().push(v);
    }
    let mut used: BTreeSet<(usize, usize)> = BTreeSet::new();
    let mut rings = Vec::new();
    for &(s, t) in edges {
        if used.contains(&(s, t)) {
            continue;
        }
        let mut ring = vec![s];
        used.insert((s, t));
        let (mut u, mut v) = (s, t);
        let mut guard = 0;
        while v != s && guard <= edges.len() {
            guard += 1;
            ring.push(v);
            let back = [verts[u][0] - verts[v][0], verts[u][1] - verts[v][1]];
            let mut best: Option<(f64, usize)> = None;
            if let Some(cands) = out_edges.get(&v) {
                for &w in cands {
                    if used.contains(&(v, w)) {
                        continue;
                    }
                    let d = [verts[w][0] - verts[v][0], verts[w][1] - verts[v][1]];
                    let ccw =
                        (back[0] * d[1] - back[1] * d[0]).atan2(back[0] * d[0] + back[1] * d[1]);
                    let mut cw = -ccw;
                    if cw <= 1e-12 {
                        cw += std::f64::consts::TAU;
                    }
                    if best.is_none_or(|(b, _)| cw < b) {
                        best = Some((cw, w));
                    }
                }
            }
            let Some((_, w)) = best else { break };
            used.insert((v, w));
            u = v;
            v = w;
        }
        if v == s && ring.len() >= 3 {
            rings.push(ring);
        }
    }
    rings
}

/// Whether `ring` passes through one of its vertices more than once.
fn visits_a_vertex_twice(ring: &[usize]) -> bool {
    let mut seen = BTreeSet::new();
    !ring.iter().all(|v| seen.insert(*v))
}

/// Groups traced rings into polygons: each counter-clockwise ring with the clockwise
/// rings inside it.
fn group_rings(rings: Vec<Vec<usize>>, verts: &[[f64; 2]]) -> Vec<(Vec<usize>, Vec<Vec<usize>>)> {
    let mut outers: Vec<(Vec<usize>, Vec<Vec<usize>>, f64)> = Vec::new();
    let mut holes = Vec::new();
    for r in rings {
        let a = ring_area(&r, verts);
        if a > 0.0 {
            outers.push((r, Vec::new(), a));
        } else if a < 0.0 {
            holes.push(r);
        }
    }
    for h in holes {
        // A hole edge's midpoint nudged to the hole's outside side (right of a clockwise
        // ring's edge is its outside... left is inside the hole) lies inside its owner.
        let (a, b) = (verts[h[0]], verts[h[1]]);
        let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-12);
        let probe = [m[0] + d[1] / len * 1e-6, m[1] - d[0] / len * 1e-6];
        let owner = outers
            .iter()
            .enumerate()
            .filter(|(_, (o, _, _))| {
                let poly: Vec<[f64; 2]> = o.iter().map(|&i| verts[i]).collect();
                point_in_ring(probe, &poly)
            })
            .min_by(|x, y| x.1 .2.total_cmp(&y.1 .2))
            .map(|(i, _)| i);
        if let Some(i) = owner {
            outers[i].1.push(h);
        }
    }
    outers.into_iter().map(|(o, h, _)| (o, h)).collect()
}

/// The ground seen in local coordinates (world = local + origin).
pub struct LocalGround<'a> {
    pub inner: &'a dyn Ground,
    pub origin: [f64; 2],
}

impl LocalGround<'_> {
    pub fn height(&self, p: [f64; 2]) -> f64 {
        self.inner
            .height(p[0] + self.origin[0], p[1] + self.origin[1])
    }
    /// Points strictly inside `a -> b` where the ground grid is crossed, with heights.
    pub fn crossings(&self, a: [f64; 2], b: [f64; 2]) -> Vec<Point3<f64>> {
        let o = self.origin;
        let mut ts = self
            .inner
            .crossings([a[0] + o[0], a[1] + o[1]], [b[0] + o[0], b[1] + o[1]]);
        ts.retain(|t| *t > 0.0 && *t < 1.0 && t.is_finite());
        ts.sort_by(f64::total_cmp);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let mut out: Vec<Point3<f64>> = Vec::new();
        let mut last_t = 0.0;
        for t in ts {
            // Crossings closer than a centimetre to a neighbour add nothing but slivers.
            if (t - last_t) * len < 0.01 || (1.0 - t) * len < 0.01 {
                continue;
            }
            last_t = t;
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            out.push(Point3::new(p[0], p[1], self.height(p)));
        }
        out
    }
}

fn oriented(mut ring: Vec<Point3<f64>>, want: Vector3<f64>) -> Vec<Point3<f64>> {
    let f = Face {
        kind: SurfaceKind::Wall,
        exterior: ring.clone(),
        interiors: vec![],
    };
    if face_area_vector(&f).dot(&want) < 0.0 {
        ring.reverse();
    }
    ring
}

fn dedup_ring(ring: &mut Vec<Point3<f64>>) {
    ring.dedup();
    while ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
}

/// Extrudes a labelled partition: `labels[c]` is the index in `planes` of cell `c`.
///
/// The solid comes back in local coordinates (add the origin to place it).
pub fn extrude(
    graph: &PlanarGraph,
    labels: &[usize],
    planes: &[RoofPlane],
    ground: &LocalGround,
) -> Result<Solid, SolidError> {
    extrude_with(
        graph,
        labels,
        planes,
        ground,
        MERGE_TOL,
        STRAIGHT_TOL,
        SPIKE_TOL,
    )
}

/// [`extrude`] without [`merge_close_vertices`]: for the labellings where a merge
/// pinches two cells at a vertex and the merged solid is not valid.
pub fn extrude_unmerged(
    graph: &PlanarGraph,
    labels: &[usize],
    planes: &[RoofPlane],
    ground: &LocalGround,
) -> Result<Solid, SolidError> {
    extrude_with(graph, labels, planes, ground, 0.0, STRAIGHT_TOL, SPIKE_TOL)
}

/// [`extrude`] merging the vertices closer than `merge_tol`, dropping those within
/// `straight_tol` of straight and footing those within `spike_tol` of the outline.
fn extrude_with(
    graph: &PlanarGraph,
    labels: &[usize],
    planes: &[RoofPlane],
    ground: &LocalGround,
    merge_tol: f64,
    straight_tol: f64,
    spike_tol: f64,
) -> Result<Solid, SolidError> {
    let mut graph = graph.clone();
    merge_close_vertices(&mut graph, merge_tol);
    drop_straight_vertices(&mut graph, straight_tol);
    let feet = foot_spike_vertices(&mut graph, labels, spike_tol);
    split_crossings(&mut graph, labels, planes, merge_tol)?;
    let ex = Extrusion::new(&graph, labels, planes, ground)?;
    let mut faces = ex.roofs();
    faces.extend(ex.inner_walls());
    let boundary: Vec<(usize, usize)> = ex
        .he
        .keys()
        .filter(|(u, v)| !ex.he.contains_key(&(*v, *u)))
        .copied()
        .collect();
    let crossings: BTreeMap<(usize, usize), Vec<Point3<f64>>> = boundary
        .iter()
        .map(|&(u, v)| ((u, v), ground.crossings(graph.verts[u], graph.verts[v])))
        .collect();
    let rings = trace_rings(&boundary, &graph.verts);
    for r in &rings {
        faces.extend(ex.outer_walls(r, &crossings)?);
    }
    faces.extend(ex.base(rings, &crossings)?);
    let mut solid = Solid { faces };
    drop_straight_corners(&mut solid, straight_tol, &feet);
    Ok(solid)
}

/// A point's plan position, by its exact coordinates (as [`VertexKey`]).
type PlanKey = [u64; 2];

/// Puts on each outline edge of a cell the foot of every vertex of that cell within
/// `tol` of the edge (and at least [`FOOT_GAP`] from its ends) where the cell meets a
/// cell of another label, and returns the feet's plan positions.
///
/// Why: a cell a few centimetres wide along the outline, of the plane of the roof next
/// to it, leaves that roof face a thin spike whose inner side is a run of vertices the
/// walls to the other roofs need (so [`drop_straight_vertices`] keeps them), all on one
/// contour of the plane. Once a file rounds them to the millimetre one bulges out of
/// line, and no other vertex of the face is near enough to stop val3dity's constrained
/// Delaunay triangulation from making a triangle of three of them: it is horizontal, a
/// roof's slope off the roof (204; Delft 503100000026307, a spike 4 cm wide). A foot
/// across the spike from each such vertex is inside that triangle's circumcircle, so
/// the spike is triangulated across instead. The feet lie on the outline, so the
/// surface does not move; [`drop_straight_corners`] keeps them.
fn foot_spike_vertices(graph: &mut PlanarGraph, labels: &[usize], tol: f64) -> BTreeSet<PlanKey> {
    let directed = directed_edges(graph);
    let mut labels_at: Vec<BTreeSet<Option<usize>>> = vec![BTreeSet::new(); graph.verts.len()];
    for (c, cell) in graph.cells.iter().enumerate() {
        for &v in cell.rings.iter().flatten() {
            labels_at[v].insert(labels.get(c).copied());
        }
    }
    let mut insert: Vec<(usize, usize, usize, Vec<[f64; 2]>)> = Vec::new();
    for (c, cell) in graph.cells.iter().enumerate() {
        let label = labels.get(c).copied();
        let mut own: Vec<usize> = cell.rings.iter().flatten().copied().collect();
        own.sort_unstable();
        own.dedup();
        own.retain(|&v| labels_at[v].iter().any(|&l| l != label));
        for (ri, ring) in cell.rings.iter().enumerate() {
            for i in 0..ring.len() {
                let (u, x) = (ring[i], ring[(i + 1) % ring.len()]);
                if directed.contains(&(x, u)) {
                    continue;
                }
                let (pu, px) = (graph.verts[u], graph.verts[x]);
                let d = [px[0] - pu[0], px[1] - pu[1]];
                let len = d[0].hypot(d[1]);
                if len < 2.0 * FOOT_GAP {
                    continue;
                }
                let mut ts: Vec<f64> = own
                    .iter()
                    .filter(|&&v| v != u && v != x && seg_point_dist(graph.verts[v], pu, px) < tol)
                    .map(|&v| {
                        let p = graph.verts[v];
                        ((p[0] - pu[0]) * d[0] + (p[1] - pu[1]) * d[1]) / len
                    })
                    .filter(|&t| t > FOOT_GAP && t < len - FOOT_GAP)
                    .collect();
                ts.sort_by(f64::total_cmp);
                let mut feet: Vec<f64> = Vec::new();
                for t in ts {
                    if feet.last().is_none_or(|&l| t - l > FOOT_GAP) {
                        feet.push(t);
                    }
                }
                if !feet.is_empty() {
                    let pts = feet
                        .iter()
                        .map(|t| [pu[0] + d[0] * t / len, pu[1] + d[1] * t / len])
                        .collect();
                    insert.push((c, ri, i, pts));
                }
            }
        }
    }
    let mut keys = BTreeSet::new();
    // Later edges first, so the earlier positions in a ring stay put.
    for (c, ri, i, pts) in insert.into_iter().rev() {
        let first = graph.verts.len();
        keys.extend(pts.iter().map(|p| [p[0].to_bits(), p[1].to_bits()]));
        graph.verts.extend(pts.iter().copied());
        let ring = &mut graph.cells[c].rings[ri];
        ring.splice(i + 1..i + 1, first..graph.verts.len());
    }
    keys
}

/// A vertex of the solid, by its exact coordinates (shared vertices are bitwise equal).
type VertexKey = [u64; 3];

fn vertex_key(p: &Point3<f64>) -> VertexKey {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// The 3D twin of [`drop_straight_vertices`], for the vertices the graph needs but no
/// face does: where cells of one roof plane meet the outline, the roof, the wall top
/// and the base all pass straight through the vertex. A vertex with exactly two
/// neighbours in the solid's edges, within `tol` of the segment between them, is
/// dropped from every ring that has it (the two faces along that straight edge), so
/// the shell stays closed. Neighbouring vertices are not dropped in the same pass, and
/// no ring is left with fewer than three vertices. Vertices over a plan position in
/// `keep` (the feet of [`foot_spike_vertices`]) stay.
fn drop_straight_corners(solid: &mut Solid, tol: f64, keep: &BTreeSet<PlanKey>) {
    loop {
        let mut nbrs: BTreeMap<VertexKey, BTreeSet<VertexKey>> = BTreeMap::new();
        let mut uses: BTreeMap<VertexKey, Vec<(usize, usize)>> = BTreeMap::new();
        let mut at: BTreeMap<VertexKey, Point3<f64>> = BTreeMap::new();
        let mut sizes: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for (fi, f) in solid.faces.iter().enumerate() {
            for (ri, ring) in std::iter::once(&f.exterior).chain(&f.interiors).enumerate() {
                sizes.insert((fi, ri), ring.len());
                for i in 0..ring.len() {
                    let (a, b) = (
                        vertex_key(&ring[i]),
                        vertex_key(&ring[(i + 1) % ring.len()]),
                    );
                    nbrs.entry(a).or_default().insert(b);
                    nbrs.entry(b).or_default().insert(a);
                    uses.entry(a).or_default().push((fi, ri));
                    at.insert(a, ring[i]);
                }
            }
        }
        let mut dropped: BTreeSet<VertexKey> = BTreeSet::new();
        for (k, ns) in &nbrs {
            let [a, b] = match ns.iter().collect::<Vec<_>>()[..] {
                [a, b] => [a, b],
                _ => continue,
            };
            if dropped.contains(a) || dropped.contains(b) || keep.contains(&[k[0], k[1]]) {
                continue;
            }
            let (Some(p), Some(pa), Some(pb)) = (at.get(k), at.get(a), at.get(b)) else {
                continue;
            };
            if seg_point_dist3(p, pa, pb) >= tol {
                continue;
            }
            let ring_uses = &uses[k];
            if ring_uses.iter().any(|r| sizes[r] <= 3) {
                continue;
            }
            for r in ring_uses {
                if let Some(n) = sizes.get_mut(r) {
                    *n -= 1;
                }
            }
            dropped.insert(*k);
        }
        if dropped.is_empty() {
            return;
        }
        for f in &mut solid.faces {
            f.exterior.retain(|p| !dropped.contains(&vertex_key(p)));
            for h in &mut f.interiors {
                h.retain(|p| !dropped.contains(&vertex_key(p)));
            }
        }
    }
}

/// A partition ready to extrude: its half-edges and the clustered heights at each
/// vertex.
struct Extrusion<'a> {
    graph: &'a PlanarGraph,
    labels: &'a [usize],
    planes: &'a [RoofPlane],
    he: HalfEdges,
    stacks: Stacks,
    /// Terrain height at each outer-boundary vertex (NaN inside).
    ground_z: Vec<f64>,
}

impl<'a> Extrusion<'a> {
    /// Collects the heights of all faces meeting at each vertex (the ground too at the
    /// outer boundary); refuses a roof less than [`MIN_ROOF_ABOVE_GROUND`] above it.
    fn new(
        graph: &'a PlanarGraph,
        labels: &'a [usize],
        planes: &'a [RoofPlane],
        ground: &LocalGround,
    ) -> Result<Self, SolidError> {
        let he = half_edges(graph)?;
        let nv = graph.verts.len();
        let mut raw: Vec<Vec<f64>> = vec![Vec::new(); nv];
        let mut on_boundary = vec![false; nv];
        let mut ground_z = vec![f64::NAN; nv];
        for (&(u, v), &c) in &he {
            let p = graph.verts[u];
            raw[u].push(planes[labels[c]].z(p[0], p[1]));
            if !he.contains_key(&(v, u)) {
                on_boundary[u] = true;
                on_boundary[v] = true;
            }
        }
        for v in 0..nv {
            if raw[v].is_empty() {
                continue;
            }
            let p = graph.verts[v];
            let g = ground.height(p);
            let top = raw[v].iter().cloned().fold(f64::MAX, f64::min);
            if top - g < MIN_ROOF_ABOVE_GROUND {
                return Err(SolidError::RoofBelowGround {
                    x: p[0] + ground.origin[0],
                    y: p[1] + ground.origin[1],
                    gap: top - g,
                });
            }
            if on_boundary[v] {
                ground_z[v] = g;
                raw[v].push(g);
            }
        }
        Ok(Extrusion {
            graph,
            labels,
            planes,
            he,
            stacks: Stacks::new(raw),
            ground_z,
        })
    }

    /// Vertex `v` on the roof of cell `c`.
    fn lift(&self, v: usize, c: usize) -> Point3<f64> {
        let p = self.graph.verts[v];
        let z = self.planes[self.labels[c]].z(p[0], p[1]);
        Point3::new(p[0], p[1], self.stacks.level(v, z))
    }

    /// Vertex `v` on the ground (outer-boundary vertices only).
    fn ground_pt(&self, v: usize) -> Point3<f64> {
        let p = self.graph.verts[v];
        Point3::new(p[0], p[1], self.stacks.level(v, self.ground_z[v]))
    }

    /// The points of a vertical side at vertex `v` strictly between heights `from` and
    /// `to`, in that order.
    fn side(&self, v: usize, from: f64, to: f64) -> impl Iterator<Item = Point3<f64>> + '_ {
        let p = self.graph.verts[v];
        self.stacks
            .between(v, from, to)
            .into_iter()
            .map(move |z| Point3::new(p[0], p[1], z))
    }

    /// Roof faces: one per polygon of each edge-connected group of same-label cells.
    fn roofs(&self) -> Vec<Face> {
        let (he, labels) = (&self.he, self.labels);
        let mut comp: Vec<usize> = (0..self.graph.cells.len()).collect();
        fn find(c: &mut [usize], i: usize) -> usize {
            let mut r = i;
            while c[r] != r {
                r = c[r];
            }
            let mut j = i;
            while c[j] != r {
                let n = c[j];
                c[j] = r;
                j = n;
            }
            r
        }
        for (&(u, v), &c) in he {
            if let Some(&d) = he.get(&(v, u)) {
                if labels[c] == labels[d] {
                    let (a, b) = (find(&mut comp, c), find(&mut comp, d));
                    if a != b {
                        comp[a.max(b)] = a.min(b);
                    }
                }
            }
        }
        let mut comp_edges: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
        for (&(u, v), &c) in he {
            let keep = match he.get(&(v, u)) {
                Some(&d) => labels[d] != labels[c],
                None => true,
            };
            if keep {
                let r = find(&mut comp, c);
                comp_edges.entry(r).or_default().push((u, v));
            }
        }
        let lifted = |r: &[usize], cell: usize| -> Vec<Point3<f64>> {
            let mut out: Vec<Point3<f64>> = r.iter().map(|&v| self.lift(v, cell)).collect();
            dedup_ring(&mut out);
            out
        };
        let mut faces = Vec::new();
        for (&root, edges) in &comp_edges {
            let rings = trace_rings(edges, &self.graph.verts);
            if rings.iter().any(|r| visits_a_vertex_twice(r)) {
                // The group touches itself at a vertex (a pinch: two of its cells meet
                // there with another label between them), and a ring through the
                // pinch twice is not a valid polygon. Its cells become faces of their
                // own: coplanar neighbours, each a simple ring.
                for c in (0..self.graph.cells.len()).filter(|&c| find(&mut comp, c) == root) {
                    let rings = &self.graph.cells[c].rings;
                    if let Some((outer, holes)) = rings.split_first() {
                        faces.push(Face {
                            kind: SurfaceKind::Roof,
                            exterior: lifted(outer, c),
                            interiors: holes.iter().map(|h| lifted(h, c)).collect(),
                        });
                    }
                }
                continue;
            }
            for (outer, holes) in group_rings(rings, &self.graph.verts) {
                faces.push(Face {
                    kind: SurfaceKind::Roof,
                    exterior: lifted(&outer, root),
                    interiors: holes.iter().map(|h| lifted(h, root)).collect(),
                });
            }
        }
        faces
    }

    /// Inner walls, one per edge between cells of different planes that differ in height.
    fn inner_walls(&self) -> Vec<Face> {
        let mut faces = Vec::new();
        for (&(u, v), &cl) in &self.he {
            let Some(cr) = self.he.get(&(v, u)).copied() else {
                continue;
            };
            if u > v || self.labels[cl] == self.labels[cr] {
                continue;
            }
            let (a, b) = (self.graph.verts[u], self.graph.verts[v]);
            let (top_u, top_v) = (self.lift(u, cl), self.lift(v, cl));
            let (bot_u, bot_v) = (self.lift(u, cr), self.lift(v, cr));
            if (top_u.z - bot_u.z).abs() < HEIGHT_TOL / 2.0
                && (top_v.z - bot_v.z).abs() < HEIGHT_TOL / 2.0
            {
                continue;
            }
            // Ring: up the side at u from the right cell to the left, along the left top
            // to v, down the side at v.
            let mut ring = vec![bot_u];
            ring.extend(self.side(u, bot_u.z, top_u.z));
            ring.push(top_u);
            ring.push(top_v);
            ring.extend(self.side(v, top_v.z, bot_v.z));
            ring.push(bot_v);
            dedup_ring(&mut ring);
            if ring.len() < 3 {
                continue;
            }
            // Outward is towards the lower side; the right of u -> v is (dy, -dx).
            let right = Vector3::new(b[1] - a[1], -(b[0] - a[0]), 0.0);
            let left_higher = (top_u.z - bot_u.z) + (top_v.z - bot_v.z) > 0.0;
            let want = if left_higher { right } else { -right };
            faces.push(Face {
                kind: SurfaceKind::Wall,
                exterior: oriented(ring, want),
                interiors: vec![],
            });
        }
        faces
    }

    /// Outer walls along boundary ring `r`: one per run of collinear edges whose inner
    /// vertices carry only the ground and one roof height (so no other face needs the
    /// vertical there).
    fn outer_walls(
        &self,
        r: &[usize],
        crossings: &BTreeMap<(usize, usize), Vec<Point3<f64>>>,
    ) -> Result<Vec<Face>, SolidError> {
        let verts = &self.graph.verts;
        let n = r.len();
        let straight = |i: usize| -> bool {
            let (p, v, q) = (
                verts[r[(i + n - 1) % n]],
                verts[r[i]],
                verts[r[(i + 1) % n]],
            );
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let l = dx.hypot(dy).max(1e-12);
            ((v[0] - p[0]) * dy - (v[1] - p[1]) * dx).abs() / l < 1e-4
                && self.stacks.levels[r[i]].len() == 2
        };
        let Some(start) = (0..n).find(|&i| !straight(i)) else {
            return Err(SolidError::Partition(
                "boundary ring without a corner".to_string(),
            ));
        };
        let mut faces = Vec::new();
        let mut i = start;
        loop {
            // Run from r[i] to the next corner.
            let mut run = vec![r[i]];
            let mut j = (i + 1) % n;
            while straight(j) && j != start {
                run.push(r[j]);
                j = (j + 1) % n;
            }
            run.push(r[j]);
            let cell_of = |k: usize| self.he.get(&(run[k], run[k + 1])).copied().unwrap_or(0);
            let last = run.len() - 1;
            let mut ring: Vec<Point3<f64>> = Vec::new();
            for k in 0..last {
                ring.push(self.ground_pt(run[k]));
                if let Some(cs) = crossings.get(&(run[k], run[k + 1])) {
                    ring.extend(cs.iter().copied());
                }
            }
            let end_g = self.ground_pt(run[last]);
            ring.push(end_g);
            let end_top = self.lift(run[last], cell_of(last - 1));
            ring.extend(self.side(run[last], end_g.z, end_top.z));
            ring.push(end_top);
            for k in (1..last).rev() {
                ring.push(self.lift(run[k], cell_of(k)));
            }
            let start_top = self.lift(run[0], cell_of(0));
            ring.push(start_top);
            ring.extend(self.side(run[0], start_top.z, self.ground_pt(run[0]).z));
            dedup_ring(&mut ring);
            let (a, b) = (verts[run[0]], verts[run[last]]);
            let right = Vector3::new(b[1] - a[1], -(b[0] - a[0]), 0.0);
            if ring.len() >= 3 {
                faces.push(Face {
                    kind: SurfaceKind::Wall,
                    exterior: oriented(ring, right),
                    interiors: vec![],
                });
            }
            i = j;
            if i == start {
                break;
            }
        }
        Ok(faces)
    }

    /// The base: one face per boundary polygon on the terrain, triangulated when it does
    /// not lie within [`BASE_PLANAR_TOL`] of one plane.
    fn base(
        &self,
        rings: Vec<Vec<usize>>,
        crossings: &BTreeMap<(usize, usize), Vec<Point3<f64>>>,
    ) -> Result<Vec<Face>, SolidError> {
        let mut faces = Vec::new();
        for (outer, holes) in group_rings(rings, &self.graph.verts) {
            let expand = |r: &[usize]| -> Vec<Point3<f64>> {
                let mut out = Vec::new();
                for i in 0..r.len() {
                    let (u, v) = (r[i], r[(i + 1) % r.len()]);
                    out.push(self.ground_pt(u));
                    if let Some(cs) = crossings.get(&(u, v)) {
                        out.extend(cs.iter().copied());
                    }
                }
                dedup_ring(&mut out);
                out
            };
            let mut f = Face {
                kind: SurfaceKind::Ground,
                exterior: expand(&outer),
                interiors: holes.iter().map(|h| expand(h)).collect(),
            };
            if is_planar(&f, BASE_PLANAR_TOL) {
                f.exterior.reverse();
                for h in &mut f.interiors {
                    h.reverse();
                }
                faces.push(f);
            } else {
                faces.extend(triangulate_base(&f)?);
            }
        }
        Ok(faces)
    }
}

fn is_planar(f: &Face, tol: f64) -> bool {
    let n = face_area_vector(f);
    let len = n.norm();
    if len < 1e-12 {
        return false;
    }
    let n = n / len;
    let p0 = f.exterior[0];
    let ds: Vec<f64> = std::iter::once(&f.exterior)
        .chain(f.interiors.iter())
        .flatten()
        .map(|p| n.dot(&(p - p0)))
        .collect();
    let lo = ds.iter().cloned().fold(f64::MAX, f64::min);
    let hi = ds.iter().cloned().fold(f64::MIN, f64::max);
    hi - lo <= 2.0 * tol
}

/// Triangulates a base polygon (rings counter-clockwise from above, holes clockwise)
/// into downward-facing triangles on its own vertices.
fn triangulate_base(f: &Face) -> Result<Vec<Face>, SolidError> {
    let rings: Vec<&Vec<Point3<f64>>> = std::iter::once(&f.exterior)
        .chain(f.interiors.iter())
        .collect();
    let plan: Vec<Vec<[f64; 2]>> = rings
        .iter()
        .map(|r| r.iter().map(|p| [p.x, p.y]).collect())
        .collect();
    let flat: Vec<Point3<f64>> = rings.iter().flat_map(|r| r.iter().copied()).collect();
    let tris = triangulate::polygon(&plan).map_err(|e| match e {
        TriangulateError::Crossing => SolidError::Base("base ring edges cross".to_string()),
        TriangulateError::Insert(m) => SolidError::Base(m),
    })?;
    Ok(tris
        .into_iter()
        .map(|t| Face {
            kind: SurfaceKind::Ground,
            exterior: oriented(t.map(|i| flat[i]).to_vec(), Vector3::new(0.0, 0.0, -1.0)),
            interiors: vec![],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::validate::{quantized, validate};
    use crate::geom::FlatGround;
    use crate::recon::arrangement::Cell;

    /// A 10 x 6 m footprint cut at x = 5 into two cells; `extra` vertices are put into
    /// the front edge of the left cell (0, 0) -> (5, 0).
    fn two_cells(extra: &[[f64; 2]]) -> PlanarGraph {
        let mut verts = vec![[0., 0.], [5., 0.], [10., 0.], [10., 6.], [5., 6.], [0., 6.]];
        let mut left = vec![0];
        for p in extra {
            left.push(verts.len());
            verts.push(*p);
        }
        left.extend([1, 4, 5]);
        PlanarGraph {
            verts,
            cells: vec![
                Cell { rings: vec![left] },
                Cell {
                    rings: vec![vec![1, 2, 3, 4]],
                },
            ],
        }
    }

    fn flat_ground() -> LocalGround<'static> {
        static GROUND: FlatGround = FlatGround(0.0);
        LocalGround {
            inner: &GROUND,
            origin: [0.0, 0.0],
        }
    }

    fn codes(s: &Solid) -> Vec<u16> {
        validate(s).iter().map(|e| e.code).collect()
    }

    /// A 4 x 2 m footprint whose raised triangle (label 1) touches the front edge at
    /// (2, 0): the three cells around it (label 0) form one group that pinches there.
    fn pinched() -> PlanarGraph {
        let verts = vec![
            [0., 0.],
            [2., 0.],
            [4., 0.],
            [4., 2.],
            [0., 2.],
            [1., 1.],
            [3., 1.],
        ];
        let cell = |ring: &[usize]| Cell {
            rings: vec![ring.to_vec()],
        };
        PlanarGraph {
            verts,
            cells: vec![
                cell(&[0, 1, 5, 4]),
                cell(&[1, 6, 5]),
                cell(&[1, 2, 3, 6]),
                cell(&[4, 5, 6, 3]),
            ],
        }
    }

    #[test]
    fn a_footprint_corner_survives_a_line_that_meets_the_outline_beside_it() {
        // A line from 2.6 mm beside corner (0, 0) across the square, as a hip line of
        // synth-000010 met its outline: the corner is within millimetres of the
        // segment to that vertex, yet it is the footprint's, and must stay.
        let cell = |ring: &[usize]| Cell {
            rings: vec![ring.to_vec()],
        };
        let graph = PlanarGraph {
            verts: vec![
                [0., 0.],
                [0.0026, 0.],
                [10., 0.],
                [10., 10.],
                [5., 10.],
                [0., 10.],
            ],
            cells: vec![cell(&[0, 1, 4, 5]), cell(&[1, 2, 3, 4])],
        };
        let mut merged = graph.clone();
        merge_close_vertices(&mut merged, MERGE_TOL);
        drop_straight_vertices(&mut merged, STRAIGHT_TOL);
        let used: BTreeSet<usize> = merged.cells.iter().flat_map(|c| c.rings.concat()).collect();
        assert!(used.contains(&0), "{merged:?}");
        assert!(
            !used.contains(&1),
            "the line's end joins the corner: {merged:?}"
        );
        let mut dropped = graph;
        drop_straight_vertices(&mut dropped, STRAIGHT_TOL);
        assert!(dropped.cells[0].rings[0].contains(&0), "{dropped:?}");
    }

    #[test]
    fn a_roof_group_that_touches_itself_at_a_vertex_gives_valid_faces() {
        // Amsterdam-West footprint 14 (plane_min_area_m2 1.0): one polygon for the
        // group would pass through the pinch twice (104) and cost the building its
        // LoD2.2 and its LoD1.3.
        let planes = [RoofPlane::flat(3.0), RoofPlane::flat(4.0)];
        let s = extrude(&pinched(), &[0, 1, 0, 0], &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        let roofs = s.faces.iter().filter(|f| f.kind == SurfaceKind::Roof);
        let area: f64 = roofs.map(|f| face_area_vector(f).z).sum();
        assert!(
            (area - 8.0).abs() < 1e-9,
            "the roofs cover the footprint: {area}"
        );
    }

    #[test]
    fn two_cells_at_two_heights_give_a_closed_solid_with_the_step_wall() {
        let planes = [RoofPlane::flat(3.0), RoofPlane::flat(5.0)];
        let s = extrude(&two_cells(&[]), &[0, 1], &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        let walls: Vec<&Face> = s
            .faces
            .iter()
            .filter(|f| f.kind == SurfaceKind::Wall)
            .collect();
        let step: Vec<&&Face> = walls
            .iter()
            .filter(|f| f.exterior.iter().all(|p| p.x == 5.0))
            .collect();
        assert_eq!(step.len(), 1, "one wall stands at the step");
        let zs: Vec<f64> = step[0].exterior.iter().map(|p| p.z).collect();
        assert_eq!(zs.iter().cloned().fold(f64::MAX, f64::min), 3.0);
        assert_eq!(zs.iter().cloned().fold(f64::MIN, f64::max), 5.0);
        // The step wall looks towards the lower cell (-x).
        assert!(face_area_vector(step[0]).x < 0.0);
        let volume = crate::geom::validate::signed_volume(&s);
        assert!((volume - (5.0 * 6.0 * 3.0 + 5.0 * 6.0 * 5.0)).abs() < 1e-9);
    }

    #[test]
    fn cells_of_one_plane_leave_no_vertex_where_they_meet_the_outline() {
        let planes = [RoofPlane::flat(3.0)];
        let s = extrude(&two_cells(&[]), &[0, 0], &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        assert_eq!(s.faces.len(), 6);
        assert!(!s
            .faces
            .iter()
            .flat_map(|f| f.exterior.iter())
            .any(|p| p.x == 5.0));
    }

    #[test]
    fn a_roof_below_the_ground_is_refused() {
        let planes = [RoofPlane::flat(3.0), RoofPlane::flat(0.02)];
        let e = extrude(&two_cells(&[]), &[0, 1], &planes, &flat_ground());
        assert!(
            matches!(e, Err(SolidError::RoofBelowGround { .. })),
            "{e:?}"
        );
    }

    /// A sloped roof (rising 0.6 m per metre in y, from 3 m) over the left cell, whose
    /// front edge has three vertices 2 cm apart near x = 2.5, the middle one 0.8 mm out
    /// of line: the kind of ring val3dity rejected on the independent town.
    fn kinked() -> (PlanarGraph, [RoofPlane; 2]) {
        let graph = two_cells(&[[2.48, 0.0], [2.5, -0.0008], [2.52, 0.0]]);
        let slope = RoofPlane {
            c: [0.0, 0.0, 3.0],
            g: [0.0, 0.6],
            inliers: Vec::new(),
        };
        (graph, [slope, RoofPlane::flat(2.0)])
    }

    #[test]
    fn near_collinear_vertices_are_dropped_from_every_face_and_the_solid_stays_closed() {
        let (graph, planes) = kinked();
        let s = extrude(&graph, &[0, 1], &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        assert!(codes(&quantized(&s, 1e-3)).is_empty());
        let near_kink = |p: &Point3<f64>| (p.x - 2.5).abs() < 0.05 && p.y < 0.01;
        assert!(!s
            .faces
            .iter()
            .flat_map(|f| f.exterior.iter())
            .any(near_kink));
    }

    #[test]
    fn without_the_cleaning_the_kinked_roof_fails_204() {
        // The same extrusion with the cleaning switched off (a zero tolerance keeps
        // every vertex) shows what val3dity saw: the millimetre file fails 204.
        let (graph, planes) = kinked();
        let mut kept = graph.clone();
        drop_straight_vertices(&mut kept, 0.0);
        assert_eq!(kept, graph);
        let s = extrude_with(&graph, &[0, 1], &planes, &flat_ground(), 0.0, 0.0, 0.0)
            .expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        assert!(codes(&quantized(&s, 1e-3)).contains(&204));
    }

    /// Delft 503100000026307 at millimetres (local to (84929, 447603)): a 53 degree roof
    /// (label 0) along the eave T -> E keeps a spike 4 cm wide whose inner side is a run
    /// of vertices on one contour, `r1` to `r4`, where the walls to the lower flat roofs
    /// behind (labels 1 and 2) meet it. They are in line; rounded to the millimetre,
    /// `r3` moves 0.6 mm out of it, away from the eave.
    fn spike() -> (PlanarGraph, [RoofPlane; 3]) {
        let verts = vec![
            [0.159, 0.393],       // 0 T, eave start
            [8.252, 8.452],       // 1 E, eave end
            [6.841, 9.869],       // 2
            [-1.252, 1.81],       // 3
            [2.078, 2.355202],    // 4 r1
            [2.248, 2.528],       // 5 r2
            [2.379419, 2.661582], // 6 r3
            [2.491, 2.775],       // 7 r4
            [0.692, 3.747],       // 8
            [0.864, 3.918],       // 9
            [0.997, 4.05],        // 10
        ];
        let cell = |ring: &[usize]| Cell {
            rings: vec![ring.to_vec()],
        };
        let graph = PlanarGraph {
            verts,
            cells: vec![
                cell(&[0, 1, 2, 7, 6, 5, 4]),
                cell(&[0, 4, 8, 3]),
                cell(&[4, 5, 9, 8]),
                cell(&[5, 6, 10, 9]),
                cell(&[6, 7, 2, 10]),
            ],
        };
        let slope = RoofPlane {
            c: [2.248, 2.528, 10.015],
            g: [-0.946, 0.9307],
            inliers: Vec::new(),
        };
        (graph, [slope, RoofPlane::flat(3.0), RoofPlane::flat(5.0)])
    }

    const SPIKE_LABELS: [usize; 5] = [0, 1, 2, 1, 2];

    #[test]
    fn a_thin_spike_along_the_outline_is_valid_at_millimetres() {
        let (graph, planes) = spike();
        let s = extrude(&graph, &SPIKE_LABELS, &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        let mm = quantized(&s, 1e-3);
        assert!(codes(&mm).is_empty(), "{:?}", validate(&mm));
        // The roof along the eave has T, E and the feet of r1 to r4.
        let sloped = s
            .faces
            .iter()
            .filter(|f| f.exterior.iter().all(|p| p.z > 6.0));
        let on_eave = sloped
            .flat_map(|f| f.exterior.iter())
            .filter(|p| seg_point_dist([p.x, p.y], [0.159, 0.393], [8.252, 8.452]) < 1e-9);
        assert_eq!(on_eave.count(), 6);
    }

    #[test]
    fn without_the_feet_the_spike_fails_204_at_millimetres() {
        let (graph, planes) = spike();
        let s = extrude_with(
            &graph,
            &SPIKE_LABELS,
            &planes,
            &flat_ground(),
            MERGE_TOL,
            STRAIGHT_TOL,
            0.0,
        )
        .expect("extrudes");
        assert!(codes(&quantized(&s, 1e-3)).contains(&204));
    }

    /// A 10 x 6 m hip-like roof whose four cells meet at two vertices 1 cm apart
    /// (`P` and `Q`), as three nearly concurrent lines leave them.
    fn near_concurrent() -> (PlanarGraph, [RoofPlane; 4]) {
        let verts = vec![
            [0., 0.],
            [10., 0.],
            [10., 6.],
            [0., 6.],
            [5.0, 3.0],
            [5.01, 3.0],
        ];
        let ring = |r: &[usize]| Cell {
            rings: vec![r.to_vec()],
        };
        let graph = PlanarGraph {
            verts,
            cells: vec![
                ring(&[0, 1, 5, 4]),
                ring(&[1, 2, 5]),
                ring(&[2, 3, 4, 5]),
                ring(&[3, 0, 4]),
            ],
        };
        let plane = |g: [f64; 2]| RoofPlane {
            c: [5.0, 3.0, 6.0],
            g,
            inliers: Vec::new(),
        };
        let planes = [
            plane([0.0, 0.8]),
            plane([-0.8, 0.0]),
            plane([0.0, -0.8]),
            plane([0.8, 0.0]),
        ];
        (graph, planes)
    }

    #[test]
    fn vertices_a_centimetre_apart_become_one_and_the_cells_still_tile_the_footprint() {
        let (mut graph, _) = near_concurrent();
        merge_close_vertices(&mut graph, MERGE_TOL);
        let used: BTreeSet<usize> = graph
            .cells
            .iter()
            .flat_map(|c| c.rings.iter().flatten().copied())
            .collect();
        assert_eq!(used.len(), 5, "P and Q are one vertex: {graph:?}");
        let area: f64 = (0..graph.cells.len()).map(|c| graph.cell_area(c)).sum();
        assert!(
            (area - 60.0).abs() < 1e-9,
            "the cells cover the footprint: {area}"
        );
        assert!(graph.cells.iter().all(|c| c.rings[0].len() >= 3));
    }

    #[test]
    fn the_merged_roof_is_closed_and_valid_at_millimetre_coordinates() {
        let (graph, planes) = near_concurrent();
        let s = extrude(&graph, &[0, 1, 2, 3], &planes, &flat_ground()).expect("extrudes");
        assert!(codes(&s).is_empty(), "{:?}", validate(&s));
        assert!(codes(&quantized(&s, 1e-3)).is_empty());
        let near_centre = |p: &Point3<f64>| (p.x - 5.005).abs() < 0.02 && (p.y - 3.0).abs() < 0.02;
        let centre: BTreeSet<[u64; 2]> = s
            .faces
            .iter()
            .flat_map(|f| f.exterior.iter())
            .filter(|p| near_centre(p))
            .map(|p| [p.x.to_bits(), p.y.to_bits()])
            .collect();
        assert_eq!(centre.len(), 1, "one apex, not two");
    }

    #[test]
    fn an_outline_vertex_keeps_its_place_when_an_inner_one_joins_it() {
        // The inner end of a line stopping 1 cm short of a footprint corner.
        let verts = vec![[0., 0.], [10., 0.], [10., 6.], [0., 6.], [0.01, 0.005]];
        let mut graph = PlanarGraph {
            verts,
            cells: vec![
                Cell {
                    rings: vec![vec![0, 1, 2, 4]],
                },
                Cell {
                    rings: vec![vec![4, 2, 3, 0]],
                },
            ],
        };
        merge_close_vertices(&mut graph, MERGE_TOL);
        assert_eq!(
            graph.cells[0].rings[0],
            vec![0, 1, 2],
            "the inner vertex went: {graph:?}"
        );
        assert_eq!(graph.cells[1].rings[0], vec![0, 2, 3]);
        assert_eq!(graph.verts[0], [0.0, 0.0]);
    }
}
