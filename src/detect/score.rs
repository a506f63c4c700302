//! Scores of a detection against reference footprints: seed 001's (Kokkas & Dowman)
//! by-area and by-building figures, with the size classes < 25, 25-100 and > 100 m2,
//! and seed 004's (Mousa et al.) outline RMSE.
//!
//! By area, the detected and the reference footprints are each merged into one
//! surface: true positive = both, false positive = detected only, false negative =
//! reference only. By building, a reference counts as found when the detection covers
//! more than half of it, and a detected footprint as correct when the reference
//! covers more than half of it. The outline RMSE of a correct detected footprint is
//! over its vertices, each taken to the nearest reference boundary: it measures how
//! far the corners the detection claims are from walls that exist.

use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::{
    unary_union, Area, BooleanOps, BoundingRect, Buffer, Centroid, Contains, ConvexHull, Distance,
    Euclidean, Intersects, MultiPolygon, Point, Polygon, Rect,
};

/// The upper ends of the size classes, m2: [0, 25), [25, 100) and [100, inf).
pub const SIZE_CLASSES_M2: [f64; 2] = [25.0, 100.0];

/// Clouds this close together are one, metres.
pub const TILE_GAP_M: f64 = 0.5;

/// How far around a detected footprint reference boundaries are looked for, metres.
const NEAR_M: f64 = 5.0;

/// The by-area figures; shares in [0, 1] (`NaN` where the denominator is 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaScore {
    pub tp_m2: f64,
    pub fp_m2: f64,
    pub fn_m2: f64,
    /// TP / (TP + FN): seed 001's detection percentage.
    pub completeness: f64,
    /// TP / (TP + FP).
    pub correctness: f64,
    /// FP / TP.
    pub branching_factor: f64,
    /// TP / (TP + FP + FN).
    pub quality: f64,
}

impl AreaScore {
    fn new(tp_m2: f64, fp_m2: f64, fn_m2: f64) -> AreaScore {
        AreaScore {
            tp_m2,
            fp_m2,
            fn_m2,
            completeness: tp_m2 / (tp_m2 + fn_m2),
            correctness: tp_m2 / (tp_m2 + fp_m2),
            branching_factor: fp_m2 / tp_m2,
            quality: tp_m2 / (tp_m2 + fp_m2 + fn_m2),
        }
    }
}

/// One reference footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceScore {
    pub area_m2: f64,
    /// The share of it the detection covers.
    pub covered: f64,
    /// `covered > 0.5`.
    pub found: bool,
    /// Index into [`SIZE_CLASSES_M2`]'s classes: 0 (< 25 m2), 1 (25-100), 2 (> 100).
    pub size_class: usize,
}

/// One detected footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectedScore {
    pub area_m2: f64,
    /// The share of it inside the reference.
    pub inside: f64,
    /// `inside > 0.5`.
    pub correct: bool,
    /// Outline RMSE, metres, for a correct footprint with a reference boundary within
    /// 5 m of its box.
    pub rmse_m: Option<f64>,
}

/// Found and total references of one size class.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClassCount {
    pub total: usize,
    pub found: usize,
}

/// Everything [`evaluate`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub area: AreaScore,
    /// Per size class: < 25, 25-100, > 100 m2.
    pub size_classes: [ClassCount; 3],
    pub references: Vec<ReferenceScore>,
    pub detected: Vec<DetectedScore>,
    /// Median of the per-footprint outline RMSEs, metres.
    pub outline_rmse_median_m: Option<f64>,
    /// RMSE over the vertices of all correct footprints together, metres.
    pub outline_rmse_m: Option<f64>,
}

impl Evaluation {
    /// References found, of all.
    pub fn found(&self) -> ClassCount {
        ClassCount {
            total: self.references.len(),
            found: self.references.iter().filter(|r| r.found).count(),
        }
    }

    /// Detected footprints that are correct, of all.
    pub fn correct(&self) -> ClassCount {
        ClassCount {
            total: self.detected.len(),
            found: self.detected.iter().filter(|d| d.correct).count(),
        }
    }
}

