//! The exact geometry of synthetic buildings and trees: oriented rectangles, the five
//! wing roof shapes, chimneys, dormers and roof boxes, and the height fields they define.
//!
//! Everything is in world coordinates (CRS units, metres). A building's roof is the
//! maximum over the wings covering a point, so cross gables meet in proper valleys
//! and stepped flat blocks get their steps without special cases. Which wing owns a
//! point is therefore exact: the highest of the wings whose closed rectangle holds
//! it. The real stock draws its lower annexes (extensions, garages, lean-to sheds)
//! beside the wing they lean on, sharing only an edge, so each annex owns its own
//! rectangle and a wall stands at every height step; only pitched cross wings reach
//! into the main wing's rectangle, where the roofs meet in valleys. The sampler in
//! `sample` evaluates exactly these functions, which is what makes the truth exact.

use geo::MultiPolygon;

/// A rectangle of any orientation: `axis` is the unit vector along its length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedRect {
    pub center: [f64; 2],
    /// Unit vector along the length of the rectangle (the ridge direction of gable
    /// and hip roofs).
    pub axis: [f64; 2],
    /// Extent along `axis`, metres.
    pub length_m: f64,
    /// Extent across `axis`, metres.
    pub width_m: f64,
}

impl OrientedRect {
    /// `(s, t)`: coordinates of `(x, y)` along and across the axis, from the centre.
    /// Positive `t` lies to the left of the axis.
    pub fn local(&self, x: f64, y: f64) -> (f64, f64) {
        let dx = x - self.center[0];
        let dy = y - self.center[1];
        let [ax, ay] = self.axis;
        (dx * ax + dy * ay, -dx * ay + dy * ax)
    }

    /// Whether `(x, y)` lies in the closed rectangle.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (s, t) = self.local(x, y);
        s.abs() <= 0.5 * self.length_m && t.abs() <= 0.5 * self.width_m
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let [cx, cy] = self.center;
        let [ax, ay] = self.axis;
        let (a, b) = (0.5 * self.length_m, 0.5 * self.width_m);
        let at = |s: f64, t: f64| [cx + s * ax - t * ay, cy + s * ay + t * ax];
        [at(-a, -b), at(a, -b), at(a, b), at(-a, b)]
    }

    /// `[xmin, ymin, xmax, ymax]`.
    pub fn bbox(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for [x, y] in self.corners() {
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
        b
    }
}

/// The roof of one rectangular wing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WingRoof {
    /// Horizontal at `eave_z`.
    Flat,
    /// One plane: `eave_z` along the right-hand long edge (`t = -width/2`), `ridge_z`
    /// along the left-hand one.
    Shed,
    /// Two planes meeting in a ridge along the axis at `ridge_z`; eaves on both long
    /// edges at `eave_z`; vertical gable ends.
    Gable,
    /// Four planes of one slope, `(ridge_z - eave_z) / (width/2)`: a ridge along the
    /// axis at `ridge_z` (length - width long), eaves on all four edges. Needs
    /// `length >= width`.
    Hip,
    /// Four planes meeting in one apex at the centre at `ridge_z`, eaves at `eave_z`.
    Pyramid,
}

impl WingRoof {
    /// Lower-case name as written to the truth file.
    pub fn as_str(self) -> &'static str {
        match self {
            WingRoof::Flat => "flat",
            WingRoof::Shed => "shed",
            WingRoof::Gable => "gable",
            WingRoof::Hip => "hip",
            WingRoof::Pyramid => "pyramid",
        }
    }
}

/// A rectangular part of a building with its own roof. Heights are absolute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wing {
    pub rect: OrientedRect,
    pub roof: WingRoof,
    /// Lowest roof height (the eaves), absolute, metres.
    pub eave_z: f64,
    /// Highest roof height (ridge or apex), absolute; equal to `eave_z` for flat roofs.
    pub ridge_z: f64,
}

impl Wing {
    /// The roof height of this wing at `(x, y)`, `None` outside the wing.
    pub fn height(&self, x: f64, y: f64) -> Option<f64> {
        let (s, t) = self.rect.local(x, y);
        let (a, b) = (0.5 * self.rect.length_m, 0.5 * self.rect.width_m);
        if s.abs() > a || t.abs() > b {
            return None;
        }
        let rise = self.ridge_z - self.eave_z;
        let z = match self.roof {
            WingRoof::Flat => self.eave_z,
            WingRoof::Shed => self.eave_z + rise * ((t + b) / (2.0 * b)).clamp(0.0, 1.0),
            WingRoof::Gable => self.ridge_z - rise * (t.abs() / b).min(1.0),
            WingRoof::Hip => {
                let slope = rise / b;
                self.eave_z + slope * (b - t.abs()).min(a - s.abs()).max(0.0)
            }
            WingRoof::Pyramid => self.ridge_z - rise * (s.abs() / a).max(t.abs() / b).min(1.0),
        };
        Some(z)
    }
}

