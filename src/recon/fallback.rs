//! The fallback solids (stage 7, with the LoD2.2 one): LoD1.2, one flat roof over the
//! whole footprint, and LoD1.3, one flat roof per cluster of roof plane heights over
//! the cells of the LoD2.2 attempt.
//!
//! Input: the footprint or the LoD2.2 cells with their planes, roof points and the
//! ground, in local coordinates (metres). Output: the solids, not yet validated for
//! LoD1.2 (the caller validates it only when it is the best), validated for LoD1.3.
//! Flat roofs stay at least [`MIN_FLAT_ABOVE_GROUND_M`] above the highest ground
//! under the footprint.

use super::arrangement::PlanarGraph;
use super::planes::RoofPlane;
use super::points::quantile;
use super::repair::RoofedPart;
use super::solid::{self, LocalGround};
use crate::geom::{validate::validate, Solid};

/// Flat roofs are raised to at least this above the highest ground, m.
pub const MIN_FLAT_ABOVE_GROUND_M: f64 = 0.5;

/// Settings of the fallback roofs (made from [`super::Params`] by `from_params` in
/// `recon/mod.rs`).
#[derive(Debug, Clone, Copy)]
pub struct FallbackConfig {
    /// Roof height quantile of the flat roofs, 0 to 1.
    pub flat_roof_quantile: f64,
    /// Flat LoD1.3 parts closer than this in height share one height, m.
    pub lod13_step_m: f64,
}

/// The flat roof of LoD1.2, whose heights the LoD1.3 roofs reuse.
#[derive(Debug, Clone)]
pub struct FlatRoof {
    /// Height of the roof, m.
    pub roof_z: f64,
    /// Highest ground at a footprint vertex, m.
    pub ground_max: f64,
    /// Why the roof is higher than its points say, when it was raised.
    pub raised: Option<String>,
}

/// LoD1.2: the footprint `graph` with one flat roof at the `flat_roof_quantile` of the
/// heights of `inside` (the roof points in the footprint; 0 m when there are none).
/// The solid is empty when the footprint cannot be extruded.
pub fn lod12(
    graph: &PlanarGraph,
    inside: &[[f64; 3]],
    ground: &LocalGround,
    cfg: &FallbackConfig,
) -> (Solid, FlatRoof) {
    let ground_max = graph
        .verts
        .iter()
        .map(|v| ground.height(*v))
        .fold(f64::MIN, f64::max);
    let zs: Vec<f64> = inside.iter().map(|p| p[2]).collect();
    let z = quantile(&zs, cfg.flat_roof_quantile).unwrap_or(0.0);
    let lowest = ground_max + MIN_FLAT_ABOVE_GROUND_M;
    let (roof_z, raised) = if z < lowest {
        let why = format!(
            "lod1.2: roof height {z:.2} raised to {MIN_FLAT_ABOVE_GROUND_M} m above the highest ground {ground_max:.2}"
        );
        (lowest, Some(why))
    } else {
        (z, None)
    };
    let solid = solid::extrude(
        graph,
        &vec![0; graph.cells.len()],
        &[RoofPlane::flat(roof_z)],
        ground,
    )
    .unwrap_or_default();
    let flat = FlatRoof {
        roof_z,
        ground_max,
        raised,
    };
    (solid, flat)
}

/// LoD1.3: the cells of `part` with one flat roof per group of its planes whose
/// heights (the `flat_roof_quantile` of their points) lie within `lod13_step_m` of the
/// next lower one; a group without points takes the LoD1.2 height. `cells_pts` gives
/// the indices into `pts` of the roof points of every arrangement cell (not only the
/// part's). Validated; the error says why there is no LoD1.3.
pub fn lod13(
    part: &RoofedPart,
    cells_pts: &[Vec<usize>],
    pts: &[[f64; 3]],
    flat: &FlatRoof,
    ground: &LocalGround,
    cfg: &FallbackConfig,
) -> Result<Solid, String> {
    let labels = &part.labels;
    let n_planes = labels.iter().max().map_or(0, |&m| m + 1);
    let mut used: Vec<usize> = labels.to_vec();
    used.sort_unstable();
    used.dedup();
    let mut per_label: Vec<Vec<f64>> = vec![Vec::new(); n_planes];
    for (c, &cell) in part.cells.iter().enumerate() {
        per_label[labels[c]].extend(cells_pts[cell].iter().map(|&i| pts[i][2]));
    }
    let mut hs: Vec<(f64, usize)> = used
        .iter()
        .map(|&l| {
            let h = quantile(&per_label[l], cfg.flat_roof_quantile).unwrap_or(flat.roof_z);
            (h, l)
        })
        .collect();
    hs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut group_of = vec![0usize; n_planes];
    let mut flats: Vec<RoofPlane> = Vec::new();
    let mut members: Vec<f64> = Vec::new();
    let mut last = f64::MIN;
    // The last group always needs its flat, even when its planes hold no points
    // (then `members` is empty and it takes the LoD1.2 height).
    let any_label = !hs.is_empty();
    for (h, l) in hs {
        if h - last > cfg.lod13_step_m && !members.is_empty() {
            flats.push(RoofPlane::flat(
                quantile(&members, cfg.flat_roof_quantile).unwrap_or(h),
            ));
            members.clear();
        }
        group_of[l] = flats.len();
        members.extend_from_slice(&per_label[l]);
        last = h;
    }
    if any_label {
        flats.push(RoofPlane::flat(
            quantile(&members, cfg.flat_roof_quantile).unwrap_or(flat.roof_z),
        ));
    }
    for f in &mut flats {
        f.c[2] = f.c[2].max(flat.ground_max + MIN_FLAT_ABOVE_GROUND_M);
    }
    let labels13: Vec<usize> = labels.iter().map(|&l| group_of[l]).collect();
    match solid::extrude(&part.graph, &labels13, &flats, ground) {
        Ok(s) => {
            let errs = validate(&s);
            if errs.is_empty() {
                Ok(s)
            } else {
                Err(format!("lod1.3 invalid: {}", errs[0]))
            }
        }
        Err(e) => Err(format!("lod1.3: {e}")),
    }
}
