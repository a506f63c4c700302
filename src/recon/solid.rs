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
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::arrangement::PlanarGraph;
use super::planes::RoofPlane;
use crate::geom::{validate::area_vector, Face, Ground, Solid, SurfaceKind};

/// Heights at one vertex closer than this become one vertex, in metres.
pub const HEIGHT_TOL: f64 = 1e-3;
/// A base whose vertices stay within this distance of one plane is one face, in metres.
pub const BASE_PLANAR_TOL: f64 = 5e-4;
/// The smallest roof height above the ground the extrusion accepts, in metres.
pub const MIN_ROOF_ABOVE_GROUND: f64 = 0.05;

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
) -> Result<(), SolidError> {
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

pub(crate) fn ring_area(ring: &[usize], verts: &[[f64; 2]]) -> f64 {
    let mut a = 0.0;
    for i in 0..ring.len() {
        let p = verts[ring[i]];
        let q = verts[ring[(i + 1) % ring.len()]];
        a += p[0] * q[1] - q[0] * p[1];
    }
    a / 2.0
}

pub(crate) fn point_in_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = ring.len();
    for i in 0..n {
        let a = ring[i];
        let b = ring[(i + 1) % n];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if x > p[0] {
                inside = !inside;
            }
        }
    }
    inside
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

