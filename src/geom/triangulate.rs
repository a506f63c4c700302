//! Constrained triangulation of a polygon with holes in the plane, the one val3dity
//! does of every face before its normals test (204) and the one `recon::solid` does of
//! a base that does not lie in one plane.
//!
//! Every ring edge is a constraint; the triangles kept are those an odd number of
//! constraint edges away from the outside (a 0-1 breadth-first search over the
//! triangles), so holes are left out and no centroid test is needed, which fails on the
//! slivers collinear boundary vertices produce.

use std::collections::{BTreeMap, VecDeque};

use geo::{Coord, LineString, Polygon, TriangulateEarcut};
use nalgebra::Point3;
use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::predicates::face_area_vector;
use super::Face;

/// Why a polygon could not be triangulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TriangulateError {
    /// A vertex spade refuses (not finite, or too large).
    #[error("{0}")]
    Insert(String),
    /// Two ring edges cross, so the rings are not a polygon.
    #[error("ring edges cross")]
    Crossing,
}

/// Triangles of the polygon whose rings are `rings` (exterior first, then holes; open
/// rings, either orientation), as indices into the rings' vertices counted ring after
/// ring, each triangle counter-clockwise. Vertices at the same position are one vertex
/// (the index is that of its last occurrence).
///
/// ```
/// use tetto::geom::triangulate::polygon;
/// let square = vec![vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]];
/// assert_eq!(polygon(&square).expect("a square").len(), 2);
/// let hole = vec![[0.4, 0.4], [0.4, 0.6], [0.6, 0.6], [0.6, 0.4]];
/// assert_eq!(polygon(&[square[0].clone(), hole]).expect("a square with a hole").len(), 8);
/// ```
pub fn polygon(rings: &[Vec<[f64; 2]>]) -> Result<Vec<[usize; 3]>, TriangulateError> {
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut index_of: BTreeMap<FixedVertexHandle, usize> = BTreeMap::new();
    let mut handles: Vec<Vec<FixedVertexHandle>> = Vec::with_capacity(rings.len());
    let mut next = 0;
    for ring in rings {
        let mut hs = Vec::with_capacity(ring.len());
        for p in ring {
            let h = cdt
                .insert(Point2::new(p[0], p[1]))
                .map_err(|e| TriangulateError::Insert(format!("{e:?}")))?;
            index_of.insert(h, next);
            next += 1;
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
                return Err(TriangulateError::Crossing);
            }
            cdt.add_constraint(a, b);
        }
    }
    let depth = constraint_depth(&cdt);
    Ok(cdt
        .inner_faces()
        .filter(|f| depth[f.fix().index()] % 2 == 1)
        .filter_map(|f| {
            let [a, b, c] = f.vertices().map(|v| index_of.get(&v.fix()).copied());
            Some([a?, b?, c?])
        })
        .collect())
}

/// A face's ring without its closing vertex, if it repeats the first.
fn open_ring(ring: &[Point3<f64>]) -> &[Point3<f64>] {
    match ring {
        [first, .., last] if first == last => &ring[..ring.len() - 1],
        _ => ring,
    }
}

/// The vertices of a face, exterior then holes, each ring open: the vertices that
/// [`face_triangles`] indexes.
pub fn face_vertices(face: &Face) -> impl Iterator<Item = &Point3<f64>> {
    std::iter::once(&face.exterior)
        .chain(&face.interiors)
        .flat_map(|r| open_ring(r).iter())
}

/// Triangles of a planar 3D face, holes left out (earcut in the face's dominant
/// projection plane), as indices into [`face_vertices`], each wound like the face so
/// its normal points the face's way. `None` when the face has no area or earcut drops
/// vertices.
///
/// ```
/// use nalgebra::Point3;
/// use tetto::geom::{triangulate::face_triangles, Face, SurfaceKind};
/// let p = |x: f64, z: f64| Point3::new(x, 0.0, z);
/// // A wall facing -y: an L-shaped (non-convex) outline, which a fan would get wrong.
/// let wall = Face {
///     kind: SurfaceKind::Wall,
///     exterior: vec![p(0.0, 0.0), p(2.0, 0.0), p(2.0, 1.0), p(1.0, 1.0), p(1.0, 2.0), p(0.0, 2.0)],
///     interiors: vec![],
/// };
/// assert_eq!(face_triangles(&wall).expect("a polygon").len(), 4);
/// ```
pub fn face_triangles(face: &Face) -> Option<Vec<[usize; 3]>> {
    let normal = face_area_vector(face);
    let axis = (0..3).max_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs()))?;
    if normal[axis] == 0.0 {
        return None;
    }
    let (u, v) = match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let all: Vec<&Point3<f64>> = face_vertices(face).collect();
    let line = |r: &[Point3<f64>]| {
        LineString(
            open_ring(r)
                .iter()
                .map(|p| Coord { x: p[u], y: p[v] })
                .collect(),
        )
    };
    let poly = Polygon::new(
        line(&face.exterior),
        face.interiors.iter().map(|r| line(r)).collect(),
    );
    let raw = poly.earcut_triangles_raw();
    if raw.vertices.len() != all.len() {
        return None;
    }
    let mut tris = Vec::with_capacity(raw.triangle_indices.len() / 3);
    for t in raw.triangle_indices.chunks_exact(3) {
        let mut tri = [t[0], t[1], t[2]];
        let (a, b, c) = (all.get(tri[0])?, all.get(tri[1])?, all.get(tri[2])?);
        if (*b - *a).cross(&(*c - *a)).dot(&normal) < 0.0 {
            tri.swap(1, 2);
        }
        tris.push(tri);
    }
    if tris.is_empty() {
        return None;
    }
    Some(tris)
}

/// For every face of `cdt` (by index), the fewest constraint edges crossed to reach it
/// from the outer face.
fn constraint_depth(cdt: &ConstrainedDelaunayTriangulation<Point2<f64>>) -> Vec<u32> {
    let mut depth: Vec<u32> = vec![u32::MAX; cdt.num_all_faces()];
    let mut queue: VecDeque<(usize, u32)> = VecDeque::new();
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
    let inner: BTreeMap<usize, FixedFaceHandle<InnerTag>> = cdt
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
    depth
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_shape_gives_four_counter_clockwise_triangles_inside_it() {
        let l = vec![vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ]];
        let tris = polygon(&l).expect("an L");
        assert_eq!(tris.len(), 4);
        let area: f64 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| l[0][i]);
                ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
            })
            .inspect(|a| assert!(*a > 0.0))
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
    }

    #[test]
    fn crossing_rings_are_refused() {
        let bow = vec![vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]];
        assert_eq!(polygon(&bow), Err(TriangulateError::Crossing));
    }
}
