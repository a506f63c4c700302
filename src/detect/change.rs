//! What a detection changes in a footprint register: which detected buildings are
//! new, which registered footprints have no building returns (demolished, or never
//! built) and which have an outline the points no longer support (rebuilt), and, per
//! mode, which footprints to write and delete.
//!
//! Pure: the detection, the register footprints over the scanned area and the
//! building returns in; a [`ChangePlan`] out. `import::detect` reads and writes.
//!
//! # Rules
//! - The register lacks what the detections show outside every imported footprint:
//!   each part of a detection outside them that is at least [`MIN_NEW_WIDTH_M`] wide
//!   and of the minimum building area is a **new** building. That is a whole
//!   detection over an empty lot, but also a house missing from a terrace the points
//!   show as one region, or an extension; the rim a traced outline leaves around its
//!   footprint is not. A new building's walls against registered ones are theirs.
//! - A register footprint lying wholly in the scanned area with no building return
//!   inside is **demolished** (or never built).
//! - A register footprint wholly in the area, of [`MIN_REBUILT_AREA_M2`] or more,
//!   with building returns and a detection over it, is **rebuilt** when its outline and the detected one are more than
//!   [`REBUILT_RMSE_M`] apart (RMS). The distance is taken both ways, each on the
//!   part that can be compared: the footprint's boundary, less its party walls
//!   (within [`PARTY_WALL_M`] of another footprint), to the nearest detected boundary;
//!   and the detected boundary nearest to this footprint (not inside another one) to
//!   the footprint's boundary. A shrunken or extended building shows in one of the
//!   two; a terrace traced as one region does not make each house "rebuilt", nor
//!   does a new building next to one.
//! - Detected footprints get the ref `lidar:<x>_<y>` of their centroid in whole
//!   metres, so that detecting the same points again gives the same refs and changes
//!   nothing.

use geo::{
    unary_union, Area, BooleanOps, BoundingRect, Centroid, Contains, Coord, Distance, Euclidean,
    LineString, MultiPolygon, Point, Polygon, Rect,
};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{Envelope, RTree, RTreeObject};
use rustc_hash::{FxHashMap, FxHashSet};

use super::regions::{cell_of, Cell};
use super::score::offset;
use super::DetectedFootprint;

/// Outlines further apart than this (RMS) make a footprint "rebuilt", metres.
pub const REBUILT_RMSE_M: f64 = 1.0;
/// Footprints smaller than this are not judged rebuilt, m2: detection finds sheds
/// and garden buildings under 25 m2 unreliably (Delft: 35 of 46), and a traced
/// outline a metre off such a shed says more about the tracing than the shed.
pub const MIN_REBUILT_AREA_M2: f64 = 25.0;
/// Boundary within this of another footprint is a party wall, not compared, metres.
pub const PARTY_WALL_M: f64 = 0.5;
/// Spacing of the boundary samples compared, metres.
const SAMPLE_M: f64 = 0.5;
/// Cell of the building-return index, metres.
const POINT_CELL_M: f64 = 2.0;

/// Where a registered footprint came from (`tetto.footprint.source`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootprintSource {
    /// Imported from a register file.
    File,
    /// Detected in the points by an earlier run.
    Lidar,
}

impl FootprintSource {
    /// The value of `tetto.footprint.source`.
    pub fn as_str(self) -> &'static str {
        match self {
            FootprintSource::File => "file",
            FootprintSource::Lidar => "lidar",
        }
    }
}

/// A footprint of the register over the scanned area.
#[derive(Debug, Clone, PartialEq)]
pub struct RegisterFootprint {
    pub id: i64,
    pub reference: String,
    pub geom: MultiPolygon<f64>,
    pub source: FootprintSource,
    /// Whether it lies wholly inside the scanned area (only those can be judged
    /// demolished or rebuilt, or be replaced).
    pub inside: bool,
}

