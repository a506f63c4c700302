//! [`prism`]: a footprint extruded between two heights, a closed, outward-oriented
//! LoD1.2 solid with Ground, Wall and Roof faces (the queue benchmark stores these).

use geo::orient::{Direction, Orient};
use geo::MultiPolygon;
use nalgebra::Point3;

use super::{Face, Solid, SurfaceKind};

/// The prism of `footprint` between heights `z0 < z1`: for each polygon a ground face,
/// a roof face and one wall per ring edge, all facing outwards.
pub fn prism(footprint: &MultiPolygon<f64>, z0: f64, z1: f64) -> Result<Solid, String> {
    // Exterior rings counter-clockwise, holes clockwise: then the right of every edge
    // is outside the solid, which fixes the wall orientation for both.
    let oriented = footprint.orient(Direction::Default);
    let mut faces = Vec::new();
    for (pi, poly) in oriented.0.iter().enumerate() {
        let rings: Vec<Vec<[f64; 2]>> = std::iter::once(poly.exterior())
            .chain(poly.interiors())
            .map(|r| open_ring(&r.0.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>()))
            .collect();
        for (ri, r) in rings.iter().enumerate() {
            if r.len() < 3 {
                return Err(format!(
                    "polygon {pi} ring {ri} has {} distinct vertices",
                    r.len()
                ));
            }
        }
        let at = |r: &[[f64; 2]], z: f64| -> Vec<Point3<f64>> {
            r.iter().map(|p| Point3::new(p[0], p[1], z)).collect()
        };
        let rev = |r: &[[f64; 2]], z: f64| -> Vec<Point3<f64>> {
            r.iter().rev().map(|p| Point3::new(p[0], p[1], z)).collect()
        };
        faces.push(Face {
            kind: SurfaceKind::Ground,
            exterior: rev(&rings[0], z0),
            interiors: rings[1..].iter().map(|r| rev(r, z0)).collect(),
        });
        faces.push(Face {
            kind: SurfaceKind::Roof,
            exterior: at(&rings[0], z1),
            interiors: rings[1..].iter().map(|r| at(r, z1)).collect(),
        });
        for r in &rings {
            for (i, a) in r.iter().enumerate() {
                let b = r[(i + 1) % r.len()];
                faces.push(Face {
                    kind: SurfaceKind::Wall,
                    exterior: vec![
                        Point3::new(a[0], a[1], z0),
                        Point3::new(b[0], b[1], z0),
                        Point3::new(b[0], b[1], z1),
                        Point3::new(a[0], a[1], z1),
                    ],
                    interiors: Vec::new(),
                });
            }
        }
    }
    if faces.is_empty() {
        return Err("footprint has no polygons".into());
    }
    Ok(Solid { faces })
}

/// Drops the closing vertex and consecutive duplicates.
fn open_ring(r: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(r.len());
    for p in r {
        if out.last() != Some(p) {
            out.push(*p);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;
    use std::collections::BTreeMap;

    fn key(p: &Point3<f64>) -> [i64; 3] {
        [(p.x * 1e6) as i64, (p.y * 1e6) as i64, (p.z * 1e6) as i64]
    }

    /// Every directed edge is matched by its reverse exactly once: closed and
    /// consistently oriented.
    fn assert_closed(s: &Solid) {
        let mut edges: BTreeMap<([i64; 3], [i64; 3]), i32> = BTreeMap::new();
        for f in &s.faces {
            for r in std::iter::once(&f.exterior).chain(&f.interiors) {
                for i in 0..r.len() {
                    let (a, b) = (key(&r[i]), key(&r[(i + 1) % r.len()]));
                    *edges.entry((a, b)).or_default() += 1;
                }
            }
        }
        for ((a, b), n) in &edges {
            assert_eq!(*n, 1, "edge {a:?}->{b:?} used {n} times");
            assert_eq!(
                edges.get(&(*b, *a)),
                Some(&1),
                "edge {a:?}->{b:?} has no twin"
            );
        }
    }

    /// Signed volume by the divergence theorem; positive when faces face outwards.
    fn volume(s: &Solid) -> f64 {
        let mut v = 0.0;
        for f in &s.faces {
            for r in std::iter::once(&f.exterior).chain(&f.interiors) {
                for i in 1..r.len().saturating_sub(1) {
                    v += r[0].coords.dot(&r[i].coords.cross(&r[i + 1].coords)) / 6.0;
                }
            }
        }
        v
    }

    #[test]
    fn the_prism_is_closed_outward_and_between_the_heights() {
        // Clockwise on purpose, with a hole: orientation must be fixed by prism.
        let p = polygon!(
            exterior: [(x: 0.0, y: 0.0), (x: 0.0, y: 8.0), (x: 10.0, y: 8.0), (x: 10.0, y: 0.0), (x: 0.0, y: 0.0)],
            interiors: [[(x: 4.0, y: 3.0), (x: 6.0, y: 3.0), (x: 6.0, y: 5.0), (x: 4.0, y: 5.0), (x: 4.0, y: 3.0)]],
        );
        let s = prism(&MultiPolygon(vec![p]), 1.0, 10.0).unwrap();
        assert_closed(&s);
        assert!((volume(&s) - 76.0 * 9.0).abs() < 1e-6, "{}", volume(&s));
        let kinds = |k| s.faces.iter().filter(|f| f.kind == k).count();
        assert_eq!(
            (
                kinds(SurfaceKind::Ground),
                kinds(SurfaceKind::Roof),
                kinds(SurfaceKind::Wall)
            ),
            (1, 1, 8)
        );
    }

    #[test]
    fn a_ring_of_two_distinct_vertices_is_refused() {
        let p = polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 1.0, y: 0.0), (x: 0.0, y: 0.0)];
        let e = prism(&MultiPolygon(vec![p]), 0.0, 1.0).unwrap_err();
        assert_eq!(e, "polygon 0 ring 0 has 2 distinct vertices");
    }
}
