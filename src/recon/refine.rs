//! Cells whose own points disagree with their roof (between selection and solid):
//! where a cell holds a group of points that plane detection gave to another plane
//! and that lie far off the plane the cell took, the cell straddles two wings (a
//! junction line ran short or rotated, or no line was found at a low annex). Each such
//! cell gets the line that best separates its two groups of points, in a footprint
//! direction (or along the two planes' intersection), and the arrangement and the
//! selection run again with those lines. The new labelling is kept only when it
//! costs less under the selection's own objective (capped residuals plus boundary
//! length), so a cut that does not pay for itself changes nothing.

use super::arrangement::PlanarGraph;
use super::lines::{intersection, Line2, RoofLine};
use super::planes::{Planes, RoofPlane, NONE};
use super::select::cell_adjacency;

/// Settings of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineConfig {
    /// A point is off its cell's roof beyond this, m (twice the plane distance).
    pub off_m: f64,
    /// A point lies on its own plane within this, m (the plane distance).
    pub on_m: f64,
    /// Fewest disagreeing points for a split, and their least share of the cell.
    pub min_points: usize,
    pub min_share: f64,
    /// A separating line may misplace at most this share of the two groups.
    pub max_error_share: f64,
}

impl RefineConfig {
    /// From the plane distance and the lower bound of a plane's support.
    pub fn from_params(params: &super::Params) -> Self {
        RefineConfig {
            off_m: 2.0 * params.plane_epsilon_m,
            on_m: params.plane_epsilon_m,
            min_points: (params.plane_min_points / 2).max(5),
            min_share: 0.05,
            max_error_share: 0.1,
        }
    }
}

/// Lines splitting the cells whose points (`cells_pts`) disagree with their label
/// (`labels[c]`, `None` for no roof: never split), in local coordinates.
/// `directions` are the footprint's dominant directions (radians).
pub fn split_lines(
    pl: &Planes,
    pts: &[[f64; 3]],
    cells_pts: &[Vec<usize>],
    labels: &[Option<usize>],
    directions: &[f64],
    cfg: &RefineConfig,
) -> Vec<RoofLine> {
    let mut out = Vec::new();
    for (c, ids) in cells_pts.iter().enumerate() {
        let Some(l) = labels[c] else { continue };
        let own = &pl.planes[l];
        // Points of another plane, well off this cell's roof, by plane.
        let mut others: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        let mut agreeing: Vec<usize> = Vec::new();
        for &i in ids {
            let p = pts[i];
            let r_own = (p[2] - own.z(p[0], p[1])).abs();
            if r_own < cfg.on_m {
                agreeing.push(i);
                continue;
            }
            let m = pl.label[i];
            if m == NONE || m == l || r_own < cfg.off_m {
                continue;
            }
            if (p[2] - pl.planes[m].z(p[0], p[1])).abs() < cfg.on_m {
                others.entry(m).or_default().push(i);
            }
        }
        let Some((&m, group)) = others
            .iter()
            .max_by(|a, b| a.1.len().cmp(&b.1.len()).then(b.0.cmp(a.0)))
        else {
            continue;
        };
        let needed = (cfg.min_points as f64).max(cfg.min_share * ids.len() as f64);
        if (group.len() as f64) < needed || agreeing.len() < cfg.min_points {
            continue;
        }
        let xy = |i: &usize| [pts[*i][0], pts[*i][1]];
        let a: Vec<[f64; 2]> = agreeing.iter().map(xy).collect();
        let b: Vec<[f64; 2]> = group.iter().map(xy).collect();
        let mut dirs: Vec<[f64; 2]> = Vec::new();
        for &d in directions {
            dirs.push([d.cos(), d.sin()]);
            dirs.push([-d.sin(), d.cos()]);
        }
        if let Some((_, d)) = intersection(&pl.planes[l], &pl.planes[m]) {
            dirs.push(d);
        }
        if let Some(line) = best_separator(&a, &b, &dirs, cfg.max_error_share) {
            out.push(RoofLine {
                line,
                support: group.len(),
                intersection: false,
            });
        }
    }
    out
}

