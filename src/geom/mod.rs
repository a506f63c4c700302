//! Shared geometry: LiDAR points, planar faces with semantics, solids, the ground
//! interface the reconstruction builds bases on, and (E)WKB encoding.
//!
//! Everything here is plain data. `recon`, `terrain`, `io` and `db` all speak these
//! types, so none of them needs to know the others.

pub mod footprint_index;
pub mod model;
pub mod predicates;
pub mod prism;
pub mod raster;
pub mod triangulate;
pub mod union_find;
pub mod validate;
pub mod wkb;

pub use raster::Raster;

use nalgebra::Point3;

/// One LiDAR return as tetto stores it per footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarPoint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// ASPRS class (2 ground, 6 building, 1 unclassified, ...).
    pub class: u8,
    pub return_number: u8,
    pub number_of_returns: u8,
}

/// ASPRS LAS classification codes tetto cares about.
pub mod class {
    pub const NEVER_CLASSIFIED: u8 = 0;
    pub const UNCLASSIFIED: u8 = 1;
    pub const GROUND: u8 = 2;
    pub const LOW_VEGETATION: u8 = 3;
    pub const MEDIUM_VEGETATION: u8 = 4;
    pub const HIGH_VEGETATION: u8 = 5;
    pub const BUILDING: u8 = 6;
    pub const LOW_NOISE: u8 = 7;
    pub const WATER: u8 = 9;
    pub const HIGH_NOISE: u8 = 18;
}

/// The semantic kind of a face, named as CityGML/CityJSON name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SurfaceKind {
    Roof,
    Wall,
    Ground,
}

impl SurfaceKind {
    /// The CityGML/CityJSON name: `RoofSurface`, `WallSurface`, `GroundSurface`.
    pub fn as_str(self) -> &'static str {
        match self {
            SurfaceKind::Roof => "RoofSurface",
            SurfaceKind::Wall => "WallSurface",
            SurfaceKind::Ground => "GroundSurface",
        }
    }
}

/// A planar polygon in 3D with its semantic kind.
///
/// Rings are open (the first vertex is not repeated at the end). The exterior ring is
/// counter-clockwise seen from outside the solid, so its normal points outwards;
/// interior rings (holes) run the other way.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub kind: SurfaceKind,
    pub exterior: Vec<Point3<f64>>,
    pub interiors: Vec<Vec<Point3<f64>>>,
}

/// A closed solid: one outer shell of faces.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Solid {
    pub faces: Vec<Face>,
}

/// The terrain a building stands on, as the reconstruction sees it.
///
/// `terrain` implements it for DTM grids and for ground points; [`FlatGround`] is the
/// trivial one. Implementations must be deterministic.
pub trait Ground: Sync {
    /// Terrain height at `(x, y)`.
    fn height(&self, x: f64, y: f64) -> f64;

    /// Where the segment `a -> b` needs a base vertex to follow the terrain, as
    /// parameters `t` in `(0, 1)`, ascending: for a DTM grid, the crossings of its
    /// lines that the height profile needs (and chord splits), so that every base
    /// vertex sits on the bilinear surface and the edges between them stay within the
    /// chord tolerance of it.
    fn crossings(&self, a: [f64; 2], b: [f64; 2]) -> Vec<f64>;
}

/// Level ground at one height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGround(pub f64);

impl Ground for FlatGround {
    fn height(&self, _x: f64, _y: f64) -> f64 {
        self.0
    }
    fn crossings(&self, _a: [f64; 2], _b: [f64; 2]) -> Vec<f64> {
        Vec::new()
    }
}

/// The box `[xmin, ymin, xmax, ymax]` around `boxes` (inverted infinities when none).
pub fn union_bbox(boxes: impl IntoIterator<Item = [f64; 4]>) -> [f64; 4] {
    boxes.into_iter().fold(
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        |a, b| {
            [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ]
        },
    )
}
