//! The outline of one region: an occupancy raster closed at the point spacing, its
//! contour (marching squares, the `contour` crate), and the contour regularised into
//! straight, snapped edges moved out to the eaves.

use contour::ContourBuilder;
use geo::{
    orient::Direction, Area, Coord, LineString, MultiPolygon, Orient, Polygon, SimplifyIdx,
    Validation,
};

/// Squared distances (in cells) from every cell of a `nx` x `ny` grid to the nearest
/// cell where `seed` holds; `f64::INFINITY` without any. The exact Euclidean distance
/// transform of Felzenszwalb & Huttenlocher (2012), a lower envelope of parabolas per
/// row and then per column, linear in the number of cells.
fn distance_transform(seed: &[bool], nx: usize, ny: usize) -> Vec<f64> {
    let mut d: Vec<f64> = seed
        .iter()
        .map(|&s| if s { 0.0 } else { f64::INFINITY })
        .collect();
    let mut line = Vec::new();
    let mut out = Vec::new();
    for j in 0..ny {
        line.clear();
        line.extend_from_slice(&d[j * nx..(j + 1) * nx]);
        envelope(&line, &mut out);
        d[j * nx..(j + 1) * nx].copy_from_slice(&out);
    }
    for i in 0..nx {
        line.clear();
        line.extend((0..ny).map(|j| d[j * nx + i]));
        envelope(&line, &mut out);
        for (j, v) in out.iter().enumerate() {
            d[j * nx + i] = *v;
        }
    }
    d
}

/// One dimension of [`distance_transform`]: `out[p] = min_q (p - q)^2 + f[q]`.
fn envelope(f: &[f64], out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, f64::INFINITY);
    let finite: Vec<usize> = (0..n).filter(|&q| f[q].is_finite()).collect();
    if finite.is_empty() {
        return;
    }
    // Parabola apexes (v) and the boundaries between them (z).
    let mut v: Vec<usize> = Vec::with_capacity(finite.len());
    let mut z: Vec<f64> = Vec::with_capacity(finite.len() + 1);
    let meet = |q: usize, r: usize| {
        let (qf, rf) = (q as f64, r as f64);
        ((f[q] + qf * qf) - (f[r] + rf * rf)) / (2.0 * (qf - rf))
    };
    for &q in &finite {
        while let Some(&r) = v.last() {
            let s = meet(q, r);
            if v.len() > 1 && s <= z[z.len() - 1] {
                v.pop();
                z.pop();
            } else {
                v.push(q);
                z.push(s);
                break;
            }
        }
        if v.is_empty() {
            v.push(q);
        }
    }
    let mut k = 0;
    for (p, o) in out.iter_mut().enumerate() {
        let pf = p as f64;
        while k < z.len() && z[k] < pf {
            k += 1;
        }
        let q = v[k];
        let dq = pf - q as f64;
        *o = dq * dq + f[q];
    }
}

