//! The ground one building stands on, and how its base is placed on it.
//!
//! Ground, in order ([`building_ground`]): the DTM tiles under the footprint (merged
//! across seams, holes filled and counted; tiles without any data there, filled wholly
//! from the ground points' TIN, count as "ground points"); else the ground-class points
//! around the footprint (their 10th percentile, flat); else the lowest point of the
//! building's own points ("lowest point", City3D's rule for clouds of the buildings
//! alone, whose lowest returns are on the walls near the ground).
//!
//! Base modes ([`BaseMode`], applied by [`flatten`]): `terrain` puts every base vertex
//! on the ground; `flat-min` and `flat-percentile` put the whole base at one height, the
//! lowest or the 10th percentile (the 3D BAG way) of the ground under the footprint's
//! vertices.

use geo::{BoundingRect, MultiPolygon};

use super::{DtmMosaic, GroundFromPoints, GroundPointsConfig};
use crate::geom::{class, FlatGround, Ground, LidarPoint, Raster};

/// How the base of a building is placed on the terrain.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum BaseMode {
    /// Every base vertex on the terrain.
    #[default]
    Terrain,
    /// One height: the lowest terrain height under the footprint's vertices.
    FlatMin,
    /// One height: the 10th percentile of the terrain under the footprint's vertices.
    FlatPercentile,
}

impl BaseMode {
    /// Every mode, in the order help texts list them.
    pub const ALL: [BaseMode; 3] = [
        BaseMode::Terrain,
        BaseMode::FlatMin,
        BaseMode::FlatPercentile,
    ];

    /// The name used in job parameters and in `building.base_mode`.
    pub fn as_str(self) -> &'static str {
        match self {
            BaseMode::Terrain => "terrain",
            BaseMode::FlatMin => "flat-min",
            BaseMode::FlatPercentile => "flat-percentile",
        }
    }
}

/// Where a building's ground came from (`building.ground_source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GroundSource {
    /// DTM tiles under the footprint (holes filled).
    Dtm,
    /// Ground-class points: DTM tiles without any data there, or no DTM at all.
    GroundPoints,
    /// No ground: the lowest point of the building (a cloud of the buildings alone).
    LowestPoint,
}

impl GroundSource {
    pub fn as_str(self) -> &'static str {
        match self {
            GroundSource::Dtm => "dtm",
            GroundSource::GroundPoints => "ground points",
            GroundSource::LowestPoint => "lowest point",
        }
    }
}

/// The ground of one building and where it came from.
pub struct BuildingGround {
    pub ground: Box<dyn Ground + Send>,
    pub source: GroundSource,
    /// DTM cells under the footprint's bounding box that were holes and got filled;
    /// `None` without a DTM.
    pub filled: Option<usize>,
    /// Why DTM tiles near the footprint were not used (no data at all under it), for
    /// the caller to log.
    pub dtm_unusable: Option<String>,
}

/// How far around the footprint's bounding box the DTM is merged and filled, m: the
/// wall bases and the ground points near the walls lie well within it, and hole
/// filling has a rim of data around any building that stands on surveyed ground.
pub const DTM_WINDOW_MARGIN_M: f64 = 10.0;

