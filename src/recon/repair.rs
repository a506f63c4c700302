//! Label repair (stage 6): the cells the LoD2.2 solid is built from, and the
//! relabelling that makes it valid.
//!
//! The selection's labels are extruded ([`super::solid::extrude`]) and validated
//! ([`crate::geom::validate`]); at a failure the smallest cell touching the fault
//! takes the plane of the neighbour it shares the longest boundary with, and the
//! solid is tried again, at most [`MAX_REPAIRS`] times, each cell at most once. When
//! the selection left cells without roof, only the roofed cells are extruded
//! ([`roofed_part`]), provided they form one edge-connected part (one shell).
//!
//! Input: the arrangement, the selection (a plane or none per cell), the planes and
//! the ground, in local coordinates (metres). Output: the solid or the first failure
//! as text (`lod2.2: ...`). No parameters: the repair count is a constant.

use std::collections::{BTreeMap, BTreeSet};

use super::arrangement::PlanarGraph;
use super::lines::seg_point_dist;
use super::planes::RoofPlane;
use super::select::cell_adjacency;
use super::solid::{self, LocalGround, SolidError};
use crate::geom::{validate::validate, Solid};

/// Relabelling attempts after a failed LoD2.2 extrusion or validation.
pub const MAX_REPAIRS: usize = 6;

/// The cells a solid is built from and their planes: the whole arrangement, or the
/// cells with a roof when the selection left some open.
#[derive(Debug, Clone)]
pub struct RoofedPart {
    /// The kept cells only (vertices as in the arrangement).
    pub graph: PlanarGraph,
    /// Plane per kept cell.
    pub labels: Vec<usize>,
    /// The kept cells' indices in the arrangement.
    pub cells: Vec<usize>,
    /// Area of the cells left out, m2.
    pub open_area: f64,
}

impl RoofedPart {
    /// Every cell with its plane; for a selection of roofs only (an open cell, which
    /// that selection does not give, would take plane 0).
    pub fn whole(graph: &PlanarGraph, selection: &[Option<usize>]) -> Self {
        RoofedPart {
            graph: graph.clone(),
            labels: selection.iter().map(|l| l.unwrap_or(0)).collect(),
            cells: (0..graph.cells.len()).collect(),
            open_area: 0.0,
        }
    }
}

/// The roofed cells of a selection, or why the open cells cannot be left out: none
/// is roofed, or the roofed cells are not one edge-connected region (a solid is one
/// shell).
pub fn roofed_part(graph: &PlanarGraph, selection: &[Option<usize>]) -> Result<RoofedPart, String> {
    let cells: Vec<usize> = (0..graph.cells.len())
        .filter(|&c| selection[c].is_some())
        .collect();
    if cells.len() == graph.cells.len() {
        return Ok(RoofedPart::whole(graph, selection));
    }
    let open_area: f64 = (0..graph.cells.len())
        .filter(|&c| selection[c].is_none())
        .map(|c| graph.cell_area(c))
        .sum();
    if cells.is_empty() {
        return Err(format!(
            "no roof: every cell ({open_area:.1} m2) has ground returns; roofed"
        ));
    }
    let sub = PlanarGraph {
        verts: graph.verts.clone(),
        cells: cells.iter().map(|&c| graph.cells[c].clone()).collect(),
    };
    let mut reached = vec![false; cells.len()];
    reached[0] = true;
    let adj = cell_adjacency(&sub);
    let mut grew = true;
    while grew {
        grew = false;
        for &(a, b, _) in &adj {
            if reached[a] != reached[b] {
                reached[a] = true;
                reached[b] = true;
                grew = true;
            }
        }
    }
    if reached.iter().any(|r| !r) {
        return Err(format!(
            "no roof: without the {open_area:.1} m2 open the roofs are not one connected part; roofed"
        ));
    }
    let labels = cells.iter().filter_map(|&c| selection[c]).collect();
    Ok(RoofedPart {
        graph: sub,
        labels,
        cells,
        open_area,
    })
}

/// Extrudes and validates `part`; on failure relabels the smallest cell at the fault
/// to its neighbour's plane and tries again, up to [`MAX_REPAIRS`] times. The error
/// is the first failure. `origin` places the world coordinates an extrusion error
/// reports in the local frame.
pub fn extrude_with_repairs(
    part: &mut RoofedPart,
    planes: &[RoofPlane],
    ground: &LocalGround,
    origin: [f64; 2],
) -> Result<Solid, String> {
    let mut first_failure: Option<String> = None;
    let mut repaired = BTreeSet::new();
    for attempt in 0..=MAX_REPAIRS {
        // Merging close vertices ([`solid::MERGE_TOL`]) can pinch two cells at a
        // vertex; the same labels extruded without it come before a relabelling.
        let outcome = checked(
            solid::extrude(&part.graph, &part.labels, planes, ground),
            origin,
        )
        .or_else(|merged| {
            checked(
                solid::extrude_unmerged(&part.graph, &part.labels, planes, ground),
                origin,
            )
            .map_err(|_| merged)
        });
        match outcome {
            Ok(s) => return Ok(s),
            Err((msg, spots)) => {
                let first = first_failure.get_or_insert(msg).clone();
                if attempt == MAX_REPAIRS
                    || !repair_labels(&part.graph, &mut part.labels, &spots, &mut repaired)
                {
                    return Err(first);
                }
            }
        }
    }
    Err(first_failure.unwrap_or_default())
}

