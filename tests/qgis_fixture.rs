//! A handful of plausible reconstructed buildings (a gable house, a hip house, a flat
//! block) written straight into `tetto.footprint`, `tetto.building` and `tetto.surface`,
//! as the worker would, for the tests that open the results in GDAL and QGIS.
//!
//! Shared with `gdal_*.rs` and `qgis_*.rs` through `#[path = "qgis_fixture.rs"] mod
//! fixture;`; run on its own it checks that the solids it writes are closed and that
//! slope and azimuth follow the contract (degrees from horizontal, clockwise from north
//! of the downhill direction).
#![allow(dead_code)]

/// A 3D point in metres.
pub type P3 = [f64; 3];

/// One semantic face: kind (as in `tetto.surface.kind`) and its closed-by-repetition
/// ring, counter-clockwise seen from outside the solid.
#[derive(Debug, Clone)]
pub struct Face {
    pub kind: &'static str,
    pub ring: Vec<P3>,
}

/// One fixture building.
#[derive(Debug, Clone)]
pub struct Building {
    pub reference: &'static str,
    pub roof_type: &'static str,
    pub ground: f64,
    pub faces: Vec<Face>,
}

/// Roof shapes of the fixture.
#[derive(Debug, Clone, Copy)]
pub enum Roof {
    Flat,
    /// Ridge along x, at height `ridge` above ground.
    Gable {
        ridge: f64,
    },
    /// Ridge along x, shortened by the hip depth (= half the depth of the house).
    Hip {
        ridge: f64,
    },
}

fn close(mut ring: Vec<P3>) -> Vec<P3> {
    if let Some(&first) = ring.first() {
        ring.push(first);
    }
    ring
}

/// A rectangular house with its lower-left corner at (x, y), `w` along x, `d` along y,
/// eaves `eave` metres above `ground`.
pub fn house(
    reference: &'static str,
    (x, y): (f64, f64),
    (w, d): (f64, f64),
    ground: f64,
    eave: f64,
    roof: Roof,
) -> Building {
    let g = ground;
    let e = ground + eave;
    let (x1, y1) = (x + w, y + d);
    let corners = [[x, y], [x1, y], [x1, y1], [x, y1]];
    let mut faces = Vec::new();
    // Ground: clockwise seen from above, so that it faces down.
    faces.push(Face {
        kind: "GroundSurface",
        ring: close(corners.iter().rev().map(|c| [c[0], c[1], g]).collect()),
    });
    let ym = y + d / 2.0;
    let roof_type;
    match roof {
        Roof::Flat => {
            roof_type = "flat";
            for i in 0..4 {
                let a = corners[i];
                let b = corners[(i + 1) % 4];
                faces.push(wall(a, b, g, e, e));
            }
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(corners.iter().map(|c| [c[0], c[1], e]).collect()),
            });
        }
        Roof::Gable { ridge } => {
            roof_type = "gable";
            let r = ground + ridge;
            // South and north walls up to the eaves; gable walls up to the ridge.
            faces.push(wall(corners[0], corners[1], g, e, e));
            faces.push(Face {
                kind: "WallSurface",
                ring: close(vec![
                    [x1, y, g],
                    [x1, y1, g],
                    [x1, y1, e],
                    [x1, ym, r],
                    [x1, y, e],
                ]),
            });
            faces.push(wall(corners[2], corners[3], g, e, e));
            faces.push(Face {
                kind: "WallSurface",
                ring: close(vec![
                    [x, y1, g],
                    [x, y, g],
                    [x, y, e],
                    [x, ym, r],
                    [x, y1, e],
                ]),
            });
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x, y, e], [x1, y, e], [x1, ym, r], [x, ym, r]]),
            });
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x1, y1, e], [x, y1, e], [x, ym, r], [x1, ym, r]]),
            });
        }
        Roof::Hip { ridge } => {
            roof_type = "hip";
            let r = ground + ridge;
            let h = d / 2.0;
            let (ra, rb) = ([x + h, ym, r], [x1 - h, ym, r]);
            for i in 0..4 {
                faces.push(wall(corners[i], corners[(i + 1) % 4], g, e, e));
            }
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x, y, e], [x1, y, e], rb, ra]),
            });
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x1, y, e], [x1, y1, e], rb]),
            });
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x1, y1, e], [x, y1, e], ra, rb]),
            });
            faces.push(Face {
                kind: "RoofSurface",
                ring: close(vec![[x, y1, e], [x, y, e], ra]),
            });
        }
    }
    Building {
        reference,
        roof_type,
        ground,
        faces,
    }
}