/// A closure giving the terrain height at local `(x, y)`.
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
    if area_vector(&f).dot(&want) < 0.0 {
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
    let mut graph = graph.clone();
    split_crossings(&mut graph, labels, planes)?;
    let he = half_edges(&graph)?;
    let nv = graph.verts.len();

    // Cells at each vertex and outer-boundary vertices.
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
    let stacks = Stacks::new(raw);
    let lift = |v: usize, c: usize| -> Point3<f64> {
        let p = graph.verts[v];
        Point3::new(p[0], p[1], stacks.level(v, planes[labels[c]].z(p[0], p[1])))
    };
    let ground_pt = |v: usize| -> Point3<f64> {
        let p = graph.verts[v];
        Point3::new(p[0], p[1], stacks.level(v, ground_z[v]))
    };

    let mut faces = Vec::new();

    // Roofs: connected components of same-label cells.
    let nc = graph.cells.len();
    let mut comp: Vec<usize> = (0..nc).collect();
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
    for (&(u, v), &c) in &he {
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
    for (&(u, v), &c) in &he {
        let keep = match he.get(&(v, u)) {
            Some(&d) => labels[d] != labels[c],
            None => true,
        };
        if keep {
            let r = find(&mut comp, c);
            comp_edges.entry(r).or_default().push((u, v));
        }
    }
    for (root, edges) in &comp_edges {
        let cell = *root;
        let rings = trace_rings(edges, &graph.verts);
        for (outer, holes) in group_rings(rings, &graph.verts) {
            let mut ext: Vec<Point3<f64>> = outer.iter().map(|&v| lift(v, cell)).collect();
            dedup_ring(&mut ext);
            let ints = holes
                .iter()
                .map(|h| {
                    let mut r: Vec<Point3<f64>> = h.iter().map(|&v| lift(v, cell)).collect();
                    dedup_ring(&mut r);
                    r
                })
                .collect();
            faces.push(Face {
                kind: SurfaceKind::Roof,
                exterior: ext,
                interiors: ints,
            });
        }
    }

    // Inner walls, one per edge between cells of different planes.
    for (&(u, v), &cl) in &he {
        let Some(cr) = he.get(&(v, u)).copied() else {
            continue;
        };
        if u > v || labels[cl] == labels[cr] {
            continue;
        }
        let (a, b) = (graph.verts[u], graph.verts[v]);
        let (top_u, top_v) = (lift(u, cl), lift(v, cl));
        let (bot_u, bot_v) = (lift(u, cr), lift(v, cr));
        if (top_u.z - bot_u.z).abs() < HEIGHT_TOL / 2.0
            && (top_v.z - bot_v.z).abs() < HEIGHT_TOL / 2.0
        {
            continue;
        }
        // Ring: up the side at u from the right cell to the left, along the left top to
        // v, down the side at v.
        let mut ring = vec![bot_u];
        for z in stacks.between(u, bot_u.z, top_u.z) {
            ring.push(Point3::new(a[0], a[1], z));
        }
        ring.push(top_u);
        ring.push(top_v);
        for z in stacks.between(v, top_v.z, bot_v.z) {
            ring.push(Point3::new(b[0], b[1], z));
        }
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

    // Outer walls: one per run of collinear boundary edges whose inner vertices carry
    // only the ground and one roof height (so no other face needs the vertical there).
    let boundary: Vec<(usize, usize)> = he
        .keys()
        .filter(|(u, v)| !he.contains_key(&(*v, *u)))
        .copied()
        .collect();
    let mut crossings: BTreeMap<(usize, usize), Vec<Point3<f64>>> = BTreeMap::new();
    for &(u, v) in &boundary {
        crossings.insert((u, v), ground.crossings(graph.verts[u], graph.verts[v]));
    }
    let rings = trace_rings(&boundary, &graph.verts);
    for r in &rings {
        let n = r.len();
        let straight = |i: usize| -> bool {
            let (p, v, q) = (
                graph.verts[r[(i + n - 1) % n]],
                graph.verts[r[i]],
                graph.verts[r[(i + 1) % n]],
            );
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let l = dx.hypot(dy).max(1e-12);
            ((v[0] - p[0]) * dy - (v[1] - p[1]) * dx).abs() / l < 1e-4
                && stacks.levels[r[i]].len() == 2
        };
        let Some(start) = (0..n).find(|&i| !straight(i)) else {
            return Err(SolidError::Partition(
                "boundary ring without a corner".to_string(),
            ));
        };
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
            let cell_of = |k: usize| he.get(&(run[k], run[k + 1])).copied().unwrap_or(0);
            let last = run.len() - 1;
            let mut ring: Vec<Point3<f64>> = Vec::new();
            for k in 0..last {
                ring.push(ground_pt(run[k]));
                if let Some(cs) = crossings.get(&(run[k], run[k + 1])) {
                    ring.extend(cs.iter().copied());
                }
            }
            let end_g = ground_pt(run[last]);
            ring.push(end_g);
            let end_top = lift(run[last], cell_of(last - 1));
            let ev = graph.verts[run[last]];
            for z in stacks.between(run[last], end_g.z, end_top.z) {
                ring.push(Point3::new(ev[0], ev[1], z));
            }
            ring.push(end_top);
            for k in (1..last).rev() {
                ring.push(lift(run[k], cell_of(k)));
            }
            let start_top = lift(run[0], cell_of(0));
            ring.push(start_top);
            let sv = graph.verts[run[0]];
            for z in stacks.between(run[0], start_top.z, ground_pt(run[0]).z) {
                ring.push(Point3::new(sv[0], sv[1], z));
            }
            dedup_ring(&mut ring);
            let (a, b) = (graph.verts[run[0]], graph.verts[run[last]]);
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
    }

    // Base.
    for (outer, holes) in group_rings(rings, &graph.verts) {
        let expand = |r: &[usize]| -> Vec<Point3<f64>> {
            let mut out = Vec::new();
            for i in 0..r.len() {
                let (u, v) = (r[i], r[(i + 1) % r.len()]);
                out.push(ground_pt(u));
                if let Some(cs) = crossings.get(&(u, v)) {
                    out.extend(cs.iter().copied());
                }
            }
            dedup_ring(&mut out);
            out
        };
        let ext = expand(&outer);
        let ints: Vec<Vec<Point3<f64>>> = holes.iter().map(|h| expand(h)).collect();
        let mut f = Face {
            kind: SurfaceKind::Ground,
            exterior: ext,
            interiors: ints,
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
    Ok(Solid { faces })
}

fn is_planar(f: &Face, tol: f64) -> bool {
    let n = area_vector(f);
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
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut zs: BTreeMap<spade::handles::FixedVertexHandle, Point3<f64>> = BTreeMap::new();
    let rings: Vec<&Vec<Point3<f64>>> = std::iter::once(&f.exterior)
        .chain(f.interiors.iter())
        .collect();
    let mut handles: Vec<Vec<spade::handles::FixedVertexHandle>> = Vec::new();
    for ring in &rings {
        let mut hs = Vec::new();
        for p in ring.iter() {
            let h = cdt
                .insert(Point2::new(p.x, p.y))
                .map_err(|e| SolidError::Base(format!("{e:?}")))?;
            zs.insert(h, *p);
            hs.push(h);
        }
        handles.push(hs);
    }
    for hs in &handles {
        for i in 0..hs.len() {
            let (a, b) = (hs[i], hs[(i + 1) % hs.len()]);
            if a == b {
                continue;
            }
            if !cdt.can_add_constraint(a, b) {
                return Err(SolidError::Base("base ring edges cross".to_string()));
            }
            cdt.add_constraint(a, b);
        }
    }
    // Inside = crossed an odd number of constraint edges from the outer face (a 0-1
    // breadth-first search); a centroid test fails on the slivers that collinear
    // boundary vertices produce.
    let n = cdt.num_all_faces();
    let mut depth: Vec<u32> = vec![u32::MAX; n];
    let mut queue: std::collections::VecDeque<(usize, u32)> = std::collections::VecDeque::new();
    for f in cdt.inner_faces() {
        for e in f.adjacent_edges() {
            if e.rev().face().fix().is_outer() {
                let d = u32::from(e.is_constraint_edge());
                let idx = f.fix().index();
                if d < depth[idx] {
                    depth[idx] = d;
                    if d == 0 {
                        queue.push_front((idx, d));
                    } else {
                        queue.push_back((idx, d));
                    }
                }
            }
        }
    }
    let inner: BTreeMap<usize, spade::handles::FixedFaceHandle<spade::handles::InnerTag>> = cdt
        .inner_faces()
        .map(|f| (f.fix().index(), f.fix()))
        .collect();
    while let Some((idx, d)) = queue.pop_front() {
        if d > depth[idx] {
            continue;
        }
        let Some(&fh) = inner.get(&idx) else { continue };
        for e in cdt.face(fh).adjacent_edges() {
            let Some(g) = e.rev().face().fix().as_inner() else {
                continue;
            };
            let nd = d + u32::from(e.is_constraint_edge());
            let gi = g.index();
            if nd < depth[gi] {
                depth[gi] = nd;
                if nd == d {
                    queue.push_front((gi, nd));
                } else {
                    queue.push_back((gi, nd));
                }
            }
        }
    }
    let mut out = Vec::new();
    for face in cdt.inner_faces() {
        if depth[face.fix().index()] % 2 == 0 {
            continue;
        }
        let vs = face.vertices();
        let ps: Vec<Point3<f64>> = vs
            .iter()
            .filter_map(|v| zs.get(&v.fix()).copied())
            .collect();
        if ps.len() != 3 {
            return Err(SolidError::Base(
                "triangle vertex without height".to_string(),
            ));
        }
        let tri = oriented(ps, Vector3::new(0.0, 0.0, -1.0));
        out.push(Face {
            kind: SurfaceKind::Ground,
            exterior: tri,
            interiors: vec![],
        });
    }
    Ok(out)
}