/// What a run does with the register.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DetectMode {
    /// Add the new buildings; imported footprints stay as they are.
    #[default]
    AddMissing,
    /// Every footprint inside the scanned area gives way to the detected ones.
    Replace,
    /// Write nothing; say what would change.
    Report,
}

/// Kinds of [`Change`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChangeKind {
    New,
    Demolished,
    Rebuilt,
}

impl ChangeKind {
    /// The value of `tetto.footprint_change.kind`.
    pub fn as_str(self) -> &'static str {
        match self {
            ChangeKind::New => "new",
            ChangeKind::Demolished => "demolished",
            ChangeKind::Rebuilt => "rebuilt",
        }
    }
}

/// One difference between the register and the points.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub kind: ChangeKind,
    /// The register footprint (demolished, rebuilt).
    pub footprint: Option<usize>,
    /// The detected footprint (new: the one it is part of; rebuilt: the one covering
    /// most of the footprint).
    pub detected: Option<usize>,
    /// New: index into [`ChangePlan::new`].
    pub new: Option<usize>,
    /// Building returns inside the footprint, or inside the new building.
    pub building_points: usize,
    /// Rebuilt: the RMS distance between the outlines, metres.
    pub outline_rmse_m: Option<f64>,
}

/// A detected footprint as judged against the register.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgedDetection {
    /// Share under imported footprints, in [0, 1].
    pub covered: f64,
    /// The imported footprint covering most of it (index into the register).
    pub under: Option<usize>,
}

/// A footprint to write: a whole detection, or the part of one no imported footprint
/// covers.
#[derive(Debug, Clone, PartialEq)]
pub struct NewFootprint {
    pub polygon: Polygon<f64>,
    /// `lidar:<x>_<y>`, unique in the run.
    pub reference: String,
    /// The detection it comes from.
    pub detection: usize,
}

/// The outcome of [`plan_changes`]; indices are into its inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangePlan {
    /// One per detected footprint, in order.
    pub detections: Vec<JudgedDetection>,
    /// The buildings the register lacks: the parts of detections outside every
    /// imported footprint, of [`MIN_NEW_WIDTH_M`] or more and the minimum area.
    pub new: Vec<NewFootprint>,
    /// What the mode writes: the new buildings (add-missing), every detection whole
    /// (replace), nothing (report).
    pub write: Vec<NewFootprint>,
    /// Register footprints to delete: detections of an earlier run not written again;
    /// in replace mode, everything inside the area not written again.
    pub delete: Vec<usize>,
    pub changes: Vec<Change>,
}

impl ChangePlan {
    /// Changes of one kind.
    pub fn count(&self, kind: ChangeKind) -> usize {
        self.changes.iter().filter(|c| c.kind == kind).count()
    }
}

/// The part of a detection outside the register is a building of its own only where
/// it is at least this wide, metres: the rim an outline traced half a metre wide of its
/// footprint is not (it is opened away).
pub const MIN_NEW_WIDTH_M: f64 = 3.0;