fn wall(a: [f64; 2], b: [f64; 2], g: f64, ea: f64, eb: f64) -> Face {
    Face {
        kind: "WallSurface",
        ring: close(vec![
            [a[0], a[1], g],
            [b[0], b[1], g],
            [b[0], b[1], eb],
            [a[0], a[1], ea],
        ]),
    }
}

/// Newell's normal of a closed ring (not normalised; its length is twice the area).
pub fn normal(ring: &[P3]) -> P3 {
    let mut n = [0.0; 3];
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    n
}

/// Area in m², slope in degrees from horizontal and azimuth in degrees clockwise from
/// north of the downhill direction (None when flat or vertical).
pub fn area_slope_azimuth(ring: &[P3]) -> (f64, f64, Option<f64>) {
    let n = normal(ring);
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let area = len / 2.0;
    let slope = (n[2].abs() / len).acos().to_degrees();
    let horizontal = (n[0] * n[0] + n[1] * n[1]).sqrt();
    let azimuth = if horizontal < 1e-9 * len || slope > 89.999 {
        None
    } else {
        // An outward roof normal points downhill in plan.
        Some(n[0].atan2(n[1]).to_degrees().rem_euclid(360.0))
    };
    (area, slope, azimuth)
}

fn ring_wkt(ring: &[P3]) -> String {
    let pts: Vec<String> = ring
        .iter()
        .map(|p| format!("{} {} {}", p[0], p[1], p[2]))
        .collect();
    format!("(({}))", pts.join(","))
}

/// The building's solid as `MULTIPOLYGON Z` WKT.
pub fn solid_wkt(b: &Building) -> String {
    let polys: Vec<String> = b.faces.iter().map(|f| ring_wkt(&f.ring)).collect();
    format!("MULTIPOLYGON Z ({})", polys.join(","))
}

/// The footprint (the ground face, counter-clockwise) as 2D `MULTIPOLYGON` WKT.
pub fn footprint_wkt(b: &Building) -> String {
    let ground = b.faces.iter().find(|f| f.kind == "GroundSurface");
    let pts: Vec<String> = ground
        .map(|f| {
            f.ring
                .iter()
                .rev()
                .map(|p| format!("{} {}", p[0], p[1]))
                .collect()
        })
        .unwrap_or_default();
    format!("MULTIPOLYGON ((({})))", pts.join(","))
}

/// A small street in EPSG:28992 (Rijksdriehoek) near Delft: a steep and a medium gable
/// house, a hip house, a flat block and a shed with a shallow roof: one roof slope
/// class each.
pub fn street() -> Vec<Building> {
    let (x, y) = (84_900.0, 447_500.0);
    // (ref, offset, size, ground, eave height, roof)
    let houses = [
        (
            "G1",
            (0.0, 0.0),
            (10.0, 8.0),
            1.0,
            3.0,
            Roof::Gable { ridge: 8.0 },
        ),
        (
            "G2",
            (13.0, 0.0),
            (9.0, 9.0),
            1.2,
            5.5,
            Roof::Gable { ridge: 8.5 },
        ),
        (
            "H1",
            (0.0, 14.0),
            (12.0, 9.0),
            0.8,
            3.0,
            Roof::Hip { ridge: 7.5 },
        ),
        ("F1", (16.0, 13.0), (14.0, 11.0), 1.1, 9.0, Roof::Flat),
        (
            "S1",
            (25.0, 1.0),
            (6.0, 6.0),
            1.3,
            2.5,
            Roof::Gable { ridge: 3.3 },
        ),
    ];
    houses
        .iter()
        .map(|&(r, (dx, dy), size, ground, eave, roof)| {
            house(r, (x + dx, y + dy), size, ground, eave, roof)
        })
        .collect()
}