/// The raw outline of a set of points: cells of `cell_m` holding a point, closed (a
/// dilation then an erosion) with a disc of `radius_m`, so that the gaps between
/// neighbouring returns fill while bays wider than the disc stay open: the raster
/// form of an alpha shape at that radius. Its contour follows the outermost points.
/// Exterior rings counter-clockwise, holes clockwise.
pub(crate) fn raw_outline(xy: &[[f64; 2]], cell_m: f64, radius_m: f64) -> MultiPolygon<f64> {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for &[x, y] in xy {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    if xy.is_empty() {
        return MultiPolygon(Vec::new());
    }
    let pad = radius_m + 2.0 * cell_m;
    let (x0, y0) = (x0 - pad, y0 - pad);
    let nx = ((x1 + pad - x0) / cell_m).ceil() as usize + 1;
    let ny = ((y1 + pad - y0) / cell_m).ceil() as usize + 1;
    let mut seed = vec![false; nx * ny];
    for &[x, y] in xy {
        let i = (((x - x0) / cell_m) as usize).min(nx - 1);
        let j = (((y - y0) / cell_m) as usize).min(ny - 1);
        seed[j * nx + i] = true;
    }
    let r2 = (radius_m / cell_m).powi(2);
    let dilated: Vec<bool> = distance_transform(&seed, nx, ny)
        .into_iter()
        .map(|d| d <= r2)
        .collect();
    let outside: Vec<bool> = dilated.iter().map(|&d| !d).collect();
    let values: Vec<f64> = distance_transform(&outside, nx, ny)
        .into_iter()
        .map(|d| if d > r2 { 1.0 } else { 0.0 })
        .collect();
    let builder = ContourBuilder::new(nx, ny, true)
        .x_origin(x0)
        .y_origin(y0)
        .x_step(cell_m)
        .y_step(cell_m);
    match builder.contours(&values, &[0.5]) {
        Ok(mut c) if !c.is_empty() => c.swap_remove(0).into_inner().0.orient(Direction::Default),
        _ => MultiPolygon(Vec::new()),
    }
}

/// How a ring is regularised.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Regularize {
    /// Douglas-Peucker tolerance that splits the raw ring into segments, metres.
    pub simplify_m: f64,
    /// Segments within this angle of a dominant direction (or its normal) take it, rad.
    pub snap_rad: f64,
    /// How far every edge moves outward (away from the building), metres.
    pub outward_m: f64,
    /// Points within this distance of a segment's ends stay out of its fit, metres:
    /// the raster rounds corners.
    pub trim_m: f64,
}

/// The dominant direction of a polygon, radians in [-pi/4, pi/4): the mean of its
/// simplified edge directions modulo 90 degrees, weighted by length (angles taken
/// four times, so that an edge and its normal agree). Long walls decide it, as in
/// seed 004's orthogonal refinement.
pub(crate) fn dominant_direction(p: &Polygon<f64>, simplify_m: f64) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    for ring in std::iter::once(p.exterior()).chain(p.interiors()) {
        let idx = ring.simplify_idx(simplify_m);
        for w in idx.windows(2) {
            let (a, b) = (ring.0[w[0]], ring.0[w[1]]);
            let (dx, dy) = (b.x - a.x, b.y - a.y);
            let l = dx.hypot(dy);
            let t = 4.0 * dy.atan2(dx);
            c += l * t.cos();
            s += l * t.sin();
        }
    }
    s.atan2(c) / 4.0
}

/// A fitted line: unit direction `d`, and `n . p = c` with `n = (d.y, -d.x)`, the right
/// normal, which points away from the building for an exterior ring counter-clockwise
/// and a hole clockwise.
#[derive(Debug, Clone)]
struct Line {
    d: Coord<f64>,
    c: f64,
    /// Whether the direction is a snapped dominant one (fixed in refits).
    snapped: bool,
    /// The raw points the line was fitted to.
    pts: Vec<Coord<f64>>,
    /// The raw point where the segment starts (the junction with the previous one).
    start: Coord<f64>,
    /// Length of the traced boundary the line stands for, metres.
    span: f64,
}

fn normal(d: Coord<f64>) -> Coord<f64> {
    Coord { x: d.y, y: -d.x }
}

fn dot(a: Coord<f64>, b: Coord<f64>) -> f64 {
    a.x * b.x + a.y * b.y
}

/// Least-squares line through `pts`: with a fixed direction the offset is the mean
/// projection on the normal; otherwise the principal axis (total least squares),
/// oriented along `along`.
fn fit(pts: &[Coord<f64>], fixed: Option<Coord<f64>>, along: Coord<f64>) -> (Coord<f64>, f64) {
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.x).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.y).sum::<f64>() / n;
    let d = fixed.unwrap_or_else(|| {
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in pts {
            let (dx, dy) = (p.x - mx, p.y - my);
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
        let t = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let d = Coord {
            x: t.cos(),
            y: t.sin(),
        };
        if dot(d, along) < 0.0 {
            Coord { x: -d.x, y: -d.y }
        } else {
            d
        }
    });
    (d, dot(normal(d), Coord { x: mx, y: my }))
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI
}

