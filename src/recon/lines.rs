//! Roof lines (stage 3): where neighbouring planes meet (ridges, hips, valleys) and
//! where they step (height jumps), in local 2D coordinates.
//!
//! Two planes are neighbours when enough k-nearest-neighbour links join their inliers.
//! The midpoints of those links trace their common boundary. When the planes'
//! intersection line runs along that boundary (median distance under
//! `max(0.5 m, 2 spacing)`) and the two planes agree in height there, the line is the
//! exact intersection (so the roofs meet without a wall), and the links lying farther
//! than that from it (a dormer's walls on the slope it sits on) still give step edges;
//! otherwise the midpoints give one or more step edges (sequential best-supported
//! straight lines, counting only the links that cross them, cut at gaps).
//! Step edges are snapped to the footprint's dominant directions when within the snap
//! angle (a robust snapping in place of the regularization QP; sloped planes were
//! already regularized so their intersections inherit the directions) and moved
//! through a footprint corner lying within `anchor_m` of them (collinearity). Each
//! line's extent is the span of its boundary midpoints.
//!
//! Where a plane borders ground evidence inside the footprint (an open yard or
//! passage), [`ground_lines`] finds the step edges between the two the same way: the
//! links join plane inliers and ground points (nearest two each way, within
//! `max(0.5 m, 2 spacing)`); ground points with few ground neighbours for the density
//! (under 30% of the expected count within 1 m) are strays and link to nothing, and an
//! edge needs support along about 1.5 m, so stray ground returns under a roof do not
//! cut it.

use geo::MultiPolygon;

use super::directions::snap_angle;
use super::planes::{Planes, RoofPlane, NONE};

/// A 2D segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line2 {
    pub a: [f64; 2],
    pub b: [f64; 2],
}

impl Line2 {
    /// Length in metres.
    pub fn len(&self) -> f64 {
        (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1])
    }
    /// Unit direction a -> b.
    pub fn dir(&self) -> [f64; 2] {
        let l = self.len().max(1e-12);
        [(self.b[0] - self.a[0]) / l, (self.b[1] - self.a[1]) / l]
    }
}

/// One roof line with its importance (boundary links supporting it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoofLine {
    pub line: Line2,
    pub support: usize,
    /// True for a plane intersection (ridge, hip, valley), false for a step edge.
    pub intersection: bool,
}

fn line_through(points: &[[f64; 2]], dir: [f64; 2], through: [f64; 2], extend: f64) -> Line2 {
    let mut lo = f64::MAX;
    let mut hi = f64::MIN;
    for p in points {
        let t = (p[0] - through[0]) * dir[0] + (p[1] - through[1]) * dir[1];
        lo = lo.min(t);
        hi = hi.max(t);
    }
    lo -= extend;
    hi += extend;
    Line2 {
        a: [through[0] + dir[0] * lo, through[1] + dir[1] * lo],
        b: [through[0] + dir[0] * hi, through[1] + dir[1] * hi],
    }
}

/// A link counts towards a step edge only when it crosses it at this sine or more
/// (15 degrees): beside a box dormer the links run a metre along its side walls, and
/// counted along the ridge they made a band holding more midpoints than either wall.
const MIN_CROSS_SIN: f64 = 0.258_819;