/// Judges `detected` against `register` (the footprints meeting the scanned area),
/// with `building_xy` the building returns of the area and `min_area_m2` the smallest
/// building. See the module doc.
pub fn plan_changes(
    detected: &[DetectedFootprint],
    register: &[RegisterFootprint],
    building_xy: &[[f64; 2]],
    min_area_m2: f64,
    mode: DetectMode,
) -> ChangePlan {
    let tree = RTree::bulk_load(
        register
            .iter()
            .enumerate()
            .filter_map(|(i, f)| f.geom.bounding_rect().map(|r| (i, r)))
            .map(|(i, r)| GeomWithData::new(rectangle(r, 0.0), i))
            .collect(),
    );
    let near = |r: Rect<f64>, by: f64| -> Vec<usize> {
        let mut v: Vec<usize> = tree
            .locate_in_envelope_intersecting(&rectangle(r, by).envelope())
            .map(|g| g.data)
            .collect();
        v.sort_unstable();
        v
    };
    let imported = |i: &usize| register[*i].source == FootprintSource::File;
    let points = PointIndex::new(building_xy);

    let mut detections = Vec::with_capacity(detected.len());
    let mut pieces: Vec<(Polygon<f64>, usize)> = Vec::new();
    for (k, d) in detected.iter().enumerate() {
        let area = d.polygon.unsigned_area();
        let mut covered = 0.0;
        let mut under: Option<(usize, f64)> = None;
        let mut below = Vec::new();
        if let Some(r) = d.polygon.bounding_rect() {
            for i in near(r, 0.0).into_iter().filter(imported) {
                let a = d.polygon.intersection(&register[i].geom).unsigned_area();
                if a > 0.0 {
                    covered += a;
                    below.push(&register[i].geom);
                    if under.is_none_or(|(_, b)| a > b) {
                        under = Some((i, a));
                    }
                }
            }
        }
        detections.push(JudgedDetection {
            covered: if area > 0.0 {
                (covered / area).min(1.0)
            } else {
                0.0
            },
            under: under.map(|(i, _)| i),
        });
        let outside = if below.is_empty() {
            MultiPolygon(vec![d.polygon.clone()])
        } else {
            opened(
                &MultiPolygon(vec![d.polygon.clone()]).difference(&unary_union(below)),
                MIN_NEW_WIDTH_M,
            )
        };
        pieces.extend(
            outside
                .into_iter()
                .filter(|p| p.unsigned_area() >= min_area_m2)
                .map(|p| (p, k)),
        );
    }
    let new = new_footprints(pieces);
    let mut changes: Vec<Change> = new
        .iter()
        .enumerate()
        .map(|(n, f)| Change {
            kind: ChangeKind::New,
            footprint: None,
            detected: Some(f.detection),
            new: Some(n),
            building_points: f.polygon.bounding_rect().map_or(0, |r| {
                points.count_in(&MultiPolygon(vec![f.polygon.clone()]), r)
            }),
            outline_rmse_m: None,
        })
        .collect();

    let detected_tree = RTree::bulk_load(
        detected
            .iter()
            .enumerate()
            .filter_map(|(k, d)| d.polygon.bounding_rect().map(|r| (k, r)))
            .map(|(k, r)| GeomWithData::new(rectangle(r, 0.0), k))
            .collect(),
    );
    // The new buildings are neighbours too: their walls are party walls, and the
    // detected boundary around them is theirs.
    let new_geoms: Vec<MultiPolygon<f64>> = new
        .iter()
        .map(|f| MultiPolygon(vec![f.polygon.clone()]))
        .collect();
    for (i, f) in register.iter().enumerate() {
        if f.source != FootprintSource::File || !f.inside {
            continue;
        }
        let Some(r) = f.geom.bounding_rect() else {
            continue;
        };
        let n = points.count_in(&f.geom, r);
        if n == 0 {
            changes.push(Change {
                kind: ChangeKind::Demolished,
                footprint: Some(i),
                detected: None,
                new: None,
                building_points: 0,
                outline_rmse_m: None,
            });
            continue;
        }
        if f.geom.unsigned_area() < MIN_REBUILT_AREA_M2 {
            continue;
        }
        let mut over: Vec<(usize, f64)> = detected_tree
            .locate_in_envelope_intersecting(&rectangle(r, 0.0).envelope())
            .map(|g| g.data)
            .map(|k| (k, detected[k].polygon.intersection(&f.geom).unsigned_area()))
            .filter(|&(_, a)| a > 0.0)
            .collect();
        if over.is_empty() {
            continue;
        }
        over.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let over_ids: Vec<usize> = over.iter().map(|&(k, _)| k).collect();
        let reach = rectangle(r, PARTY_WALL_M + 20.0).envelope();
        let neighbours: Vec<&MultiPolygon<f64>> = near(r, PARTY_WALL_M + 20.0)
            .into_iter()
            .filter(|&j| j != i)
            .map(|j| &register[j].geom)
            .chain(new_geoms.iter().filter(|g| {
                g.bounding_rect()
                    .is_some_and(|b| reach.intersects(&rectangle(b, 0.0).envelope()))
            }))
            .collect();
        let rmse = outline_rmse(&f.geom, &neighbours, detected, &over_ids);
        if let Some(e) = rmse.filter(|&e| e > REBUILT_RMSE_M) {
            changes.push(Change {
                kind: ChangeKind::Rebuilt,
                footprint: Some(i),
                detected: Some(over[0].0),
                new: None,
                building_points: n,
                outline_rmse_m: Some(e),
            });
        }
    }

    let write = match mode {
        DetectMode::AddMissing => new.clone(),
        DetectMode::Replace => new_footprints(
            detected
                .iter()
                .enumerate()
                .map(|(k, d)| (d.polygon.clone(), k))
                .collect(),
        ),
        DetectMode::Report => Vec::new(),
    };
    let written: FxHashSet<&str> = write.iter().map(|w| w.reference.as_str()).collect();
    let delete = match mode {
        DetectMode::Report => Vec::new(),
        DetectMode::AddMissing | DetectMode::Replace => register
            .iter()
            .enumerate()
            .filter(|(_, f)| f.inside && !written.contains(f.reference.as_str()))
            .filter(|(_, f)| mode == DetectMode::Replace || f.source == FootprintSource::Lidar)
            .map(|(i, _)| i)
            .collect(),
    };
    ChangePlan {
        detections,
        new,
        write,
        delete,
        changes,
    }
}

