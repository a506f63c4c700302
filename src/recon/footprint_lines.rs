//! Candidate lines from the footprint itself (stage 3, third source): the edges at
//! each concave corner, extended inward to the far side of the footprint.
//!
//! Where two wings of a building meet, the footprint turns inward, and the wall
//! between the wings (where the roof type or height changes) usually continues one of
//! the footprint edges at that corner. City3D and roofer both use the footprint this
//! way. The point evidence finds such a junction too, but at a short or weak boundary
//! (a shed against a gable end, a narrow annex) its step edge can come out rotated or
//! end short, leaving a sliver of one wing at the other's height. The extensions only
//! offer cuts: the selection decides whether the two sides take different roofs,
//! and where they do not, the cells merge again into one face.

use super::lines::{Line2, RoofLine};

/// Settings of the footprint lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintLineConfig {
    /// A corner is concave when the boundary turns inward by more than this, degrees:
    /// smaller turns are digitising noise, not junctions.
    pub min_turn_deg: f64,
    /// Edges shorter than this are not extended (jags of a digitised outline), m.
    pub min_edge_m: f64,
    /// An extension shorter than this cuts nothing worth a cell, m.
    pub min_length_m: f64,
    /// An extension this close to a line already offered, and parallel to it, is
    /// that line, m.
    pub duplicate_m: f64,
    /// A step edge this close to an extension, and parallel to it, is moved onto it
    /// ([`snap_onto`]), m. Half the duplicate distance: at 0.3 m Delft's p90 went
    /// 0.311 -> 0.321 m (real footprints and walls disagree by that much).
    pub snap_m: f64,
}

impl Default for FootprintLineConfig {
    fn default() -> Self {
        FootprintLineConfig {
            min_turn_deg: 30.0,
            min_edge_m: 1.0,
            min_length_m: 1.0,
            duplicate_m: 0.3,
            snap_m: 0.15,
        }
    }
}

/// The inward extensions of the edges at the concave corners of `rings` (local
/// coordinates; the first ring of each polygon is its exterior, any orientation),
/// none repeating another ([`without_repeats`] drops those the points already gave).
/// Each comes with support 0, so ranked after every line the points gave.
pub fn concave_corner_lines(
    polygons: &[Vec<Vec<[f64; 2]>>],
    cfg: &FootprintLineConfig,
) -> Vec<RoofLine> {
    let edges: Vec<([f64; 2], [f64; 2])> = polygons
        .iter()
        .flatten()
        .flat_map(|r| (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()])))
        .filter(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]) > 1e-9)
        .collect();
    let min_turn = cfg.min_turn_deg.to_radians();
    let mut out: Vec<RoofLine> = Vec::new();
    for poly in polygons {
        for (k, ring) in poly.iter().enumerate() {
            let ring = interior_on_left(ring, k == 0);
            let n = ring.len();
            if n < 3 {
                continue;
            }
            for i in 0..n {
                let (p, v, q) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                let (din, lin) = unit(p, v);
                let (dout, lout) = unit(v, q);
                // Interior on the left: a right turn is concave.
                let turn = (din[0] * dout[1] - din[1] * dout[0])
                    .atan2(din[0] * dout[0] + din[1] * dout[1]);
                if turn > -min_turn {
                    continue;
                }
                // The incoming edge continues forward, the outgoing one backward.
                for (dir, edge_len) in [(din, lin), ([-dout[0], -dout[1]], lout)] {
                    if edge_len < cfg.min_edge_m {
                        continue;
                    }
                    let Some(t) = first_hit(v, dir, &edges) else {
                        continue;
                    };
                    if t < cfg.min_length_m {
                        continue;
                    }
                    let line = Line2 {
                        a: v,
                        b: [v[0] + dir[0] * t, v[1] + dir[1] * t],
                    };
                    let repeats = |l: &RoofLine| duplicates(&l.line, &line, cfg.duplicate_m);
                    if out.iter().any(repeats) {
                        continue;
                    }
                    out.push(RoofLine {
                        line,
                        support: 0,
                        intersection: false,
                    });
                }
            }
        }
    }
    out
}

