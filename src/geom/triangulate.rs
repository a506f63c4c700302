//! Constrained triangulation of a polygon with holes in the plane, the one val3dity
//! does of every face before its normals test (204) and the one `recon::solid` does of
//! a base that does not lie in one plane.
//!
//! Every ring edge is a constraint; the triangles kept are those an odd number of
//! constraint edges away from the outside (a 0-1 breadth-first search over the
//! triangles), so holes are left out and no centroid test is needed, which fails on the
//! slivers collinear boundary vertices produce.

use std::collections::{BTreeMap, VecDeque};

use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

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
