//! [`Lod12Extrusion`]: the default reconstructor until `recon` lands. The footprint is
//! extruded from a flat base to one roof height: a closed, outward-oriented LoD1.2 prism
//! with Ground, Wall and Roof faces.
//!
//! Base: 5th percentile of the ground points (class 2), or 0 without any. Roof: 70th
//! percentile of the building points (class 6). No points at all is a permanent
//! failure ("no points"), as is a footprint without building points or with a ring of
//! fewer than three distinct vertices.

use geo::orient::{Direction, Orient};
use geo::{Area, MultiPolygon};
use nalgebra::Point3;

use super::{JobError, Reconstruct};
use crate::db::inputs::BuildingInputs;
use crate::db::store::{BuildingAttrs, BuildingModel, Lod};
use crate::geom::{class, Face, Solid, SurfaceKind};

/// Percentile of the ground points taken as the base height.
pub const BASE_PERCENTILE: f64 = 5.0;
/// Percentile of the building points taken as the roof height.
pub const ROOF_PERCENTILE: f64 = 70.0;

/// Footprint extruded from the ground to the 70th percentile of its roof points.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lod12Extrusion;

impl Reconstruct for Lod12Extrusion {
    fn reconstruct(
        &self,
        input: &BuildingInputs,
        _params: &serde_json::Value,
    ) -> Result<BuildingModel, JobError> {
        let id = input.footprint_id;
        if input.points.is_empty() {
            return Err(JobError::NoPoints { id });
        }
        let mut ground: Vec<f64> = input
            .points
            .iter()
            .filter(|p| p.class == class::GROUND)
            .map(|p| p.z)
            .collect();
        let mut roof: Vec<f64> = input
            .points
            .iter()
            .filter(|p| p.class == class::BUILDING)
            .map(|p| p.z)
            .collect();
        if roof.is_empty() {
            return Err(JobError::Permanent(format!(
                "footprint {id}: no building points (class 6) among {} points",
                input.points.len()
            )));
        }
        ground.sort_by(f64::total_cmp);
        roof.sort_by(f64::total_cmp);
        let (base, ground_source) = match percentile(&ground, BASE_PERCENTILE) {
            Some(z) => (z, "ground points"),
            None => (0.0, "fallback"),
        };
        let top = percentile(&roof, ROOF_PERCENTILE).unwrap_or(base);
        if top <= base {
            return Err(JobError::Permanent(format!(
                "footprint {id}: roof height {top:.2} m is not above the ground at {base:.2} m"
            )));
        }
        let solid = extrude(&input.footprint, base, top)
            .map_err(|e| JobError::Permanent(format!("footprint {id}: {e}")))?;
        let area = input.footprint.unsigned_area();
        let attrs = BuildingAttrs {
            lod_reason: Some("LoD1.2 extrusion: no LoD2.2 reconstructor in this build".into()),
            roof_type: Some("flat".into()),
            roof_planes: Some(1),
            ground_height: Some(base),
            ground_source: Some(ground_source.into()),
            base_mode: Some("flat-percentile".into()),
            dtm_filled: None,
            h_min: roof.first().copied(),
            h_50p: percentile(&roof, 50.0),
            h_70p: Some(top),
            h_max: roof.last().copied(),
            volume: Some(area * (top - base)),
            roof_area: Some(area),
            rmse: None,
            point_count: Some(roof.len().min(i32::MAX as usize) as i32),
            point_density: (area > 0.0).then(|| roof.len() as f64 / area),
            open_area: Some(0.0),
            valid: true,
            val3dity_codes: Vec::new(),
        };
        Ok(BuildingModel::new(Lod::Lod12, solid, attrs))
    }
}

/// Linear-interpolated percentile of sorted values; `None` when empty.
fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let rank = (p / 100.0).clamp(0.0, 1.0) * last as f64;
    let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
    let (a, b) = (*sorted.get(lo)?, *sorted.get(hi)?);
    Some(a + (b - a) * (rank - lo as f64))
}

/// The prism of `footprint` between heights `z0 < z1`: for each polygon a ground face,
/// a roof face and one wall per ring edge, all facing outwards.
pub fn extrude(footprint: &MultiPolygon<f64>, z0: f64, z1: f64) -> Result<Solid, String> {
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
    use crate::geom::LidarPoint;
    use geo::{polygon, MultiPolygon};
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

    fn inputs(points: Vec<LidarPoint>) -> BuildingInputs {
        // Clockwise on purpose, with a hole: orientation must be fixed by extrude.
        let p = polygon!(
            exterior: [(x: 0.0, y: 0.0), (x: 0.0, y: 8.0), (x: 10.0, y: 8.0), (x: 10.0, y: 0.0), (x: 0.0, y: 0.0)],
            interiors: [[(x: 4.0, y: 3.0), (x: 6.0, y: 3.0), (x: 6.0, y: 5.0), (x: 4.0, y: 5.0), (x: 4.0, y: 3.0)]],
        );
        BuildingInputs {
            footprint_id: 7,
            footprint_ref: "B7".into(),
            footprint: MultiPolygon(vec![p]),
            attrs: serde_json::json!({}),
            points,
            dtm: Vec::new(),
        }
    }

    fn pt(z: f64, class: u8) -> LidarPoint {
        LidarPoint {
            x: 1.0,
            y: 1.0,
            z,
            class,
            return_number: 1,
            number_of_returns: 1,
        }
    }

    #[test]
    fn the_prism_is_closed_outward_and_at_the_percentile_heights() {
        let mut pts: Vec<LidarPoint> = (0..=10).map(|i| pt(10.0 + i as f64 * 0.1, 6)).collect();
        pts.extend((0..=20).map(|i| pt(1.0 + i as f64 * 0.01, 2)));
        let m = Lod12Extrusion
            .reconstruct(&inputs(pts), &serde_json::json!({}))
            .unwrap();
        assert_closed(&m.solid);
        let h = 10.7 - 1.01;
        assert!(
            (volume(&m.solid) - 76.0 * h).abs() < 1e-6,
            "{}",
            volume(&m.solid)
        );
        assert!((m.attrs.h_70p.unwrap() - 10.7).abs() < 1e-9);
        assert!((m.attrs.ground_height.unwrap() - 1.01).abs() < 1e-12);
        let kinds = |k| m.solid.faces.iter().filter(|f| f.kind == k).count();
        assert_eq!(
            (
                kinds(SurfaceKind::Ground),
                kinds(SurfaceKind::Roof),
                kinds(SurfaceKind::Wall)
            ),
            (1, 1, 8)
        );
        let roof = m
            .surfaces
            .iter()
            .find(|s| s.kind == SurfaceKind::Roof)
            .unwrap();
        assert!((roof.area - 76.0).abs() < 1e-9 && roof.slope_deg < 1e-9);
        m.check().unwrap();
    }

    #[test]
    fn no_points_is_a_permanent_failure_naming_the_footprint() {
        let e = Lod12Extrusion
            .reconstruct(&inputs(Vec::new()), &serde_json::json!({}))
            .unwrap_err();
        assert!(e.is_permanent());
        assert_eq!(e.to_string(), "footprint 7: no points");
    }

    #[test]
    fn without_ground_points_the_base_is_zero() {
        let m = Lod12Extrusion
            .reconstruct(&inputs(vec![pt(5.0, 6)]), &serde_json::json!({}))
            .unwrap();
        assert_eq!(m.attrs.ground_height, Some(0.0));
        assert_eq!(m.attrs.ground_source.as_deref(), Some("fallback"));
    }
}