/// Moves each step edge of `lines` (not a plane intersection) that runs along an
/// extension (parallel within about 3 degrees, both ends within `tol` of its
/// supporting line, overlapping it) onto that extension's supporting line.
///
/// A step edge is placed from the points on either side of it, so a few centimetres
/// off the wall the footprint surveys; cut beside the extension it leaves a strip of
/// one wing at the other's height (a 6 cm strip along a shed against a gable).
pub fn snap_onto(lines: &mut [RoofLine], extensions: &[RoofLine], tol: f64) {
    for l in lines.iter_mut().filter(|l| !l.intersection) {
        let target = extensions.iter().find(|e| {
            let ((off_a, t_a), (off_b, t_b)) = (frame(&e.line, l.line.a), frame(&e.line, l.line.b));
            let overlaps = t_a.max(t_b) > 0.0 && t_a.min(t_b) < e.line.len();
            parallel(&e.line, &l.line) && off_a <= tol && off_b <= tol && overlaps
        });
        if let Some(e) = target {
            let (o, d) = (e.line.a, e.line.dir());
            let project = |p: [f64; 2]| {
                let t = frame(&e.line, p).1;
                [o[0] + d[0] * t, o[1] + d[1] * t]
            };
            l.line = Line2 {
                a: project(l.line.a),
                b: project(l.line.b),
            };
        }
    }
}

/// `lines` without those that repeat a line of `existing` (parallel, within `tol` of
/// it and covered by it over 90 %).
pub fn without_repeats(lines: Vec<RoofLine>, existing: &[RoofLine], tol: f64) -> Vec<RoofLine> {
    lines
        .into_iter()
        .filter(|e| !existing.iter().any(|l| duplicates(&l.line, &e.line, tol)))
        .collect()
}

/// `p` in the frame of `l`: its distance from `l`'s supporting line and its position
/// along it from `l.a`, m.
fn frame(l: &Line2, p: [f64; 2]) -> (f64, f64) {
    let d = l.dir();
    let (dx, dy) = (p[0] - l.a[0], p[1] - l.a[1]);
    ((dx * d[1] - dy * d[0]).abs(), dx * d[0] + dy * d[1])
}

/// Whether `a` and `b` are parallel within about 3 degrees.
fn parallel(a: &Line2, b: &Line2) -> bool {
    let (da, db) = (a.dir(), b.dir());
    (da[0] * db[1] - da[1] * db[0]).abs() <= 0.05
}