/// The ground under `footprint` from the decoded DTM `tiles` near it (may be empty)
/// and the building's `points` (ground-class ones fill DTM holes or stand in for it).
///
/// # Errors
/// Only when there is no ground at all and the points have no finite height.
pub fn building_ground(
    footprint: &MultiPolygon<f64>,
    points: &[LidarPoint],
    tiles: Vec<Raster>,
) -> Result<BuildingGround, String> {
    let mut dtm_unusable = None;
    if !tiles.is_empty() {
        // Ground points fill DTM holes where they can; neighbours do the rest.
        let ground_points: Vec<LidarPoint> = points
            .iter()
            .filter(|p| p.class == class::GROUND)
            .copied()
            .collect();
        let mosaic_of = |tiles: Vec<Raster>| {
            if ground_points.is_empty() {
                DtmMosaic::new(tiles)
            } else {
                DtmMosaic::with_ground_points(tiles, &ground_points)
            }
        };
        // The mosaic of the tiles' cells near the footprint, not of whole tiles: merging
        // and filling four 256 x 256 tiles for a 10 m house cost more than its
        // reconstruction. Only when that window has no data to fill from do the
        // whole tiles count.
        let bbox = footprint_box(footprint);
        let windows: Vec<Raster> = bbox
            .map(|(min, max)| {
                tiles
                    .iter()
                    .filter_map(|t| t.window(min, max, DTM_WINDOW_MARGIN_M))
                    .collect()
            })
            .unwrap_or_default();
        let mosaic = if windows.is_empty() {
            mosaic_of(tiles)
        } else {
            mosaic_of(windows).or_else(|_| mosaic_of(tiles))
        };
        match mosaic {
            Ok(m) => {
                // Only the holes under this footprint count, not its neighbours'.
                let filled = bbox.map_or(0, |(min, max)| m.filled_within(min, max));
                // Tiles with no data at all under here: the surface is the ground
                // points' TIN, and the building says so.
                let report = m.fill_report();
                let source = if report.filled() == report.cells {
                    GroundSource::GroundPoints
                } else {
                    GroundSource::Dtm
                };
                return Ok(BuildingGround {
                    ground: Box::new(m),
                    source,
                    filled: Some(filled),
                    dtm_unusable: None,
                });
            }
            // A DTM with no data at all under the footprint: use the points instead.
            Err(e) => dtm_unusable = Some(e.to_string()),
        }
    }
    let cfg = GroundPointsConfig::default();
    for poly in &footprint.0 {
        if let Ok(GroundFromPoints::Flat { height, .. }) =
            GroundFromPoints::percentile(points, poly, &cfg)
        {
            return Ok(BuildingGround {
                ground: Box::new(FlatGround(height)),
                source: GroundSource::GroundPoints,
                filled: None,
                dtm_unusable,
            });
        }
    }
    // No ground at all: the base goes under the lowest point, and the building says so.
    let lowest = points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    if !lowest.is_finite() {
        return Err("points have no finite height".into());
    }
    Ok(BuildingGround {
        ground: Box::new(FlatGround(lowest)),
        source: GroundSource::LowestPoint,
        filled: None,
        dtm_unusable,
    })
}

/// The footprint's bounding box, `None` when it has no vertex.
fn footprint_box(footprint: &MultiPolygon<f64>) -> Option<([f64; 2], [f64; 2])> {
    footprint
        .bounding_rect()
        .map(|r| ([r.min().x, r.min().y], [r.max().x, r.max().y]))
}