/// The snapped direction for an edge of angle `a`: the dominant direction `theta` plus
/// the multiple of 90 degrees nearest to `a`, if within `tol`.
fn snap(a: f64, theta: f64, tol: f64) -> Option<Coord<f64>> {
    let q = std::f64::consts::FRAC_PI_2;
    let k = ((a - theta) / q).round();
    let s = theta + k * q;
    (wrap(a - s).abs() <= tol).then(|| Coord {
        x: s.cos(),
        y: s.sin(),
    })
}

fn refit(l: &mut Line) {
    let along = l.d;
    let (d, c) = fit(&l.pts, l.snapped.then_some(l.d), along);
    l.d = d;
    l.c = c;
}

/// The ring `raw` (closed, building on its left) as straight edges: split by
/// Douglas-Peucker, one least-squares line per segment (seed 001's outline refinement),
/// directions within `snap_rad` of `theta` or its normal snapped to it and parallel
/// neighbours at about the same offset merged (seed 004's orthogonality and
/// parallelism), short free chamfers dropped, every line moved out by `outward_m`, and
/// the vertices where consecutive lines meet, or a perpendicular step where they are
/// parallel. `None` when the result is not a simple ring of about the same area, so
/// that the caller keeps the raw ring.
pub(crate) fn regularize_ring(
    raw: &LineString<f64>,
    theta: f64,
    p: &Regularize,
) -> Option<LineString<f64>> {
    let pts = &raw.0;
    if pts.len() < 4 {
        return None;
    }
    let n = pts.len() - 1;
    let idx = raw.simplify_idx(p.simplify_m);
    if idx.len() < 4 {
        return None;
    }
    let mut lines: Vec<Line> = Vec::new();
    for w in idx.windows(2) {
        let (a, b) = (pts[w[0]], pts[w[1]]);
        let e = Coord {
            x: b.x - a.x,
            y: b.y - a.y,
        };
        let len = e.x.hypot(e.y);
        if len == 0.0 {
            continue;
        }
        let u = Coord {
            x: e.x / len,
            y: e.y / len,
        };
        let seg: Vec<Coord<f64>> = (w[0]..=w[1]).map(|k| pts[k % n]).collect();
        let trim = p.trim_m.min(len / 4.0);
        let inner: Vec<Coord<f64>> = seg
            .iter()
            .copied()
            .filter(|q| {
                let t = dot(
                    Coord {
                        x: q.x - a.x,
                        y: q.y - a.y,
                    },
                    u,
                );
                t >= trim && t <= len - trim
            })
            .collect();
        let use_pts = if inner.len() >= 2 { inner } else { seg };
        let fixed = snap(e.y.atan2(e.x), theta, p.snap_rad);
        let (d, c) = fit(&use_pts, fixed, u);
        lines.push(Line {
            d,
            c,
            snapped: fixed.is_some(),
            pts: use_pts,
            start: a,
            span: len,
        });
    }
    merge_and_prune(&mut lines, p);
    if lines.len() < 3 {
        return None;
    }
    let m = lines.len();
    let mut ring: Vec<Coord<f64>> = Vec::with_capacity(2 * m + 1);
    for k in 0..m {
        let a = &lines[k];
        let b = &lines[(k + 1) % m];
        let (ca, cb) = (a.c + p.outward_m, b.c + p.outward_m);
        let (na, nb) = (normal(a.d), normal(b.d));
        let det = na.x * nb.y - na.y * nb.x;
        let j = b.start;
        let corner = (det.abs() > 0.17).then(|| Coord {
            x: (ca * nb.y - cb * na.y) / det,
            y: (na.x * cb - nb.x * ca) / det,
        });
        match corner {
            Some(x) if (x.x - j.x).hypot(x.y - j.y) <= 3.0 * p.simplify_m + p.outward_m => {
                ring.push(x)
            }
            _ => {
                // A step between parallel lines: the junction's feet on both.
                for (nn, cc) in [(na, ca), (nb, cb)] {
                    let t = dot(nn, j) - cc;
                    ring.push(Coord {
                        x: j.x - t * nn.x,
                        y: j.y - t * nn.y,
                    });
                }
            }
        }
    }
    ring.dedup_by(|a, b| (a.x - b.x).hypot(a.y - b.y) < 1e-6);
    let first = *ring.first()?;
    ring.push(first);
    let out = LineString(ring);
    let raw_area = Polygon::new(raw.clone(), vec![]).signed_area();
    let poly = Polygon::new(out.clone(), vec![]);
    let area = poly.signed_area();
    let same_sense = area * raw_area > 0.0;
    let close = (area.abs() - raw_area.abs()).abs() <= 0.35 * raw_area.abs() + 2.0;
    (same_sense && close && poly.is_valid()).then_some(out)
}