/// The polygons with their refs ([`detection_refs`]).
fn new_footprints(pieces: Vec<(Polygon<f64>, usize)>) -> Vec<NewFootprint> {
    let refs = detection_refs(pieces.iter().map(|(p, _)| p));
    pieces
        .into_iter()
        .zip(refs)
        .map(|((polygon, detection), reference)| NewFootprint {
            polygon,
            reference,
            detection,
        })
        .collect()
}

/// `area` less every part narrower than `width` (a morphological opening, with mitred
/// corners so that right angles stay right), within `area`.
fn opened(area: &MultiPolygon<f64>, width: f64) -> MultiPolygon<f64> {
    let core = offset(area, -width / 2.0);
    if core.0.is_empty() {
        return core;
    }
    offset(&core, width / 2.0).intersection(area)
}

/// `lidar:<x>_<y>` of each centroid in whole metres; a ref taken already gets `-2`,
/// `-3`, ... in the order of the detection (which is deterministic).
fn detection_refs<'a>(polygons: impl Iterator<Item = &'a Polygon<f64>>) -> Vec<String> {
    let mut seen: FxHashMap<String, usize> = FxHashMap::default();
    polygons
        .map(|p| {
            let c = p.centroid().map_or((0.0, 0.0), |c| (c.x(), c.y()));
            let base = format!("lidar:{:.0}_{:.0}", c.0, c.1);
            let n = seen.entry(base.clone()).or_insert(0);
            *n += 1;
            if *n == 1 {
                base
            } else {
                format!("{base}-{n}")
            }
        })
        .collect()
}