/// The extruded solid if it is valid, else the failure and the places to repair.
fn checked(
    extruded: Result<Solid, SolidError>,
    origin: [f64; 2],
) -> Result<Solid, (String, Vec<[f64; 2]>)> {
    match extruded {
        Err(e) => {
            let spots = match &e {
                SolidError::RoofBelowGround { x, y, .. } => vec![[x - origin[0], y - origin[1]]],
                _ => Vec::new(),
            };
            Err((format!("lod2.2: {e}"), spots))
        }
        Ok(s) => {
            let errs = validate(&s);
            if errs.is_empty() {
                return Ok(s);
            }
            // An edge error names its place (a vertex where four cells meet in a
            // checkerboard of heights, say); elsewhere the whole face is the place to
            // repair.
            let spots: Vec<[f64; 2]> = match errs[0].at {
                Some(at) => vec![at],
                None => errs[0]
                    .face
                    .and_then(|f| s.faces.get(f))
                    .map(|f| f.exterior.iter().map(|p| [p.x, p.y]).collect())
                    .unwrap_or_default(),
            };
            let msg = errs
                .iter()
                .take(3)
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join("; ");
            Err((format!("lod2.2 invalid: {msg}"), spots))
        }
    }
}

/// Gives the smallest cell touching one of `spots` (local xy) and not in `repaired`
/// the plane of the neighbour it shares the longest boundary with, and adds it to
/// `repaired`; false when no cell can change.
fn repair_labels(
    graph: &PlanarGraph,
    labels: &mut [usize],
    spots: &[[f64; 2]],
    repaired: &mut BTreeSet<usize>,
) -> bool {
    let adj = cell_adjacency(graph);
    let touches = |c: usize| {
        graph.ring_coords(c).iter().any(|r| {
            (0..r.len()).any(|i| {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                spots.iter().any(|p| seg_point_dist(*p, a, b) < 1e-3)
            })
        })
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for c in 0..graph.cells.len() {
        // A cell relabelled once is not relabelled again: the smallest cell at a
        // fault would otherwise flip between its two neighbours' planes.
        if repaired.contains(&c) || !touches(c) {
            continue;
        }
        let mut shared: BTreeMap<usize, f64> = BTreeMap::new();
        for &(a, b, len) in &adj {
            let other = if a == c {
                b
            } else if b == c {
                a
            } else {
                continue;
            };
            if labels[other] != labels[c] {
                *shared.entry(labels[other]).or_default() += len;
            }
        }
        let Some((&l, _)) = shared
            .iter()
            .max_by(|x, y| x.1.total_cmp(y.1).then(y.0.cmp(x.0)))
        else {
            continue;
        };
        let area = graph.cell_area(c);
        if best.is_none_or(|(ba, _, _)| area < ba) {
            best = Some((area, c, l));
        }
    }
    match best {
        Some((_, c, l)) => {
            labels[c] = l;
            repaired.insert(c);
            true
        }
        None => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recon::arrangement::reconcile;
    use geo::{LineString, Polygon};

    /// Three 4 x 4 m cells in a row along x.
    fn row() -> PlanarGraph {
        let cell = |x0: f64| {
            let ring = vec![
                (x0, 0.0),
                (x0 + 4.0, 0.0),
                (x0 + 4.0, 4.0),
                (x0, 4.0),
                (x0, 0.0),
            ];
            Polygon::new(LineString::from(ring), vec![])
        };
        reconcile(&[cell(0.0), cell(4.0), cell(8.0)]).expect("three cells")
    }

    #[test]
    fn an_open_end_cell_leaves_the_roofed_cells_as_one_part() {
        let g = row();
        let part = roofed_part(&g, &[Some(1), Some(0), None]).expect("connected");
        assert_eq!(part.cells, vec![0, 1]);
        assert_eq!(part.labels, vec![1, 0]);
        assert!((part.open_area - 16.0).abs() < 1e-9, "{}", part.open_area);
    }

    #[test]
    fn an_open_middle_cell_or_no_roof_at_all_is_refused_with_the_reason() {
        let g = row();
        let split = roofed_part(&g, &[Some(0), None, Some(0)]).expect_err("two parts");
        assert!(split.contains("not one connected part"), "{split}");
        let none = roofed_part(&g, &[None, None, None]).expect_err("nothing roofed");
        assert!(none.contains("every cell (48.0 m2)"), "{none}");
    }

    #[test]
    fn a_fully_roofed_selection_is_the_whole_arrangement() {
        let g = row();
        let part = roofed_part(&g, &[Some(0), Some(1), Some(0)]).expect("whole");
        assert_eq!(part.cells, vec![0, 1, 2]);
        assert_eq!(part.open_area, 0.0);
    }
}