/// Merges neighbouring lines that are parallel and within half the simplification
/// tolerance of each other (refitting them as one), and drops the shortest line while
/// one is shorter than twice the tolerance (a chamfer the raster cut at a corner, or a
/// wiggle of the traced boundary): its neighbours then meet at a corner, or at a step
/// where they are parallel. Until nothing changes, and never below four lines.
fn merge_and_prune(lines: &mut Vec<Line>, p: &Regularize) {
    let parallel = |a: &Line, b: &Line| dot(a.d, b.d) > (2f64.to_radians()).cos();
    while lines.len() > 4 {
        let m = lines.len();
        let merge = (0..m).find(|&k| {
            let (a, b) = (&lines[k], &lines[(k + 1) % m]);
            parallel(a, b) && (a.c - b.c).abs() < 0.5 * p.simplify_m
        });
        if let Some(k) = merge {
            let next = (k + 1) % m;
            let b = lines[next].clone();
            let a = &mut lines[k];
            a.pts.extend_from_slice(&b.pts);
            a.span = a.span.max(span(&a.pts, a.d) + 2.0 * p.trim_m);
            if !a.snapped && b.snapped {
                a.d = b.d;
                a.snapped = true;
            }
            refit(a);
            lines.remove(next);
            continue;
        }
        let shortest = (0..m)
            .filter(|&k| lines[k].span < 2.0 * p.simplify_m)
            .min_by(|&a, &b| lines[a].span.total_cmp(&lines[b].span));
        let Some(k) = shortest else {
            return;
        };
        let start = lines[k].start;
        lines.remove(k);
        let k2 = if k < lines.len() { k } else { 0 };
        lines[k2].start = midpoint(start, lines[k2].start);
    }
}

/// The extent of `pts` along `d`.
fn span(pts: &[Coord<f64>], d: Coord<f64>) -> f64 {
    let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &q| {
        let t = dot(q, d);
        (lo.min(t), hi.max(t))
    });
    (hi - lo).max(0.0)
}

/// The junction of two lines when a chamfer between them goes: the midpoint of the
/// chamfer's ends, near where the corner was.
fn midpoint(a: Coord<f64>, b: Coord<f64>) -> Coord<f64> {
    Coord {
        x: 0.5 * (a.x + b.x),
        y: 0.5 * (a.y + b.y),
    }
}

/// The ring `raw` simplified (Douglas-Peucker) and kept only when still a simple ring:
/// the fallback when [`regularize_ring`] fails.
pub(crate) fn simplified_ring(raw: &LineString<f64>, simplify_m: f64) -> LineString<f64> {
    let idx = raw.simplify_idx(simplify_m);
    let s = LineString(idx.iter().map(|&k| raw.0[k]).collect());
    if s.0.len() >= 4 && Polygon::new(s.clone(), vec![]).is_valid() {
        s
    } else {
        raw.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_is_exact() {
        let (nx, ny) = (7, 5);
        let mut seed = vec![false; nx * ny];
        seed[2 * nx + 3] = true;
        let d = distance_transform(&seed, nx, ny);
        for j in 0..ny {
            for i in 0..nx {
                let e = (i as f64 - 3.0).powi(2) + (j as f64 - 2.0).powi(2);
                assert_eq!(d[j * nx + i], e);
            }
        }
    }
}