/// RMS distance between footprint `f` and the detected outlines `over`, both ways
/// (module doc), with `neighbours` the other footprints near it; `None` when nothing
/// can be compared.
fn outline_rmse(
    f: &MultiPolygon<f64>,
    neighbours: &[&MultiPolygon<f64>],
    detected: &[DetectedFootprint],
    over: &[usize],
) -> Option<f64> {
    let dist_to_rings = |p: Point<f64>, polys: &mut dyn Iterator<Item = &Polygon<f64>>| {
        polys
            .flat_map(|poly| std::iter::once(poly.exterior()).chain(poly.interiors()))
            .map(|ring| Euclidean.distance(&p, ring))
            .fold(f64::INFINITY, f64::min)
    };
    let (mut sum, mut n) = (0.0, 0usize);
    for p in samples(f.iter()) {
        let party = neighbours
            .iter()
            .any(|g| Euclidean.distance(&p, *g) <= PARTY_WALL_M);
        if party {
            continue;
        }
        let d = dist_to_rings(p, &mut over.iter().map(|&k| &detected[k].polygon));
        sum += d * d;
        n += 1;
    }
    for &k in over {
        for p in samples(std::iter::once(&detected[k].polygon)) {
            let own = Euclidean.distance(&p, f);
            let elsewhere = neighbours
                .iter()
                .any(|g| g.contains(&p) || Euclidean.distance(&p, *g) < own);
            // Where the detection split a building into parts of different heights,
            // the parts' common wall is no outline.
            let split = over
                .iter()
                .any(|&j| j != k && Euclidean.distance(&p, &detected[j].polygon) <= PARTY_WALL_M);
            if elsewhere || split {
                continue;
            }
            let d = dist_to_rings(p, &mut f.iter());
            sum += d * d;
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Points every [`SAMPLE_M`] along every ring of `polys`, vertices included.
fn samples<'a>(polys: impl Iterator<Item = &'a Polygon<f64>>) -> Vec<Point<f64>> {
    let mut out = Vec::new();
    for poly in polys {
        for ring in std::iter::once(poly.exterior()).chain(poly.interiors()) {
            sample_ring(ring, &mut out);
        }
    }
    out
}

fn sample_ring(ring: &LineString<f64>, out: &mut Vec<Point<f64>>) {
    for w in ring.0.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.x - a.x).hypot(b.y - a.y);
        let steps = (len / SAMPLE_M).ceil().max(1.0) as usize;
        for s in 0..steps {
            let t = s as f64 / steps as f64;
            out.push(Point::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)));
        }
    }
}

fn rectangle(r: Rect<f64>, by: f64) -> Rectangle<[f64; 2]> {
    Rectangle::from_corners(
        [r.min().x - by, r.min().y - by],
        [r.max().x + by, r.max().y + by],
    )
}

/// Building returns by cells of [`POINT_CELL_M`], to count those in a footprint.
struct PointIndex(FxHashMap<Cell, Vec<Coord<f64>>>);