/// What a small roof bump is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DetailKind {
    Chimney,
    /// A box dormer on a roof slope; its flat top meets the slope on the upslope side.
    Dormer,
    /// A plant room, lift shaft or skylight box on a flat roof, 1 to 2 m a side.
    RoofBox,
}

impl DetailKind {
    /// Lower-case name as written to the truth file.
    pub fn as_str(self) -> &'static str {
        match self {
            DetailKind::Chimney => "chimney",
            DetailKind::Dormer => "dormer",
            DetailKind::RoofBox => "roof_box",
        }
    }
}

/// A flat-topped box on a roof: in the points, not in [`SynthBuilding::roof_height`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detail {
    pub kind: DetailKind,
    pub rect: OrientedRect,
    /// Absolute height of the top, metres.
    pub top_z: f64,
}

/// A disc on a roof where the scanner got no return (dark material, water, glass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    pub center: [f64; 2],
    pub radius_m: f64,
}

impl Gap {
    /// Whether `(x, y)` lies in the disc.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        dx * dx + dy * dy <= self.radius_m * self.radius_m
    }
}

/// What a building is, as the generator built it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BuildingKind {
    /// One wing with one roof.
    Detached,
    /// A gabled (or hipped) main wing with a cross-gabled wing at one end.
    LShape,
    /// A main wing with a cross-gabled wing in the middle.
    TShape,
    /// A main wing with cross-gabled wings at both ends, on the same side.
    UShape,
    /// A flat-roofed block with a tower and/or a lower annex: several flat levels.
    Block,
    /// One unit of a terrace of 3 to 5 sharing party walls.
    Terrace,
    /// Four flat wings around a courtyard: a footprint with a hole.
    Courtyard,
    /// Flat wings around a yard (closed, or open on one side: a passage) that the
    /// footprint does not cut out: the footprint is the whole rectangle, the yard is
    /// ground ([`SynthBuilding::open`]).
    OpenYard,
    /// A main wing with lower wings against its walls that do not reach into its
    /// roof: rear extensions, garages, lean-to sheds ([`super::Stock::Real`]).
    Annexed,
    /// A main wing crossed by wings on both sides ([`super::Stock::Real`]).
    XShape,
}

impl BuildingKind {
    /// Lower-case name as written to the footprint and truth files.
    pub fn as_str(self) -> &'static str {
        match self {
            BuildingKind::Detached => "detached",
            BuildingKind::LShape => "l_shape",
            BuildingKind::TShape => "t_shape",
            BuildingKind::UShape => "u_shape",
            BuildingKind::Block => "block",
            BuildingKind::Terrace => "terrace",
            BuildingKind::Courtyard => "courtyard",
            BuildingKind::OpenYard => "open_yard",
            BuildingKind::Annexed => "annexed",
            BuildingKind::XShape => "x_shape",
        }
    }
}

/// A building's roof as the 3D BAG classifies it (its `b3_dak_type`), which is where
/// the real stock takes its shares from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoofClass {
    /// At least one wing has a pitched roof.
    Slanted,
    /// Flat, at one height.
    Horizontal,
    /// Flat, at two or more heights.
    MultipleHorizontal,
}

impl RoofClass {
    /// `slanted`, `horizontal` or `multiple horizontal`, as the 3D BAG writes them.
    pub fn as_str(self) -> &'static str {
        match self {
            RoofClass::Slanted => "slanted",
            RoofClass::Horizontal => "horizontal",
            RoofClass::MultipleHorizontal => "multiple horizontal",
        }
    }
}

/// The roof type of a whole building: the reconstruction's own names, so truth and
/// result compare directly. Multi-level flat blocks are `Flat`; several pitched wings
/// (cross gables) are `Complex`.
pub use crate::recon::RoofType;

/// One synthetic building with its exact truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthBuilding {
    /// The footprint's identifier, `synth-NNNNNN`.
    pub reference: String,
    /// The union of the wings, in world coordinates; exterior rings counter-clockwise.
    pub footprint: MultiPolygon<f64>,
    pub kind: BuildingKind,
    pub roof_type: RoofType,
    pub wings: Vec<Wing>,
    /// Chimneys and dormers: sampled by the points, left out of [`Self::roof_height`].
    pub details: Vec<Detail>,
    /// A hole in the sampling on this roof, if any.
    pub gap: Option<Gap>,
    /// The part of the footprint without a roof (a yard or passage the footprint
    /// includes): ground returns, and the truth there is the terrain.
    pub open: Option<OrientedRect>,
    /// The height the wing heights were set from: the highest terrain under the
    /// wing corners (so no roof is below the ground on a slope).
    pub ground_z: f64,
}