/// SQL inserting `buildings` as footprints, LoD2.2 results and semantic surfaces in
/// `srid`.
pub fn insert_sql(buildings: &[Building], srid: i32) -> String {
    let mut sql = String::from("BEGIN;\n");
    for (i, b) in buildings.iter().enumerate() {
        let id = i + 1;
        let roof_z: Vec<f64> = b
            .faces
            .iter()
            .filter(|f| f.kind == "RoofSurface")
            .flat_map(|f| f.ring.iter().map(|p| p[2]))
            .collect();
        let h_max = roof_z.iter().cloned().fold(f64::MIN, f64::max);
        let h_min = roof_z.iter().cloned().fold(f64::MAX, f64::min);
        let roof_area: f64 = b
            .faces
            .iter()
            .filter(|f| f.kind == "RoofSurface")
            .map(|f| area_slope_azimuth(&f.ring).0)
            .sum();
        sql.push_str(&format!(
            "INSERT INTO tetto.footprint (id, ref, geom) VALUES ({id}, '{r}', ST_GeomFromText('{fp}', {srid}));\n",
            r = b.reference,
            fp = footprint_wkt(b),
        ));
        sql.push_str(&format!(
            "INSERT INTO tetto.building (footprint_id, ref, lod, geom, geom_lod22, roof_type, roof_planes, \
             ground_height, ground_source, base_mode, h_min, h_50p, h_70p, h_max, roof_area, valid, params_hash, tetto_version) \
             VALUES ({id}, '{r}', '2.2', ST_GeomFromText('{g}', {srid}), ST_GeomFromText('{g}', {srid}), '{rt}', {np}, \
             {gh}, 'dtm', 'terrain', {h_min}, {h50}, {h70}, {h_max}, {roof_area}, true, 'fixture', 'fixture');\n",
            r = b.reference,
            g = solid_wkt(b),
            rt = b.roof_type,
            np = b.faces.iter().filter(|f| f.kind == "RoofSurface").count(),
            gh = b.ground,
            h50 = (h_min + h_max) / 2.0,
            h70 = h_min + 0.7 * (h_max - h_min),
        ));
        for (face, f) in b.faces.iter().enumerate() {
            let (area, slope, azimuth) = area_slope_azimuth(&f.ring);
            let az = azimuth.map_or("NULL".to_string(), |a| format!("{a}"));
            sql.push_str(&format!(
                "INSERT INTO tetto.surface (footprint_id, lod, face, kind, geom, area, slope, azimuth) \
                 VALUES ({id}, '2.2', {face}, '{k}', ST_GeomFromText('POLYGON Z {ring}', {srid}), {area}, {slope}, {az});\n",
                k = f.kind,
                ring = ring_wkt(&f.ring),
            ));
        }
    }
    sql.push_str("COMMIT;\n");
    sql
}

/// Number of faces per kind over `buildings`: (roof, wall, ground).
pub fn face_counts(buildings: &[Building]) -> (usize, usize, usize) {
    let count = |k: &str| {
        buildings
            .iter()
            .flat_map(|b| &b.faces)
            .filter(|f| f.kind == k)
            .count()
    };
    (
        count("RoofSurface"),
        count("WallSurface"),
        count("GroundSurface"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn key(p: P3) -> [i64; 3] {
        [
            (p[0] * 1000.0).round() as i64,
            (p[1] * 1000.0).round() as i64,
            (p[2] * 1000.0).round() as i64,
        ]
    }

    #[test]
    fn every_fixture_solid_is_closed_and_consistently_oriented() {
        for b in street() {
            // Each directed edge appears once and its reverse once: closed and oriented.
            let mut edges: BTreeMap<([i64; 3], [i64; 3]), usize> = BTreeMap::new();
            for f in &b.faces {
                for w in f.ring.windows(2) {
                    *edges.entry((key(w[0]), key(w[1]))).or_default() += 1;
                }
            }
            for (&(a, c), &n) in &edges {
                assert_eq!(n, 1, "{}: edge {a:?}-{c:?} used {n} times", b.reference);
                assert_eq!(
                    edges.get(&(c, a)),
                    Some(&1),
                    "{}: edge {a:?}-{c:?} has no twin",
                    b.reference
                );
            }
        }
    }

    #[test]
    fn gable_roof_slopes_and_azimuths_follow_the_contract() {
        let b = house(
            "T",
            (0.0, 0.0),
            (10.0, 8.0),
            0.0,
            3.0,
            Roof::Gable { ridge: 7.0 },
        );
        let roofs: Vec<_> = b
            .faces
            .iter()
            .filter(|f| f.kind == "RoofSurface")
            .map(|f| area_slope_azimuth(&f.ring))
            .collect();
        // Rise 4 m over a run of 4 m: 45 degrees; south face drains south (180).
        let expected_slope = 45.0;
        assert_eq!(roofs.len(), 2);
        assert!((roofs[0].1 - expected_slope).abs() < 1e-9, "{roofs:?}");
        assert!((roofs[0].2.unwrap() - 180.0).abs() < 1e-9, "{roofs:?}");
        assert!((roofs[1].2.unwrap() - 0.0).abs() < 1e-9, "{roofs:?}");
        assert!((roofs[0].0 - 10.0 * 32f64.sqrt()).abs() < 1e-9, "{roofs:?}");
        let ground = b.faces.iter().find(|f| f.kind == "GroundSurface").unwrap();
        assert!(normal(&ground.ring)[2] < 0.0, "ground must face down");
        assert_eq!(area_slope_azimuth(&ground.ring).2, None);
    }
}