impl PointIndex {
    fn new(xy: &[[f64; 2]]) -> PointIndex {
        let mut m: FxHashMap<Cell, Vec<Coord<f64>>> = FxHashMap::default();
        for p in xy.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
            m.entry(cell_of(p[0], p[1], POINT_CELL_M))
                .or_default()
                .push(Coord { x: p[0], y: p[1] });
        }
        PointIndex(m)
    }

    fn count_in(&self, geom: &MultiPolygon<f64>, r: Rect<f64>) -> usize {
        let (i0, j0) = cell_of(r.min().x, r.min().y, POINT_CELL_M);
        let (i1, j1) = cell_of(r.max().x, r.max().y, POINT_CELL_M);
        let mut n = 0;
        for i in i0..=i1 {
            for j in j0..=j1 {
                if let Some(v) = self.0.get(&(i, j)) {
                    n += v.iter().filter(|&&c| geom.contains(&c)).count();
                }
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon<f64> {
        Rect::new((x0, y0), (x1, y1)).to_polygon()
    }

    fn detected(p: Polygon<f64>) -> DetectedFootprint {
        DetectedFootprint {
            polygon: p,
            confidence: 0.9,
            points: 400,
            top_z: 10.0,
            regularized: true,
        }
    }

    fn footprint(id: i64, p: Polygon<f64>, source: FootprintSource) -> RegisterFootprint {
        RegisterFootprint {
            id,
            reference: format!("f{id}"),
            geom: MultiPolygon(vec![p]),
            source,
            inside: true,
        }
    }

    /// Building returns every metre over `r`.
    fn returns_over(r: [f64; 4], out: &mut Vec<[f64; 2]>) {
        let mut x = r[0] + 0.5;
        while x < r[2] {
            let mut y = r[1] + 0.5;
            while y < r[3] {
                out.push([x, y]);
                y += 1.0;
            }
            x += 1.0;
        }
    }

    /// A terrace of two houses traced as one region, a house without returns, a new
    /// building and a house of which the points show only the western 6 m.
    fn town() -> (
        Vec<DetectedFootprint>,
        Vec<RegisterFootprint>,
        Vec<[f64; 2]>,
    ) {
        let register = vec![
            footprint(1, rect(0.0, 0.0, 10.0, 10.0), FootprintSource::File),
            footprint(2, rect(10.0, 0.0, 20.0, 10.0), FootprintSource::File),
            footprint(3, rect(40.0, 0.0, 50.0, 10.0), FootprintSource::File),
            footprint(4, rect(0.0, 30.0, 10.0, 40.0), FootprintSource::File),
        ];
        let detected = vec![
            detected(rect(0.2, 0.1, 20.1, 9.8)),
            detected(rect(60.0, 0.0, 70.0, 10.0)),
            detected(rect(0.0, 30.0, 6.0, 40.0)),
        ];
        let mut xy = Vec::new();
        for r in [
            [0.0, 0.0, 20.0, 10.0],
            [60.0, 0.0, 70.0, 10.0],
            [0.0, 30.0, 6.0, 40.0],
        ] {
            returns_over(r, &mut xy);
        }
        (detected, register, xy)
    }

    fn plan(
        d: &[DetectedFootprint],
        r: &[RegisterFootprint],
        xy: &[[f64; 2]],
        mode: DetectMode,
    ) -> ChangePlan {
        plan_changes(d, r, xy, 10.0, mode)
    }

    #[test]
    fn new_demolished_and_rebuilt_are_told_apart() {
        let (d, r, xy) = town();
        let plan = plan(&d, &r, &xy, DetectMode::AddMissing);
        let kinds: Vec<(ChangeKind, Option<usize>, Option<usize>)> = plan
            .changes
            .iter()
            .map(|c| (c.kind, c.footprint, c.detected))
            .collect();
        assert_eq!(
            kinds,
            vec![
                (ChangeKind::New, None, Some(1)),
                (ChangeKind::Demolished, Some(2), None),
                (ChangeKind::Rebuilt, Some(3), Some(2)),
            ],
            "the terrace under two footprints is known, the houses of it not rebuilt"
        );
        let rebuilt = &plan.changes[2];
        let e = rebuilt.outline_rmse_m.unwrap_or(0.0);
        assert!((1.0..3.0).contains(&e), "4 m of the house gone: rmse {e}");
        assert_eq!(rebuilt.building_points, 60);
        assert_eq!(plan.changes[0].building_points, 100);
        assert!(plan.detections[0].covered > 0.99);
        assert_eq!(
            plan.detections[0].under,
            Some(1),
            "the footprint it most lies under"
        );
        assert_eq!(plan.detections[1].covered, 0.0);
        let written: Vec<&str> = plan.write.iter().map(|w| w.reference.as_str()).collect();
        assert_eq!(written, vec!["lidar:65_5"]);
        assert!(plan.delete.is_empty(), "add-missing deletes no import");
    }

    #[test]
    fn a_house_missing_from_a_terrace_or_an_extension_is_new() {
        let r = vec![
            footprint(1, rect(0.0, 0.0, 10.0, 10.0), FootprintSource::File),
            footprint(2, rect(0.0, 30.0, 10.0, 40.0), FootprintSource::File),
        ];
        // The terrace of two is one region; the second house has a 4 m extension.
        let d = vec![
            detected(rect(0.3, -0.2, 20.2, 10.1)),
            detected(rect(0.0, 30.0, 14.0, 40.0)),
        ];
        let mut xy = Vec::new();
        returns_over([0.0, 0.0, 20.0, 10.0], &mut xy);
        returns_over([0.0, 30.0, 14.0, 40.0], &mut xy);
        let plan = plan(&d, &r, &xy, DetectMode::AddMissing);
        let new: Vec<(usize, f64)> = plan
            .write
            .iter()
            .map(|w| {
                (
                    w.detection,
                    (w.polygon.unsigned_area() * 10.0).round() / 10.0,
                )
            })
            .collect();
        assert_eq!(
            new,
            vec![(0, 105.1), (1, 40.0)],
            "the rims are no buildings"
        );
        assert_eq!(plan.count(ChangeKind::New), 2);
        assert_eq!(
            plan.count(ChangeKind::Rebuilt),
            0,
            "a new neighbour does not make a house rebuilt: {:?}",
            plan.changes
        );
    }

    #[test]
    fn a_slightly_shifted_outline_is_not_rebuilt() {
        let r = vec![footprint(
            1,
            rect(0.0, 0.0, 10.0, 10.0),
            FootprintSource::File,
        )];
        let d = vec![detected(rect(0.5, -0.4, 10.6, 9.5))];
        let mut xy = Vec::new();
        returns_over([0.0, 0.0, 10.0, 10.0], &mut xy);
        let plan = plan(&d, &r, &xy, DetectMode::AddMissing);
        assert!(plan.changes.is_empty(), "{:?}", plan.changes);
    }

    #[test]
    fn add_missing_replaces_stale_detections_only() {
        let (d, mut r, xy) = town();
        // An earlier run's footprint the points no longer show, and one they do.
        let mut stale = footprint(5, rect(80.0, 0.0, 90.0, 10.0), FootprintSource::Lidar);
        stale.reference = "lidar:85_5".into();
        let mut again = footprint(6, rect(60.0, 0.0, 70.0, 10.0), FootprintSource::Lidar);
        again.reference = "lidar:65_5".into();
        r.push(stale);
        r.push(again);
        let plan = plan(&d, &r, &xy, DetectMode::AddMissing);
        assert_eq!(plan.delete, vec![4], "only the stale detection goes");
        assert_eq!(
            plan.count(ChangeKind::New),
            1,
            "a detection under an earlier detection is still new to the register"
        );
    }

    #[test]
    fn replace_writes_every_detection_and_deletes_the_rest_inside() {
        let (d, mut r, xy) = town();
        r[3].inside = false;
        let plan = plan(&d, &r, &xy, DetectMode::Replace);
        assert_eq!(plan.write.len(), d.len());
        assert_eq!(
            plan.delete,
            vec![0, 1, 2],
            "the footprint reaching outside stays"
        );
    }

    #[test]
    fn report_writes_and_deletes_nothing() {
        let (d, r, xy) = town();
        let plan = plan(&d, &r, &xy, DetectMode::Report);
        assert!(plan.write.is_empty());
        assert!(plan.delete.is_empty());
        assert_eq!(plan.changes.len(), 3);
    }

    #[test]
    fn footprints_reaching_outside_the_scan_are_not_judged() {
        let (d, mut r, xy) = town();
        for f in &mut r {
            f.inside = false;
        }
        let plan = plan(&d, &r, &xy, DetectMode::AddMissing);
        assert_eq!(plan.count(ChangeKind::Demolished), 0);
        assert_eq!(plan.count(ChangeKind::Rebuilt), 0);
        assert_eq!(plan.count(ChangeKind::New), 1);
    }

    #[test]
    fn refs_are_stable_and_unique() {
        let p = [
            rect(0.0, 0.0, 10.0, 10.0),
            rect(0.2, 0.2, 9.8, 9.8),
            rect(100.0, 0.0, 110.0, 11.0),
        ];
        assert_eq!(
            detection_refs(p.iter()),
            vec!["lidar:5_5", "lidar:5_5-2", "lidar:105_6"]
        );
    }
}