/// The ground as the base `mode` sees it: unchanged for `terrain`; for the flat modes
/// one height from the ground under the footprint's exterior vertices (unchanged when
/// none of them has a finite height).
pub fn flatten(g: BuildingGround, mode: BaseMode, footprint: &MultiPolygon<f64>) -> BuildingGround {
    let mut z: Vec<f64> = footprint
        .0
        .iter()
        .flat_map(|p| p.exterior().0.iter())
        .map(|c| g.ground.height(c.x, c.y))
        .filter(|z| z.is_finite())
        .collect();
    z.sort_by(f64::total_cmp);
    let height = match mode {
        BaseMode::Terrain => None,
        BaseMode::FlatMin => z.first().copied(),
        BaseMode::FlatPercentile => z
            .len()
            .checked_sub(1)
            .map(|last| z[(last as f64 * 0.1).round() as usize]),
    };
    match height {
        Some(h) => BuildingGround {
            ground: Box::new(FlatGround(h)),
            ..g
        },
        None => g,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    /// Ground rising 1 m per metre eastwards.
    struct Slope;
    impl Ground for Slope {
        fn height(&self, x: f64, _y: f64) -> f64 {
            x
        }
        fn crossings(&self, _a: [f64; 2], _b: [f64; 2]) -> Vec<f64> {
            Vec::new()
        }
    }

    fn square() -> MultiPolygon<f64> {
        // Eleven exterior vertices (closing one included) at x = 0..=10 along y = 0,
        // then back: heights 0..10 under the vertices.
        let mut ring: Vec<(f64, f64)> = (0..=10).map(|x| (x as f64, 0.0)).collect();
        ring.extend([(10.0, 5.0), (0.0, 5.0), (0.0, 0.0)]);
        MultiPolygon(vec![geo::Polygon::new(ring.into(), vec![])])
    }

    fn sloped() -> BuildingGround {
        BuildingGround {
            ground: Box::new(Slope),
            source: GroundSource::Dtm,
            filled: Some(3),
            dtm_unusable: None,
        }
    }

    #[test]
    fn flat_modes_take_the_lowest_or_the_tenth_percentile_and_keep_the_source() {
        let fp = square();
        let min = flatten(sloped(), BaseMode::FlatMin, &fp);
        assert_eq!(min.ground.height(7.0, 1.0), 0.0);
        assert_eq!((min.source, min.filled), (GroundSource::Dtm, Some(3)));
        // Heights under the 14 vertices: 0,0,0,1,..,10,10 -> rank round(13 * 0.1) = 1.
        let p10 = flatten(sloped(), BaseMode::FlatPercentile, &fp);
        assert_eq!(p10.ground.height(7.0, 1.0), 0.0);
        let terrain = flatten(sloped(), BaseMode::Terrain, &fp);
        assert_eq!(terrain.ground.height(7.0, 1.0), 7.0);
    }

    #[test]
    fn without_a_dtm_or_ground_points_the_base_is_the_lowest_point() {
        let fp = MultiPolygon(vec![
            polygon![(x: 0.0, y: 0.0), (x: 4.0, y: 0.0), (x: 4.0, y: 4.0), (x: 0.0, y: 0.0)],
        ]);
        let pt = |z: f64| LidarPoint {
            x: 1.0,
            y: 1.0,
            z,
            class: class::BUILDING,
            return_number: 1,
            number_of_returns: 1,
        };
        let g = building_ground(&fp, &[pt(9.0), pt(7.5)], Vec::new()).unwrap();
        assert_eq!((g.source, g.filled), (GroundSource::LowestPoint, None));
        assert_eq!(g.ground.height(0.0, 0.0), 7.5);
        assert!(building_ground(&fp, &[pt(f64::NAN)], Vec::new()).is_err());
    }

    /// A 1 m tile, 100 x 100 cells, rising 0.1 m per cell eastwards, with the cells
    /// within `hole` m of (50, 50) missing.
    fn tile_with_hole(hole: f64) -> Raster {
        let mut values = Vec::new();
        for r in 0..100 {
            for c in 0..100 {
                let (x, y) = (c as f64 + 0.5, 99.5 - r as f64);
                let inside = (x - 50.0).abs() < hole && (y - 50.0).abs() < hole;
                values.push(if inside { -9999.0 } else { 0.1 * x });
            }
        }
        Raster {
            origin_x: 0.0,
            origin_y: 100.0,
            cell_x: 1.0,
            cell_y: 1.0,
            width: 100,
            height: 100,
            nodata: Some(-9999.0),
            values,
        }
    }

    /// The DTM is merged and filled near the footprint only; a hole wider than that
    /// window is filled from the whole tile, not handed to the ground points.
    #[test]
    fn the_dtm_near_the_footprint_is_used_and_a_wider_hole_is_filled_from_the_tile() {
        let fp = MultiPolygon(vec![polygon![
            (x: 46.0, y: 46.0), (x: 54.0, y: 46.0), (x: 54.0, y: 54.0), (x: 46.0, y: 54.0),
            (x: 46.0, y: 46.0)
        ]]);
        for hole in [6.0, 4.0 + DTM_WINDOW_MARGIN_M + 2.0] {
            let g = building_ground(&fp, &[], vec![tile_with_hole(hole)]).unwrap();
            assert_eq!(g.source, GroundSource::Dtm, "hole {hole}");
            assert!(g.filled.is_some_and(|n| n > 0), "hole {hole}");
            // The fill across the hole follows the slope.
            let z = g.ground.height(50.0, 50.0);
            assert!((z - 5.0).abs() < 0.05, "hole {hole}: {z}");
        }
    }

    #[test]
    fn base_modes_are_named_as_in_job_parameters() {
        for m in BaseMode::ALL {
            let json = serde_json::to_value(m).unwrap();
            assert_eq!(json, serde_json::json!(m.as_str()));
            assert_eq!(serde_json::from_value::<BaseMode>(json).unwrap(), m);
        }
    }
}