/// The ring with the polygon's interior on its left: exteriors counter-clockwise,
/// holes clockwise; the closing vertex dropped.
fn interior_on_left(ring: &[[f64; 2]], exterior: bool) -> Vec<[f64; 2]> {
    let mut r: Vec<[f64; 2]> = ring.to_vec();
    if r.len() > 1 && r.first() == r.last() {
        r.pop();
    }
    let twice_area: f64 = (0..r.len())
        .map(|i| {
            let (a, b) = (r[i], r[(i + 1) % r.len()]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum();
    let ccw = twice_area > 0.0;
    if ccw != exterior {
        r.reverse();
    }
    r
}

fn unit(a: [f64; 2], b: [f64; 2]) -> ([f64; 2], f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l = dx.hypot(dy);
    if l < 1e-12 {
        ([0.0, 0.0], 0.0)
    } else {
        ([dx / l, dy / l], l)
    }
}

/// Distance along the ray `o + t d` to the first footprint edge it crosses beyond a
/// millimetre (edges through `o` itself are skipped that way).
fn first_hit(o: [f64; 2], d: [f64; 2], edges: &[([f64; 2], [f64; 2])]) -> Option<f64> {
    const EPS: f64 = 1e-3;
    let mut best: Option<f64> = None;
    for &(a, b) in edges {
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-12 {
            continue;
        }
        let w = [a[0] - o[0], a[1] - o[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        if t > EPS && (-1e-9..=1.0 + 1e-9).contains(&s) && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

/// Whether `a` repeats `b`: parallel (within about 3 degrees), `b`'s ends within
/// `tol` of `a`'s supporting line, and `a` covering at least 90 % of `b`.
fn duplicates(a: &Line2, b: &Line2, tol: f64) -> bool {
    let ((off_a, t_a), (off_b, t_b)) = (frame(a, b.a), frame(a, b.b));
    if !parallel(a, b) || off_a > tol || off_b > tol {
        return false;
    }
    let (lo, hi) = (t_a.min(t_b), t_a.max(t_b));
    let covered = hi.min(a.len()) - lo.max(0.0);
    covered >= 0.9 * (hi - lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_shape() -> Vec<Vec<Vec<[f64; 2]>>> {
        // 0..10 x 0..4 plus 0..4 x 4..10, counter-clockwise; concave corner at (4, 4).
        vec![vec![vec![
            [0.0, 0.0],
            [10.0, 0.0],
            [10.0, 4.0],
            [4.0, 4.0],
            [4.0, 10.0],
            [0.0, 10.0],
        ]]]
    }

    #[test]
    fn the_concave_corner_of_an_l_extends_both_edges_to_the_far_side() {
        let lines = concave_corner_lines(&l_shape(), &FootprintLineConfig::default());
        assert_eq!(lines.len(), 2, "{lines:?}");
        let ends: Vec<[f64; 2]> = lines.iter().map(|l| l.line.b).collect();
        assert!(ends
            .iter()
            .any(|e| (e[0] - 0.0).abs() < 1e-9 && (e[1] - 4.0).abs() < 1e-9));
        assert!(ends
            .iter()
            .any(|e| (e[0] - 4.0).abs() < 1e-9 && (e[1] - 0.0).abs() < 1e-9));
        assert!(lines
            .iter()
            .all(|l| l.line.a == [4.0, 4.0] && l.support == 0));
    }

    #[test]
    fn orientation_does_not_matter_and_a_rectangle_has_no_lines() {
        let mut cw = l_shape();
        cw[0][0].reverse();
        assert_eq!(
            concave_corner_lines(&cw, &FootprintLineConfig::default()).len(),
            2
        );
        let rect = vec![vec![vec![[0.0, 0.0], [5.0, 0.0], [5.0, 3.0], [0.0, 3.0]]]];
        assert!(concave_corner_lines(&rect, &FootprintLineConfig::default()).is_empty());
    }

    #[test]
    fn a_line_the_points_already_gave_is_not_offered_twice() {
        let existing = [RoofLine {
            line: Line2 {
                a: [4.1, -0.5],
                b: [4.1, 4.2],
            },
            support: 40,
            intersection: false,
        }];
        let lines = without_repeats(
            concave_corner_lines(&l_shape(), &FootprintLineConfig::default()),
            &existing,
            0.3,
        );
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!((lines[0].line.b[1] - 4.0).abs() < 1e-9);
        // A line covering only part of the extension does not stand for it.
        let short = [RoofLine {
            line: Line2 {
                a: [4.0, 0.0],
                b: [4.0, 2.5],
            },
            ..existing[0]
        }];
        let lines = without_repeats(
            concave_corner_lines(&l_shape(), &FootprintLineConfig::default()),
            &short,
            0.3,
        );
        assert_eq!(lines.len(), 2, "{lines:?}");
    }

    #[test]
    fn a_hole_s_corners_point_into_the_building() {
        // A square courtyard: its corners are concave for the building around it.
        let outer = vec![[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]];
        let hole = vec![[8.0, 8.0], [12.0, 8.0], [12.0, 12.0], [8.0, 12.0]];
        let lines = concave_corner_lines(&[vec![outer, hole]], &FootprintLineConfig::default());
        assert_eq!(lines.len(), 8, "{lines:?}");
        assert!(lines.iter().all(|l| (l.line.len() - 8.0).abs() < 1e-9));
    }

    fn step(a: [f64; 2], b: [f64; 2], intersection: bool) -> RoofLine {
        RoofLine {
            line: Line2 { a, b },
            support: 50,
            intersection,
        }
    }

    #[test]
    fn a_step_edge_beside_a_corner_extension_moves_onto_it_and_others_stay() {
        // The L's extension x = 4 from (4, 4) down to (4, 0); a step edge found 6 cm
        // off it and 1 degree rotated, a ridge as close, and a step 0.3 m away.
        let ext = concave_corner_lines(&l_shape(), &FootprintLineConfig::default());
        let mut lines = vec![
            step([3.94, 3.8], [3.98, 0.5], false),
            step([3.95, 3.8], [3.95, 0.5], true),
            step([3.7, 3.8], [3.7, 0.5], false),
        ];
        snap_onto(&mut lines, &ext, 0.15);
        let on_x4 = |l: &RoofLine| l.line.a[0] == 4.0 && l.line.b[0] == 4.0;
        assert!(on_x4(&lines[0]), "{:?}", lines[0]);
        // its span is kept
        assert_eq!((lines[0].line.a[1], lines[0].line.b[1]), (3.8, 0.5));
        assert_eq!(
            lines[1].line.a,
            [3.95, 3.8],
            "a plane intersection is not moved"
        );
        assert_eq!(
            lines[2].line.a,
            [3.7, 3.8],
            "a step 0.3 m off is another wall"
        );
    }
}