impl SynthBuilding {
    /// The exact roof height at `(x, y)`: the maximum over the wings covering the
    /// point, chimneys, dormers and roof boxes excluded. `None` outside the footprint.
    pub fn roof_height(&self, x: f64, y: f64) -> Option<f64> {
        self.wings
            .iter()
            .filter_map(|w| w.height(x, y))
            .reduce(f64::max)
    }

    /// The height the scanner sees at `(x, y)`: [`Self::roof_height`] raised to the
    /// top of any chimney or dormer there. `None` outside the footprint.
    pub fn surface_height(&self, x: f64, y: f64) -> Option<f64> {
        let roof = self.roof_height(x, y)?;
        Some(
            self.details
                .iter()
                .filter(|d| d.rect.contains(x, y))
                .map(|d| d.top_z)
                .fold(roof, f64::max),
        )
    }

    /// The LoD2.2 roof at `(x, y)`: [`Self::roof_height`] raised to the top of any
    /// dormer there. Dormers are roof parts in LoD2.2 (the 3D BAG models those of a
    /// few m2); chimneys and roof boxes are not. `None` outside the footprint.
    pub fn lod22_height(&self, x: f64, y: f64) -> Option<f64> {
        let roof = self.roof_height(x, y)?;
        Some(
            self.details
                .iter()
                .filter(|d| d.kind == DetailKind::Dormer && d.rect.contains(x, y))
                .map(|d| d.top_z)
                .fold(roof, f64::max),
        )
    }

    /// Whether `(x, y)` lies under a roof (the union of the closed wings; the
    /// footprint less the open part).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.wings.iter().any(|w| w.rect.contains(x, y))
    }

    /// Whether `(x, y)` lies in the open part of the footprint.
    pub fn is_open(&self, x: f64, y: f64) -> bool {
        self.open.is_some_and(|r| r.contains(x, y)) && !self.contains(x, y)
    }

    /// The area under a roof: the footprint less the open part.
    pub fn built_footprint(&self) -> MultiPolygon<f64> {
        use geo::BooleanOps;
        match &self.open {
            None => self.footprint.clone(),
            Some(r) => {
                let ring: Vec<geo::Coord<f64>> = r
                    .corners()
                    .iter()
                    .map(|&[x, y]| geo::Coord { x, y })
                    .collect();
                let open = geo::Polygon::new(geo::LineString::new(ring), vec![]);
                self.footprint.difference(&MultiPolygon(vec![open]))
            }
        }
    }

    /// `[xmin, ymin, xmax, ymax]` of the footprint.
    pub fn bbox(&self) -> [f64; 4] {
        crate::geom::union_bbox(self.wings.iter().map(|w| w.rect.bbox()))
    }

    /// Lowest eave over the wings.
    pub fn eave_min(&self) -> f64 {
        self.wings
            .iter()
            .map(|w| w.eave_z)
            .fold(f64::INFINITY, f64::min)
    }

    /// Highest roof point over the wings (details excluded).
    pub fn roof_max(&self) -> f64 {
        self.wings
            .iter()
            .map(|w| w.ridge_z)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The wings' roof names, sorted and joined by `+`: `gable` for one wing,
    /// `flat+gable+shed` for a gable with a flat and a shed annex.
    pub fn wing_combination(&self) -> String {
        let mut names: Vec<&str> = self.wings.iter().map(|w| w.roof.as_str()).collect();
        names.sort_unstable();
        names.join("+")
    }

    /// Whether the building has wings that differ in roof type or in eave height:
    /// the buildings issue 20 found the reconstruction failing on.
    pub fn has_mixed_wings(&self) -> bool {
        self.wings.iter().any(|w| {
            self.wings
                .first()
                .is_some_and(|f| w.roof != f.roof || w.eave_z != f.eave_z)
        })
    }

    /// The roof as the 3D BAG classifies it: slanted when any wing is pitched, else
    /// horizontal or, with flat wings at different heights, multiple horizontal.
    pub fn roof_class(&self) -> RoofClass {
        if self.wings.iter().any(|w| w.roof != WingRoof::Flat) {
            return RoofClass::Slanted;
        }
        let first = self.wings.first().map_or(0.0, |w| w.eave_z);
        if self.wings.iter().all(|w| w.eave_z == first) {
            RoofClass::Horizontal
        } else {
            RoofClass::MultipleHorizontal
        }
    }
}

/// A tree crown: the upper half of an ellipsoid, `radius_m` across, whose top is at
/// `top_z` and whose rim (at `radius_m` from the centre) is `crown_depth_m` lower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tree {
    pub center: [f64; 2],
    pub radius_m: f64,
    pub top_z: f64,
    pub crown_depth_m: f64,
}