/// The line in one of `dirs` that separates `a` from `b` with the fewest points on
/// the wrong side (at most `max_error_share` of all), halfway between the two sides'
/// nearest points; it spans both groups along the direction.
fn best_separator(
    a: &[[f64; 2]],
    b: &[[f64; 2]],
    dirs: &[[f64; 2]],
    max_error_share: f64,
) -> Option<Line2> {
    let total = a.len() + b.len();
    let mut best: Option<(usize, Line2)> = None;
    for d in dirs {
        let nrm = [-d[1], d[0]];
        let off = |p: &[f64; 2]| p[0] * nrm[0] + p[1] * nrm[1];
        let along = |p: &[f64; 2]| p[0] * d[0] + p[1] * d[1];
        // Every point tagged with its side, by offset: the best threshold is a cut of
        // this order with a's on one side and b's on the other.
        let mut tagged: Vec<(f64, bool)> = a
            .iter()
            .map(|p| (off(p), true))
            .chain(b.iter().map(|p| (off(p), false)))
            .collect();
        tagged.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (na, nb) = (a.len(), b.len());
        // a below the cut and b above, or the reverse.
        let (mut a_below, mut b_below) = (0usize, 0usize);
        for k in 0..=tagged.len() {
            if k > 0 {
                if tagged[k - 1].1 {
                    a_below += 1;
                } else {
                    b_below += 1;
                }
            }
            if k == 0 || k == tagged.len() {
                continue;
            }
            let errs_ab = (na - a_below) + b_below;
            let errs_ba = a_below + (nb - b_below);
            let errs = errs_ab.min(errs_ba);
            if best.as_ref().is_some_and(|(e, _)| *e <= errs) {
                continue;
            }
            let t = 0.5 * (tagged[k - 1].0 + tagged[k].0);
            let (lo, hi) = a
                .iter()
                .chain(b.iter())
                .map(along)
                .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let base = [nrm[0] * t, nrm[1] * t];
            let line = Line2 {
                a: [base[0] + d[0] * (lo - 0.5), base[1] + d[1] * (lo - 0.5)],
                b: [base[0] + d[0] * (hi + 0.5), base[1] + d[1] * (hi + 0.5)],
            };
            best = Some((errs, line));
        }
    }
    best.filter(|(e, _)| (*e as f64) <= max_error_share * total as f64)
        .map(|(_, l)| l)
}

/// The selection's objective for a labelling: capped residuals of each cell's points
/// to its plane (the cap per point for no roof) plus `lambda` per metre of boundary
/// between different labels. Ground evidence is left out: both labellings compared
/// see the same.
pub fn labelling_cost(
    graph: &PlanarGraph,
    planes: &[RoofPlane],
    pts: &[[f64; 3]],
    cells_pts: &[Vec<usize>],
    labels: &[Option<usize>],
    cap: f64,
    lambda: f64,
) -> f64 {
    let data: f64 = cells_pts
        .iter()
        .zip(labels)
        .map(|(ids, l)| match l {
            Some(l) => ids
                .iter()
                .map(|&i| {
                    (pts[i][2] - planes[*l].z(pts[i][0], pts[i][1]))
                        .abs()
                        .min(cap)
                })
                .sum::<f64>(),
            None => cap * ids.len() as f64,
        })
        .sum();
    let boundary: f64 = cell_adjacency(graph)
        .into_iter()
        .filter(|(a, b, _)| labels[*a] != labels[*b])
        .map(|(_, _, len)| len)
        .sum();
    data + lambda * boundary
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_groups_side_by_side_are_split_between_them() {
        let a: Vec<[f64; 2]> = (0..40)
            .map(|k| [(k % 8) as f64 * 0.5, (k / 8) as f64 * 0.5])
            .collect();
        let b: Vec<[f64; 2]> = a.iter().map(|p| [p[0] + 4.2, p[1]]).collect();
        let dirs = [[1.0, 0.0], [0.0, 1.0]];
        let line = best_separator(&a, &b, &dirs, 0.1).expect("a separator");
        // Vertical, halfway between x = 3.5 and x = 4.2.
        assert!(
            (line.a[0] - 3.85).abs() < 1e-9 && (line.b[0] - 3.85).abs() < 1e-9,
            "{line:?}"
        );
    }

    #[test]
    fn mixed_groups_have_no_separator() {
        let a: Vec<[f64; 2]> = (0..40).map(|k| [(k % 8) as f64, (k / 8) as f64]).collect();
        let b: Vec<[f64; 2]> = a.iter().map(|p| [p[0] + 0.5, p[1] + 0.5]).collect();
        let dirs = [[1.0, 0.0], [0.0, 1.0]];
        assert!(best_separator(&a, &b, &dirs, 0.1).is_none());
    }
}