/// Step edges along a plane boundary: sequentially the straight line (in a dominant
/// or the principal direction) that carries the most midpoints, within 0.25 m, of
/// links crossing it, cut into runs at gaps over 1.5 m; a pair of planes can meet
/// along several edges.
///
/// `ends[k]` are the two linked points (on the first and on the second plane) whose
/// midpoint is `mids[k]`. The edge lies between the two sides' points, so its offset
/// is taken halfway between the inner quantiles of the two sides' link ends: a
/// midpoint median wanders by about spacing / sqrt(links), the gap between the sides'
/// inner points shrinks like spacing / links.
///
/// Only the links that cross a candidate line (`MIN_CROSS_SIN`) count for it and are
/// taken by it; those running along it stay for the lines they do cross (a dormer's
/// side walls across the band along its front). Every link in the band still helps
/// place the edge: its two ends lie on the two sides whichever way it runs.
fn step_lines(
    mids: &[[f64; 2]],
    ends: &[([f64; 2], [f64; 2])],
    directions: &[f64],
    anchors: &[[f64; 2]],
    cfg: &LineConfig,
) -> Vec<RoofLine> {
    const TOL: f64 = 0.25;
    const GAP: f64 = 1.5;
    let mut out = Vec::new();
    let mut left_ids: Vec<usize> = (0..mids.len()).collect();
    let snap = cfg.snap_angle_deg.to_radians();
    let crosses = |k: usize, d: [f64; 2]| {
        let (a, b) = ends[k];
        let v = [b[0] - a[0], b[1] - a[1]];
        (v[0] * d[1] - v[1] * d[0]).abs() >= MIN_CROSS_SIN * v[0].hypot(v[1])
    };
    for _ in 0..6 {
        if left_ids.len() < cfg.min_links {
            break;
        }
        let left = left_ids.iter().map(|&k| &mids[k]);
        let n = left_ids.len() as f64;
        let c = [
            left.clone().map(|m| m[0]).sum::<f64>() / n,
            left.clone().map(|m| m[1]).sum::<f64>() / n,
        ];
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for m in left {
            let (dx, dy) = (m[0] - c[0], m[1] - c[1]);
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
        let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut dirs: Vec<[f64; 2]> = vec![snap_dir([theta.cos(), theta.sin()], directions, snap)];
        for &d in directions {
            dirs.push([d.cos(), d.sin()]);
            dirs.push([-d.sin(), d.cos()]);
        }
        // Best (direction, offset): most midpoints within TOL.
        let mut best: Option<(usize, [f64; 2], f64)> = None;
        for d in &dirs {
            let nrm = [-d[1], d[0]];
            let mut offs: Vec<f64> = left_ids
                .iter()
                .filter(|&&k| crosses(k, *d))
                .map(|&k| mids[k][0] * nrm[0] + mids[k][1] * nrm[1])
                .collect();
            if offs.is_empty() {
                continue;
            }
            offs.sort_by(f64::total_cmp);
            let mut lo = 0;
            for hi in 0..offs.len() {
                while offs[hi] - offs[lo] > 2.0 * TOL {
                    lo += 1;
                }
                let count = hi - lo + 1;
                if best.is_none_or(|(b, _, _)| count > b) {
                    best = Some((count, *d, offs[(lo + hi) / 2]));
                }
            }
        }
        let Some((count, d, o)) = best else { break };
        if count < cfg.min_links {
            break;
        }
        let nrm = [-d[1], d[0]];
        let off_of = |m: &[f64; 2]| m[0] * nrm[0] + m[1] * nrm[1];
        let band_ids: Vec<usize> = left_ids
            .iter()
            .copied()
            .filter(|&k| (off_of(&mids[k]) - o).abs() <= TOL)
            .collect();
        let inl_ids: Vec<usize> = band_ids
            .iter()
            .copied()
            .filter(|&k| crosses(k, d))
            .collect();
        // `inl_ids` keeps `left_ids` order (ascending ids), so it can be searched.
        left_ids.retain(|k| inl_ids.binary_search(k).is_err());
        let inl: Vec<[f64; 2]> = inl_ids.iter().map(|&k| mids[k]).collect();
        let o = edge_offset(&band_ids, mids, ends, &off_of);
        // Runs along the line.
        let mut along: Vec<f64> = inl.iter().map(|m| m[0] * d[0] + m[1] * d[1]).collect();
        along.sort_by(f64::total_cmp);
        let mut runs: Vec<(f64, f64, usize)> = Vec::new();
        for t in along {
            match runs.last_mut() {
                Some(r) if t - r.1 <= GAP => {
                    r.1 = t;
                    r.2 += 1;
                }
                _ => runs.push((t, t, 1)),
            }
        }
        for (t0, t1, k) in runs {
            if k < cfg.min_links {
                continue;
            }
            let base = [nrm[0] * o, nrm[1] * o];
            let ends = [
                [base[0] + d[0] * t0, base[1] + d[1] * t0],
                [base[0] + d[0] * t1, base[1] + d[1] * t1],
            ];
            let mut through = base;
            // Collinearity: a footprint corner within `anchor_m` of the line, near its
            // span, is where the step starts; move the line through it.
            let mut anchor: Option<(f64, [f64; 2])> = None;
            for &v in anchors {
                let off = v[0] * nrm[0] + v[1] * nrm[1] - o;
                let (ds, _) = seg_dist(v, ends[0], ends[1]);
                if off.abs() < cfg.anchor_m
                    && ds < 1.0 + off.abs()
                    && anchor.is_none_or(|(b, _)| off.abs() < b)
                {
                    anchor = Some((off.abs(), v));
                }
            }
            if let Some((_, v)) = anchor {
                through = v;
            }
            let line = line_through(&ends, d, through, cfg.spacing_m);
            if line.len() >= cfg.min_length_m {
                out.push(RoofLine {
                    line,
                    support: k,
                    intersection: false,
                });
            }
        }
    }
    out
}

/// Offset of a step edge (along the normal `off_of` measures) from its links: the cut
/// between the two sides' link ends with the fewest ends on the wrong side, halfway
/// between the ends next to it; the median of the midpoints when that lies more than
/// 0.25 m from it (the sides do not separate).
///
/// Why not quantiles of each side: the nearest ends close in on the edge as the edge
/// gets longer (tens of links along a wall), a quantile of each side stays a fraction
/// of the point spacing inside it, and the 0.9 / 0.1 quantiles left tower edges on a
/// flat block 0.1 m off at 8 pts/m2.
fn edge_offset(
    ids: &[usize],
    mids: &[[f64; 2]],
    ends: &[([f64; 2], [f64; 2])],
    off_of: &dyn Fn(&[f64; 2]) -> f64,
) -> f64 {
    let mut mid_offs: Vec<f64> = ids.iter().map(|&k| off_of(&mids[k])).collect();
    mid_offs.sort_by(f64::total_cmp);
    let median = mid_offs[mid_offs.len() / 2];
    let first: Vec<f64> = ids.iter().map(|&k| off_of(&ends[k].0)).collect();
    let second: Vec<f64> = ids.iter().map(|&k| off_of(&ends[k].1)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (low, high) = if mean(&first) <= mean(&second) {
        (first, second)
    } else {
        (second, first)
    };
    let mut tagged: Vec<(f64, bool)> = low
        .iter()
        .map(|&o| (o, true))
        .chain(high.iter().map(|&o| (o, false)))
        .collect();
    tagged.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    // Cut before tagged[k]: the low side is tagged[..k].
    let (mut lows_before, mut highs_before) = (0usize, 0usize);
    let mut best: Option<(usize, f64)> = None;
    for k in 1..tagged.len() {
        if tagged[k - 1].1 {
            lows_before += 1;
        } else {
            highs_before += 1;
        }
        let wrong = highs_before + (low.len() - lows_before);
        if best.is_none_or(|(w, _)| wrong < w) {
            best = Some((wrong, 0.5 * (tagged[k - 1].0 + tagged[k].0)));
        }
    }
    match best {
        Some((_, cut)) if (cut - median).abs() <= 0.25 => cut,
        _ => median,
    }
}

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = (dx * dx + dy * dy).max(1e-12);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
    ((p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy), t)
}

fn snap_dir(dir: [f64; 2], directions: &[f64], snap: f64) -> [f64; 2] {
    match snap_angle(dir[1].atan2(dir[0]), directions, snap) {
        Some(c) => [c.cos(), c.sin()],
        None => dir,
    }
}

/// The intersection of two planes as a 2D line (point, unit direction), when they are
/// not parallel.
pub(super) fn intersection(pa: &RoofPlane, pb: &RoofPlane) -> Option<([f64; 2], [f64; 2])> {
    // za - zb = k + m . p
    let m = [pa.g[0] - pb.g[0], pa.g[1] - pb.g[1]];
    let k = pa.c[2]
        - pa.g[0] * pa.c[0]
        - pa.g[1] * pa.c[1]
        - (pb.c[2] - pb.g[0] * pb.c[0] - pb.g[1] * pb.c[1]);
    let mm = m[0] * m[0] + m[1] * m[1];
    if mm < 0.05 * 0.05 {
        return None;
    }
    let p0 = [-k * m[0] / mm, -k * m[1] / mm];
    let l = mm.sqrt();
    Some((p0, [-m[1] / l, m[0] / l]))
}

/// Settings of the line stage (made from [`super::Params`] by `from_params` in
/// `recon/mod.rs`, which scales `spacing_m` with the density).
#[derive(Debug, Clone, Copy)]
pub struct LineConfig {
    /// Fewest neighbour links between two planes (or a plane and the ground) that make
    /// a line, links.
    pub min_links: usize,
    /// Shortest line, m.
    pub min_length_m: f64,
    /// Step lines within this of a footprint direction snap to it, degrees.
    pub snap_angle_deg: f64,
    /// Mean point spacing of the roof evidence, m.
    pub spacing_m: f64,
    /// Height difference along a plane boundary that makes it a step edge, m.
    pub step_min_m: f64,
    /// At most this many lines, the best supported.
    pub max_lines: usize,
    /// Step edges pass through a footprint corner closer than this, m.
    pub anchor_m: f64,
    /// A yard edge closer than this to the footprint boundary at both ends and its
    /// middle cuts nothing, m: it would only bound a strip too narrow to be open.
    pub yard_clearance_m: f64,
}

/// The lines of stage 3: between planes, and between planes and the ground evidence.
#[derive(Debug, Clone, Default)]
pub struct RoofLines {
    /// Ridges, hips, valleys and steps between planes, ranked ([`detect`]).
    pub planes: Vec<RoofLine>,
    /// Yard edges: steps from a plane down to ground evidence inside the footprint
    /// ([`ground_lines`]), those hugging the footprint boundary left out; unranked.
    pub yard: Vec<RoofLine>,
}

impl RoofLines {
    /// The lines that cut the footprint: the plane lines alone, or with the yard
    /// edges ranked in among them.
    pub fn cutting(&self, with_yard: bool, max_lines: usize) -> Vec<RoofLine> {
        if with_yard {
            let mut all = self.planes.clone();
            all.extend_from_slice(&self.yard);
            ranked(all, max_lines)
        } else {
            self.planes.clone()
        }
    }
}

/// Stage 3: the plane lines ([`detect`]) and the yard edges ([`ground_lines`]) of
/// `footprint` (local coordinates), whose vertices are the `anchors`.
pub fn detect_with_yard(
    pts: &[[f64; 3]],
    pl: &Planes,
    ground: &[[f64; 3]],
    footprint: &MultiPolygon<f64>,
    anchors: &[[f64; 2]],
    directions: &[f64],
    cfg: &LineConfig,
) -> RoofLines {
    let planes = detect(pts, pl, cfg, directions, anchors);
    // A yard edge along the footprint boundary, closer than the narrowest believable
    // open region, only bounds a strip the selection's guard refuses (ground returns
    // along a misaligned footprint edge), so it cuts nothing.
    let hugs_boundary = |l: &Line2| {
        let mid = [(l.a[0] + l.b[0]) / 2.0, (l.a[1] + l.b[1]) / 2.0];
        [l.a, mid, l.b]
            .iter()
            .all(|&p| boundary_distance(footprint, p) < cfg.yard_clearance_m)
    };
    let yard = ground_lines(pts, pl, ground, cfg, directions, anchors)
        .into_iter()
        .filter(|l| !hugs_boundary(&l.line))
        .collect();
    RoofLines { planes, yard }
}

/// Distance from `p` to the nearest edge of the footprint's rings, m.
fn boundary_distance(fp: &MultiPolygon<f64>, p: [f64; 2]) -> f64 {
    fp.0.iter()
        .flat_map(|poly| std::iter::once(poly.exterior()).chain(poly.interiors()))
        .flat_map(|ring| ring.lines())
        .map(|l| seg_point_dist(p, [l.start.x, l.start.y], [l.end.x, l.end.y]))
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the segment `a`-`b`.
// Not `seg_dist`: its guard on degenerate segments differs (1e-12 against 1e-18 m2),
// which would move results; both belong in `geom::predicates`.
pub(super) fn seg_point_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = (dx * dx + dy * dy).max(1e-18);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Step edges between each plane and the ground evidence `ground` (local xyz) inside
/// the footprint, unranked (see [`ranked`]).
pub fn ground_lines(
    pts: &[[f64; 3]],
    pl: &Planes,
    ground: &[[f64; 3]],
    cfg: &LineConfig,
    directions: &[f64],
    anchors: &[[f64; 2]],
) -> Vec<RoofLine> {
    use rstar::{primitives::GeomWithData, RTree};
    const LINKS: usize = 2;
    const MIN_EDGE_M: f64 = 1.5;
    const STRAY_SHARE: f64 = 0.3;
    if ground.is_empty() {
        return Vec::new();
    }
    let reach = (2.0 * cfg.spacing_m).max(0.5);
    let inliers: Vec<usize> = (0..pts.len()).filter(|&i| pl.label[i] != NONE).collect();
    let xy = |p: &[f64; 3]| [p[0], p[1]];
    let roof_tree: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        inliers
            .iter()
            .map(|&i| GeomWithData::new(xy(&pts[i]), i))
            .collect(),
    );
    let all_ground: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        ground
            .iter()
            .enumerate()
            .map(|(i, p)| GeomWithData::new(xy(p), i))
            .collect(),
    );
    // Stray returns (a ground point with few ground neighbours within a metre, for
    // the density) trace no edge.
    let expected = std::f64::consts::PI / (cfg.spacing_m * cfg.spacing_m).max(1e-6);
    let min_near = ((STRAY_SHARE * expected).round() as usize).max(3);
    let ground_tree: RTree<GeomWithData<[f64; 2], usize>> = RTree::bulk_load(
        ground
            .iter()
            .enumerate()
            .filter(|(_, p)| all_ground.locate_within_distance(xy(p), 1.0).count() > min_near)
            .map(|(i, p)| GeomWithData::new(xy(p), i))
            .collect(),
    );
    // The nearest `LINKS` items within reach, by distance then index.
    let nearest = |tree: &RTree<GeomWithData<[f64; 2], usize>>, q: [f64; 2]| -> Vec<usize> {
        let mut near: Vec<(f64, usize)> = tree
            .locate_within_distance(q, reach * reach)
            .map(|g| {
                let p = g.geom();
                ((p[0] - q[0]).hypot(p[1] - q[1]), g.data)
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        near.into_iter().take(LINKS).map(|(_, i)| i).collect()
    };
    // (roof point, ground point) links per plane.
    let mut links: std::collections::BTreeMap<usize, Vec<(usize, usize)>> =
        std::collections::BTreeMap::new();
    let mut kept: Vec<usize> = ground_tree.iter().map(|g| g.data).collect();
    kept.sort_unstable();
    for g in kept {
        for i in nearest(&roof_tree, xy(&ground[g])) {
            links.entry(pl.label[i]).or_default().push((i, g));
        }
    }
    for &i in &inliers {
        for g in nearest(&ground_tree, xy(&pts[i])) {
            links.entry(pl.label[i]).or_default().push((i, g));
        }
    }
    let edge_cfg = LineConfig {
        // About four links per point spacing along an edge (two each way).
        min_links: cfg
            .min_links
            .max((2.0 * MIN_EDGE_M / cfg.spacing_m.max(1e-3)).round() as usize),
        ..*cfg
    };
    let mut out = Vec::new();
    for pairs in links.values_mut() {
        pairs.sort_unstable();
        pairs.dedup();
        if pairs.len() < edge_cfg.min_links {
            continue;
        }
        let ends: Vec<([f64; 2], [f64; 2])> = pairs
            .iter()
            .map(|&(i, g)| (xy(&pts[i]), xy(&ground[g])))
            .collect();
        let mids: Vec<[f64; 2]> = ends
            .iter()
            .map(|(a, b)| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])
            .collect();
        out.extend(step_lines(&mids, &ends, directions, anchors, &edge_cfg));
    }
    out
}

/// Lines between neighbouring planes, most supported first.
pub fn detect(
    pts: &[[f64; 3]],
    pl: &Planes,
    cfg: &LineConfig,
    directions: &[f64],
    anchors: &[[f64; 2]],
) -> Vec<RoofLine> {
    let mut out = Vec::new();
    // All links between different planes, by pair, in one pass.
    let mut links: std::collections::BTreeMap<(usize, usize), Vec<(usize, usize)>> =
        std::collections::BTreeMap::new();
    for (i, ns) in pl.neighbours.iter().enumerate() {
        let a = pl.label[i];
        if a == NONE {
            continue;
        }
        for &j in ns {
            let b = pl.label[j];
            if b != NONE && b != a {
                links.entry((a.min(b), a.max(b))).or_default().push((i, j));
            }
        }
    }
    for ((a, b), pairs) in &links {
        let (a, b) = (*a, *b);
        if pairs.len() < cfg.min_links {
            continue;
        }
        let (pa, pb) = (&pl.planes[a], &pl.planes[b]);
        let mut mids: Vec<[f64; 2]> = Vec::new();
        let mut ends: Vec<([f64; 2], [f64; 2])> = Vec::new();
        let mut gaps: Vec<f64> = Vec::new();
        for &(i, j) in pairs {
            let m = [(pts[i][0] + pts[j][0]) / 2.0, (pts[i][1] + pts[j][1]) / 2.0];
            mids.push(m);
            // Plane a's point first.
            let (pi, pj) = ([pts[i][0], pts[i][1]], [pts[j][0], pts[j][1]]);
            ends.push(if pl.label[i] == a { (pi, pj) } else { (pj, pi) });
            gaps.push((pa.z(m[0], m[1]) - pb.z(m[0], m[1])).abs());
        }
        if mids.len() < cfg.min_links {
            continue;
        }
        gaps.sort_by(f64::total_cmp);
        let gap = gaps[gaps.len() / 2];
        let near = (2.0 * cfg.spacing_m).max(0.5);
        let mut chosen = None;
        if gap < cfg.step_min_m {
            if let Some((p0, d)) = intersection(pa, pb) {
                let ds: Vec<f64> = mids
                    .iter()
                    .map(|m| ((m[0] - p0[0]) * d[1] - (m[1] - p0[1]) * d[0]).abs())
                    .collect();
                let mut sorted = ds.clone();
                sorted.sort_by(f64::total_cmp);
                if sorted[sorted.len() / 2] < near {
                    chosen = Some(RoofLine {
                        line: line_through(&mids, d, p0, cfg.spacing_m),
                        support: mids.len(),
                        intersection: true,
                    });
                    // The links the intersection leaves unexplained (a dormer's
                    // front and side walls against the slope it sits on) can
                    // still trace step edges.
                    let far: Vec<usize> = (0..mids.len()).filter(|&k| ds[k] >= near).collect();
                    if far.len() >= cfg.min_links {
                        let far_mids: Vec<[f64; 2]> = far.iter().map(|&k| mids[k]).collect();
                        let far_ends: Vec<([f64; 2], [f64; 2])> =
                            far.iter().map(|&k| ends[k]).collect();
                        out.extend(step_lines(&far_mids, &far_ends, directions, anchors, cfg));
                    }
                }
            }
        }
        if chosen.is_none() {
            out.extend(step_lines(&mids, &ends, directions, anchors, cfg));
        }
        if let Some(l) = chosen {
            if l.line.len() >= cfg.min_length_m {
                out.push(l);
            }
        }
    }
    ranked(out, cfg.max_lines)
}

/// The `max` best supported lines, most supported (then longest) first.
pub fn ranked(mut lines: Vec<RoofLine>, max: usize) -> Vec<RoofLine> {
    lines.sort_by(|x, y| {
        y.support
            .cmp(&x.support)
            .then(y.line.len().total_cmp(&x.line.len()))
    });
    lines.truncate(max);
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn step_edge_offset_lies_between_the_two_sides_points() {
        // Points at about 8 per m2 on both sides of a step at y = 2.85; links join
        // each upper point to its nearest lower points.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let pts: Vec<[f64; 2]> = (0..160)
            .map(|_| [rng.random::<f64>() * 10.0, 1.85 + rng.random::<f64>() * 2.0])
            .collect();
        let (up, down): (Vec<[f64; 2]>, Vec<[f64; 2]>) = pts.iter().partition(|p| p[1] >= 2.85);
        let mut mids = Vec::new();
        let mut ends = Vec::new();
        // Links both ways, as a k-nearest-neighbour graph has them: every point within
        // 0.6 m of the step to its two nearest points on the other side.
        for (from, to, upper_first) in [(&up, &down, true), (&down, &up, false)] {
            for u in from.iter().filter(|p| (p[1] - 2.85).abs() < 0.6) {
                let mut near: Vec<&[f64; 2]> = to.iter().collect();
                near.sort_by(|a, b| {
                    let d = |p: &[f64; 2]| (p[0] - u[0]).hypot(p[1] - u[1]);
                    d(a).total_cmp(&d(b))
                });
                for d in near.into_iter().take(2) {
                    mids.push([(u[0] + d[0]) / 2.0, (u[1] + d[1]) / 2.0]);
                    ends.push(if upper_first { (*u, *d) } else { (*d, *u) });
                }
            }
        }
        let ids: Vec<usize> = (0..mids.len()).collect();
        let off_of = |m: &[f64; 2]| m[1];
        let o = edge_offset(&ids, &mids, &ends, &off_of);
        assert!((o - 2.85).abs() < 0.02, "{o}");
    }

    #[test]
    fn step_edge_offset_sits_between_the_nearest_ends_when_one_side_reaches_far() {
        // 40 links along a step at y = 0: the low side's ends spread up to 0.9 m out
        // (long links), the high side's within 6.5 cm. Quantiles of each side (0.9 of
        // the low, 0.1 of the high) put the edge 5 cm low; the nearest ends do not.
        let (mut mids, mut ends) = (Vec::new(), Vec::new());
        for k in 0..40 {
            let x = 0.25 * k as f64;
            let low = [x, -0.005 - 0.1 * (k % 10) as f64];
            let high = [x, 0.005 + 0.02 * (k % 4) as f64];
            mids.push([x, 0.5 * (low[1] + high[1])]);
            ends.push((low, high));
        }
        let ids: Vec<usize> = (0..mids.len()).collect();
        let o = edge_offset(&ids, &mids, &ends, &|m: &[f64; 2]| m[1]);
        assert!(o.abs() < 0.01, "{o}");
    }
}