/// The labels of the size classes: "< 25 m2", "25-100 m2", "> 100 m2".
pub fn size_class_labels() -> [String; 3] {
    let [a, b] = SIZE_CLASSES_M2;
    [
        format!("< {a:.0} m2"),
        format!("{a:.0}-{b:.0} m2"),
        format!("> {b:.0} m2"),
    ]
}

/// The figures as `tetto eval footprints` prints them: by area, per size class (and
/// over 25 m2), and the outline RMSE.
impl std::fmt::Display for Evaluation {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = &self.area;
        writeln!(
            out,
            "by area: completeness {:.1} %, correctness {:.1} %, branching factor {:.3}, quality {:.1} % (TP {:.0} m2, FP {:.0} m2, FN {:.0} m2)",
            100.0 * a.completeness,
            100.0 * a.correctness,
            a.branching_factor,
            100.0 * a.quality,
            a.tp_m2,
            a.fp_m2,
            a.fn_m2
        )?;
        writeln!(out, "by building (found: more than half of it detected):")?;
        let line = |out: &mut std::fmt::Formatter<'_>, label: &str, c: ClassCount| {
            writeln!(
                out,
                "  {label:<10} {:>5} of {:>5} found ({:.1} %)",
                c.found,
                c.total,
                100.0 * c.found as f64 / c.total.max(1) as f64
            )
        };
        for (label, c) in size_class_labels().iter().zip(&self.size_classes) {
            line(out, label, *c)?;
        }
        let over25 = self.size_classes[1..]
            .iter()
            .fold(ClassCount::default(), |s, c| ClassCount {
                total: s.total + c.total,
                found: s.found + c.found,
            });
        line(out, "over 25 m2", over25)?;
        let (f, c) = (self.found(), self.correct());
        writeln!(
            out,
            "  all        {:>5} of {:>5} found; {} of {} detected correct",
            f.found, f.total, c.found, c.total
        )?;
        let m = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3} m"));
        write!(
            out,
            "outline RMSE: median {} over the {} correct footprints, {} over all their vertices",
            m(self.outline_rmse_median_m),
            self.detected.iter().filter(|d| d.rmse_m.is_some()).count(),
            m(self.outline_rmse_m)
        )
    }
}

fn grown(r: Rect<f64>, by: f64) -> Rect<f64> {
    Rect::new(
        (r.min().x - by, r.min().y - by),
        (r.max().x + by, r.max().y + by),
    )
}

/// The union of the polygons of `all` whose boxes meet `near`.
fn union_near<'a>(
    all: impl Iterator<Item = (&'a MultiPolygon<f64>, &'a Option<Rect<f64>>)>,
    near: Rect<f64>,
) -> MultiPolygon<f64> {
    let hits: Vec<&MultiPolygon<f64>> = all
        .filter(|(_, b)| b.is_some_and(|b| b.intersects(&near)))
        .map(|(p, _)| p)
        .collect();
    unary_union(hits)
}

/// `area` offset by `d` metres (outward when positive), with mitred corners so that
/// right angles stay right.
pub(crate) fn offset(area: &MultiPolygon<f64>, d: f64) -> MultiPolygon<f64> {
    area.buffer_with_style(BufferStyle::new(d).line_join(LineJoin::Miter(0.1)))
}

/// The area the clouds cover, from their boxes: tiles meet edge to edge, or (by their
/// header bounds) a millimetre apart, so the union is closed over [`TILE_GAP_M`].
pub fn scanned_area(clouds: &[Rect<f64>]) -> MultiPolygon<f64> {
    let boxes: Vec<Polygon<f64>> = clouds.iter().map(|r| r.to_polygon()).collect();
    offset(&offset(&unary_union(boxes.iter()), TILE_GAP_M), -TILE_GAP_M)
}

/// Where a detection can be scored against a reference: inside the [`scanned_area`]
/// shrunk by `margin_m` (a building cut by a cloud's edge is half-seen) and inside the
/// reference's convex hull (a test area's register lists every building inside it and
/// none beyond). Count only the footprints, detected and reference, whose centroid
/// lies in it ([`centroid_within`]), so that buildings beyond either count neither way.
pub fn comparable_area(
    clouds: &[Rect<f64>],
    reference: &[MultiPolygon<f64>],
    margin_m: f64,
) -> MultiPolygon<f64> {
    let seen = offset(&scanned_area(clouds), -margin_m);
    let hull = MultiPolygon(reference.iter().flat_map(|m| m.0.clone()).collect()).convex_hull();
    seen.intersection(&MultiPolygon(vec![hull]))
}