impl Tree {
    /// Height of the crown's upper surface at `(x, y)`, `None` outside the crown.
    pub fn canopy_top(&self, x: f64, y: f64) -> Option<f64> {
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        let q = (dx * dx + dy * dy) / (self.radius_m * self.radius_m);
        (q < 1.0).then(|| self.top_z - self.crown_depth_m * (1.0 - (1.0 - q).sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(length: f64, width: f64, angle_deg: f64) -> OrientedRect {
        let a = angle_deg.to_radians();
        OrientedRect {
            center: [100.0, 200.0],
            axis: [a.cos(), a.sin()],
            length_m: length,
            width_m: width,
        }
    }

    fn wing(roof: WingRoof, angle_deg: f64) -> Wing {
        Wing {
            rect: rect(12.0, 8.0, angle_deg),
            roof,
            eave_z: 5.0,
            ridge_z: 9.0,
        }
    }

    #[test]
    fn gable_has_ridge_on_axis_and_eaves_on_long_edges() {
        let w = wing(WingRoof::Gable, 30.0);
        let at = |s: f64, t: f64| {
            let [ax, ay] = w.rect.axis;
            (100.0 + s * ax - t * ay, 200.0 + s * ay + t * ax)
        };
        let (x, y) = at(5.0, 0.0);
        assert!((w.height(x, y).unwrap() - 9.0).abs() < 1e-9);
        let (x, y) = at(-5.0, 3.999_999);
        assert!((w.height(x, y).unwrap() - 5.0).abs() < 1e-5);
        let (x, y) = at(0.0, -2.0);
        assert!((w.height(x, y).unwrap() - 7.0).abs() < 1e-9);
        let (x, y) = at(6.1, 0.0);
        assert_eq!(w.height(x, y), None);
    }

    #[test]
    fn hip_has_ridge_of_length_minus_width_and_equal_slopes() {
        let w = wing(WingRoof::Hip, 0.0);
        // ridge from s = -2 to 2 at 9 m; slope 4 m over 4 m on all sides
        assert!((w.height(102.0, 200.0).unwrap() - 9.0).abs() < 1e-9);
        assert!((w.height(104.0, 200.0).unwrap() - 7.0).abs() < 1e-9);
        assert!((w.height(100.0, 202.0).unwrap() - 7.0).abs() < 1e-9);
        assert!((w.height(106.0, 200.0).unwrap() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn pyramid_shed_and_flat_heights() {
        let p = wing(WingRoof::Pyramid, 0.0);
        assert!((p.height(100.0, 200.0).unwrap() - 9.0).abs() < 1e-9);
        assert!((p.height(103.0, 201.0).unwrap() - 7.0).abs() < 1e-9);
        let s = wing(WingRoof::Shed, 0.0);
        assert!((s.height(100.0, 196.0).unwrap() - 5.0).abs() < 1e-9);
        assert!((s.height(100.0, 204.0).unwrap() - 9.0).abs() < 1e-9);
        let f = wing(WingRoof::Flat, 0.0);
        assert!((f.height(105.0, 203.0).unwrap() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn building_roof_is_max_over_wings_and_details_only_raise_the_surface() {
        let main = wing(WingRoof::Gable, 0.0);
        let mut cross = wing(WingRoof::Gable, 90.0);
        cross.rect.center = [104.0, 204.0];
        cross.ridge_z = 8.0;
        let chimney = Detail {
            kind: DetailKind::Chimney,
            rect: OrientedRect {
                center: [98.0, 200.5],
                axis: [1.0, 0.0],
                length_m: 0.6,
                width_m: 0.6,
            },
            top_z: 10.0,
        };
        let b = SynthBuilding {
            reference: "synth-000000".into(),
            footprint: MultiPolygon(vec![]),
            kind: BuildingKind::LShape,
            roof_type: RoofType::Complex,
            wings: vec![main, cross],
            details: vec![chimney],
            gap: None,
            open: None,
            ground_z: 0.0,
        };
        // on the cross wing's ridge, inside the main wing near its eave
        let z = b.roof_height(104.0, 203.5).unwrap();
        assert!((z - 8.0).abs() < 1e-9, "{z}");
        assert!((b.roof_height(98.0, 200.5).unwrap() - 8.5).abs() < 1e-9);
        assert_eq!(b.surface_height(98.0, 200.5), Some(10.0));
        assert_eq!(b.roof_height(90.0, 200.0), None);
    }

    #[test]
    fn tree_canopy_is_highest_at_the_centre() {
        let t = Tree {
            center: [0.0, 0.0],
            radius_m: 2.0,
            top_z: 12.0,
            crown_depth_m: 3.0,
        };
        assert_eq!(t.canopy_top(0.0, 0.0), Some(12.0));
        assert!(t.canopy_top(1.9, 0.0).unwrap() < 10.0);
        assert_eq!(t.canopy_top(2.0, 0.1), None);
    }
}