/// Whether the centroid of `geom` lies in `area`.
pub fn centroid_within(geom: &MultiPolygon<f64>, area: &MultiPolygon<f64>) -> bool {
    geom.centroid().is_some_and(|c| area.contains(&c))
}

/// Scores `detected` against `reference` (same CRS, metres). Both may overlap among
/// themselves (they are merged for the by-area figures).
pub fn evaluate(detected: &[Polygon<f64>], reference: &[MultiPolygon<f64>]) -> Evaluation {
    let det: Vec<MultiPolygon<f64>> = detected
        .iter()
        .map(|p| MultiPolygon(vec![p.clone()]))
        .collect();
    let det_box: Vec<Option<Rect<f64>>> = det.iter().map(BoundingRect::bounding_rect).collect();
    let ref_box: Vec<Option<Rect<f64>>> =
        reference.iter().map(BoundingRect::bounding_rect).collect();
    let d_all = unary_union(&det);
    let r_all = unary_union(reference);
    let tp = d_all.intersection(&r_all).unsigned_area();
    let area = AreaScore::new(tp, d_all.unsigned_area() - tp, r_all.unsigned_area() - tp);

    let mut size_classes = [ClassCount::default(); 3];
    let references: Vec<ReferenceScore> = reference
        .iter()
        .zip(&ref_box)
        .map(|(r, b)| {
            let a = r.unsigned_area();
            let covered = match b {
                Some(b) if a > 0.0 => {
                    let d = union_near(det.iter().zip(&det_box), *b);
                    r.intersection(&d).unsigned_area() / a
                }
                _ => 0.0,
            };
            let size_class = SIZE_CLASSES_M2.iter().filter(|&&t| a >= t).count();
            size_classes[size_class].total += 1;
            size_classes[size_class].found += usize::from(covered > 0.5);
            ReferenceScore {
                area_m2: a,
                covered,
                found: covered > 0.5,
                size_class,
            }
        })
        .collect();

    let mut pooled = (0.0, 0usize);
    let mut detected_scores: Vec<DetectedScore> = Vec::with_capacity(det.len());
    for (d, b) in det.iter().zip(&det_box) {
        let a = d.unsigned_area();
        let Some(b) = b else {
            detected_scores.push(DetectedScore {
                area_m2: a,
                inside: 0.0,
                correct: false,
                rmse_m: None,
            });
            continue;
        };
        let r = union_near(reference.iter().zip(&ref_box), *b);
        let inside = if a > 0.0 {
            d.intersection(&r).unsigned_area() / a
        } else {
            0.0
        };
        let correct = inside > 0.5;
        let rmse_m = if correct {
            vertex_rmse(d, reference, &ref_box, grown(*b, NEAR_M)).map(|(sum, n)| {
                pooled.0 += sum;
                pooled.1 += n;
                (sum / n as f64).sqrt()
            })
        } else {
            None
        };
        detected_scores.push(DetectedScore {
            area_m2: a,
            inside,
            correct,
            rmse_m,
        });
    }
    let mut rmses: Vec<f64> = detected_scores.iter().filter_map(|d| d.rmse_m).collect();
    rmses.sort_by(f64::total_cmp);
    let outline_rmse_median_m = (!rmses.is_empty()).then(|| {
        let m = rmses.len();
        if m % 2 == 1 {
            rmses[m / 2]
        } else {
            0.5 * (rmses[m / 2 - 1] + rmses[m / 2])
        }
    });
    Evaluation {
        area,
        size_classes,
        references,
        detected: detected_scores,
        outline_rmse_median_m,
        outline_rmse_m: (pooled.1 > 0).then(|| (pooled.0 / pooled.1 as f64).sqrt()),
    }
}

/// The sum of squared distances from the vertices of `d` (closing vertices once) to
/// the nearest boundary of a reference whose box meets `near`, and their number;
/// `None` without such a reference.
fn vertex_rmse(
    d: &MultiPolygon<f64>,
    reference: &[MultiPolygon<f64>],
    ref_box: &[Option<Rect<f64>>],
    near: Rect<f64>,
) -> Option<(f64, usize)> {
    let rings: Vec<&geo::LineString<f64>> = reference
        .iter()
        .zip(ref_box)
        .filter(|(_, b)| b.is_some_and(|b| b.intersects(&near)))
        .flat_map(|(r, _)| r.iter())
        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
        .collect();
    if rings.is_empty() {
        return None;
    }
    let (mut sum, mut n) = (0.0, 0usize);
    for p in d {
        for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
            let v = &ring.0;
            let open = if v.len() > 1 && v.first() == v.last() {
                &v[..v.len() - 1]
            } else {
                &v[..]
            };
            for &c in open {
                let dist = rings
                    .iter()
                    .map(|r| Euclidean.distance(&Point(c), *r))
                    .fold(f64::INFINITY, f64::min);
                sum += dist * dist;
                n += 1;
            }
        }
    }
    (n > 0).then_some((sum, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon<f64> {
        polygon![(x: x0, y: y0), (x: x1, y: y0), (x: x1, y: y1), (x: x0, y: y1)]
    }

    #[test]
    fn hand_computed_scores() {
        // References: A 10 x 10 (100 m2: class 2, the 25-100 class ends below 100),
        // B 4 x 5 (20 m2, class 0), C 6 x 10 (60 m2, class 1).
        let reference = vec![
            MultiPolygon(vec![rect(0.0, 0.0, 10.0, 10.0)]),
            MultiPolygon(vec![rect(20.0, 0.0, 24.0, 5.0)]),
            MultiPolygon(vec![rect(40.0, 0.0, 46.0, 10.0)]),
        ];
        // Detected: A shifted 1 m east (90 m2 TP, 10 FP), B not found, C's west 2 m
        // only (20 m2, a third of C), and a false building of 25 m2.
        let detected = vec![
            rect(1.0, 0.0, 11.0, 10.0),
            rect(40.0, 0.0, 42.0, 10.0),
            rect(60.0, 0.0, 65.0, 5.0),
        ];
        let e = evaluate(&detected, &reference);
        let (tp, fp, fn_) = (110.0, 35.0, 70.0);
        assert!((e.area.tp_m2 - tp).abs() < 1e-9, "{:?}", e.area);
        assert!((e.area.fp_m2 - fp).abs() < 1e-9);
        assert!((e.area.fn_m2 - fn_).abs() < 1e-9);
        assert!((e.area.completeness - tp / (tp + fn_)).abs() < 1e-12);
        assert!((e.area.correctness - tp / (tp + fp)).abs() < 1e-12);
        assert!((e.area.branching_factor - fp / tp).abs() < 1e-12);
        assert!((e.area.quality - tp / (tp + fp + fn_)).abs() < 1e-12);
        assert_eq!(e.found(), ClassCount { total: 3, found: 1 });
        let classes: Vec<usize> = e.references.iter().map(|r| r.size_class).collect();
        assert_eq!(classes, vec![2, 0, 1]);
        assert_eq!(e.size_classes[2], ClassCount { total: 1, found: 1 });
        assert_eq!(e.size_classes[1], ClassCount { total: 1, found: 0 });
        // Correct: A's detection (90 %) and C's part (100 % inside C); not the false one.
        assert_eq!(e.correct(), ClassCount { total: 3, found: 2 });
        // A's detection: vertices (1,0) (1,10) at 0 m from A's bottom/top edges,
        // (11,0) (11,10) at 1 m from A's east edge: RMSE sqrt(2/4).
        let a = e.detected[0].rmse_m.expect("rmse");
        assert!((a - 0.5f64.sqrt()).abs() < 1e-12, "{a}");
        // C's part: (40,0) (40,10) on C; (42,0) (42,10) on its bottom and top: 0.
        let c = e.detected[1].rmse_m.expect("rmse");
        assert!(c.abs() < 1e-12, "{c}");
        assert_eq!(e.outline_rmse_median_m, Some(0.5 * (a + c)));
        let pooled = e.outline_rmse_m.expect("pooled");
        assert!((pooled - (2.0f64 / 8.0).sqrt()).abs() < 1e-12);
    }
}
