//! Storing reconstructed models: the [`BuildingModel`] a reconstructor returns, its
//! EWKB encoding, and [`finish`], which writes buildings and surfaces together with their
//! jobs' completion in one token-checked statement.
//!
//! Geometries go to PostGIS as EWKB with their SRID ([`crate::geom::wkb`]): the best
//! solid as MultiPolygonZ, each face as PolygonZ. Callers: `worker` (finishing a batch).

use tokio_postgres::types::{ToSql, Type};
use tokio_postgres::Client;

use super::queue::{fail_outcomes, fail_params, FailOutcome, Failure, Lease, JOB_FAIL};
use super::DbError;
use crate::geom::model::{face_attributes, FaceAttributes};
use crate::geom::wkb::{face_to_ewkb, faces_to_ewkb};
use crate::geom::Solid;

const BUILDING_STORE: &str = include_str!("../../sql/building_store.sql");

/// The version written to `building.tetto_version`.
pub const TETTO_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The level of detail of a model; `as_str` is how `building.lod` spells it.
pub use crate::recon::Lod;

/// The attribute columns of `tetto.building` a reconstructor fills in; `None` is NULL.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildingAttrs {
    /// Why the LoD is lower than 2.2.
    pub lod_reason: Option<String>,
    /// flat, shed, gable, hip, pyramid or complex.
    pub roof_type: Option<String>,
    pub roof_planes: Option<i32>,
    /// Lowest base height (m).
    pub ground_height: Option<f64>,
    /// dtm, ground points or lowest point.
    pub ground_source: Option<String>,
    /// terrain, flat-min or flat-percentile.
    pub base_mode: Option<String>,
    /// Base vertices whose DTM cell had no data and was filled.
    pub dtm_filled: Option<i32>,
    pub h_min: Option<f64>,
    pub h_50p: Option<f64>,
    pub h_70p: Option<f64>,
    pub h_max: Option<f64>,
    /// m3.
    pub volume: Option<f64>,
    /// m2.
    pub roof_area: Option<f64>,
    /// RMS distance of the roof points to the model (m).
    pub rmse: Option<f64>,
    pub point_count: Option<i32>,
    /// Roof points per m2.
    pub point_density: Option<f64>,
    /// Footprint area the solid leaves open (yards, passages), m2.
    pub open_area: Option<f64>,
    /// The density-scaled thresholds the reconstruction used (JSON object).
    pub density_params: Option<serde_json::Value>,
    /// The solid passed validation.
    pub valid: bool,
    /// val3dity error numbers of the LoD2.2 attempt.
    pub val3dity_codes: Vec<i32>,
}

/// What a reconstruction produces for one footprint: the rows of `tetto.building` and
/// `tetto.surface`.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildingModel {
    /// LoD of `solid`.
    pub lod: Lod,
    /// The best solid, stored in `building.geom` and, face by face, in `tetto.surface`.
    pub solid: Solid,
    pub lod12: Option<Solid>,
    pub lod13: Option<Solid>,
    pub lod22: Option<Solid>,
    /// One per face of `solid`, same order.
    pub surfaces: Vec<FaceAttributes>,
    pub attrs: BuildingAttrs,
}

impl BuildingModel {
    /// A model whose best (and only) solid is `solid` at `lod`; surfaces are measured.
    pub fn new(lod: Lod, solid: Solid, attrs: BuildingAttrs) -> BuildingModel {
        let surfaces = solid.faces.iter().map(face_attributes).collect();
        let mut m = BuildingModel {
            lod,
            solid: solid.clone(),
            lod12: None,
            lod13: None,
            lod22: None,
            surfaces,
            attrs,
        };
        *m.slot(lod) = Some(solid);
        m
    }

    fn slot(&mut self, lod: Lod) -> &mut Option<Solid> {
        match lod {
            Lod::Lod12 => &mut self.lod12,
            Lod::Lod13 => &mut self.lod13,
            Lod::Lod22 => &mut self.lod22,
        }
    }

    /// Checks what PostGIS would reject or store as garbage: faces with fewer than
    /// three vertices, non-finite coordinates, surfaces not matching faces.
    pub fn check(&self) -> Result<(), String> {
        if self.solid.faces.is_empty() {
            return Err("model has no faces".into());
        }
        if self.surfaces.len() != self.solid.faces.len() {
            return Err(format!(
                "model has {} faces but {} surface records",
                self.solid.faces.len(),
                self.surfaces.len()
            ));
        }
        for solid in [
            Some(&self.solid),
            self.lod12.as_ref(),
            self.lod13.as_ref(),
            self.lod22.as_ref(),
        ]
        .into_iter()
        .flatten()
        {
            for (i, f) in solid.faces.iter().enumerate() {
                for ring in std::iter::once(&f.exterior).chain(&f.interiors) {
                    if ring.len() < 3 {
                        return Err(format!("face {i} has a ring of {} vertices", ring.len()));
                    }
                    if ring
                        .iter()
                        .any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
                    {
                        return Err(format!("face {i} has a non-finite coordinate"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A model to store under the lease it was computed with.
#[derive(Debug, Clone)]
pub struct Finished {
    pub lease: Lease,
    pub model: BuildingModel,
    /// Hash of the parameters used (`building.params_hash`).
    pub params_hash: String,
    /// Wall time of the reconstruction.
    pub elapsed_ms: f64,
}

/// What [`finish`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FinishReport {
    /// Buildings written, their jobs done.
    pub stored: Vec<i64>,
    /// Models refused because their lease was no longer current.
    pub lost: Vec<i64>,
    /// Failures recorded, in the order given.
    pub failures: Vec<(i64, FailOutcome)>,
}

/// Stores models and records failures. Each model is written with its job's completion
/// in one statement (`building_store.sql`), so atomically, and only while its lease is
/// current; a model whose lease was lost writes nothing and is reported in `lost`.
/// The failures go in a second statement, pipelined with the first: one round trip.
pub async fn finish(
    client: &Client,
    srid: i32,
    done: &[Finished],
    failures: &[Failure],
) -> Result<FinishReport, DbError> {
    let store_models = async {
        if done.is_empty() {
            return Ok(Vec::new());
        }
        let b = BuildingColumns::new(done, srid);
        let s = SurfaceColumns::new(done, srid);
        let mut params = b.typed().to_vec();
        params.extend(s.typed());
        // After the faces' $30..$37: added with schema V7.
        params.push((&b.density_params, Type::JSONB_ARRAY));
        client
            .query_typed(BUILDING_STORE, &params)
            .await
            .map_err(DbError::query("storing buildings"))
    };
    let record_failures = async {
        if failures.is_empty() {
            return Ok(Vec::new());
        }
        client
            .query_typed(JOB_FAIL, &fail_params(failures).typed())
            .await
            .map_err(DbError::query("recording failed jobs"))
    };
    let (stored, failed) = tokio::try_join!(store_models, record_failures)?;
    let held: std::collections::BTreeSet<(i64, i64)> =
        stored.iter().map(|r| (r.get(0), r.get(1))).collect();
    let mut report = FinishReport::default();
    for d in done {
        let id = d.lease.footprint_id;
        if held.contains(&(id, d.lease.token)) {
            report.stored.push(id);
        } else {
            report.lost.push(id);
        }
    }
    report.failures = failures
        .iter()
        .map(|f| f.lease.footprint_id)
        .zip(fail_outcomes(failures, &failed))
        .collect();
    Ok(report)
}

/// Building column arrays for `building_store.sql` ($1..$28).
struct BuildingColumns {
    id: Vec<i64>,
    lod: Vec<&'static str>,
    geom: Vec<Vec<u8>>,
    g12: Vec<Option<Vec<u8>>>,
    g13: Vec<Option<Vec<u8>>>,
    g22: Vec<Option<Vec<u8>>>,
    lod_reason: Vec<Option<String>>,
    roof_type: Vec<Option<String>>,
    roof_planes: Vec<Option<i32>>,
    ground_height: Vec<Option<f64>>,
    ground_source: Vec<Option<String>>,
    base_mode: Vec<Option<String>>,
    dtm_filled: Vec<Option<i32>>,
    h_min: Vec<Option<f64>>,
    h_50p: Vec<Option<f64>>,
    h_70p: Vec<Option<f64>>,
    h_max: Vec<Option<f64>>,
    volume: Vec<Option<f64>>,
    roof_area: Vec<Option<f64>>,
    rmse: Vec<Option<f64>>,
    point_count: Vec<Option<i32>>,
    point_density: Vec<Option<f64>>,
    valid: Vec<bool>,
    codes: Vec<String>,
    params_hash: Vec<String>,
    version: Vec<&'static str>,
    elapsed_ms: Vec<f64>,
    token: Vec<i64>,
    open_area: Vec<Option<f64>>,
    density_params: Vec<Option<serde_json::Value>>,
}

impl BuildingColumns {
    fn new(items: &[Finished], srid: i32) -> BuildingColumns {
        let a = |f: &dyn Fn(&BuildingAttrs) -> Option<f64>| -> Vec<Option<f64>> {
            items.iter().map(|d| f(&d.model.attrs)).collect()
        };
        let t = |f: &dyn Fn(&BuildingAttrs) -> &Option<String>| -> Vec<Option<String>> {
            items.iter().map(|d| f(&d.model.attrs).clone()).collect()
        };
        let g = |s: &dyn Fn(&BuildingModel) -> &Option<Solid>| -> Vec<Option<Vec<u8>>> {
            items
                .iter()
                .map(|d| {
                    s(&d.model)
                        .as_ref()
                        .map(|x| faces_to_ewkb(&x.faces, Some(srid)))
                })
                .collect()
        };
        BuildingColumns {
            id: items.iter().map(|d| d.lease.footprint_id).collect(),
            lod: items.iter().map(|d| d.model.lod.as_str()).collect(),
            geom: items
                .iter()
                .map(|d| faces_to_ewkb(&d.model.solid.faces, Some(srid)))
                .collect(),
            g12: g(&|m| &m.lod12),
            g13: g(&|m| &m.lod13),
            g22: g(&|m| &m.lod22),
            lod_reason: t(&|x| &x.lod_reason),
            roof_type: t(&|x| &x.roof_type),
            roof_planes: items.iter().map(|d| d.model.attrs.roof_planes).collect(),
            ground_height: a(&|x| x.ground_height),
            ground_source: t(&|x| &x.ground_source),
            base_mode: t(&|x| &x.base_mode),
            dtm_filled: items.iter().map(|d| d.model.attrs.dtm_filled).collect(),
            h_min: a(&|x| x.h_min),
            h_50p: a(&|x| x.h_50p),
            h_70p: a(&|x| x.h_70p),
            h_max: a(&|x| x.h_max),
            volume: a(&|x| x.volume),
            roof_area: a(&|x| x.roof_area),
            rmse: a(&|x| x.rmse),
            point_count: items.iter().map(|d| d.model.attrs.point_count).collect(),
            point_density: a(&|x| x.point_density),
            valid: items.iter().map(|d| d.model.attrs.valid).collect(),
            codes: items
                .iter()
                .map(|d| int_array_literal(&d.model.attrs.val3dity_codes))
                .collect(),
            params_hash: items.iter().map(|d| d.params_hash.clone()).collect(),
            version: items.iter().map(|_| TETTO_VERSION).collect(),
            elapsed_ms: items.iter().map(|d| d.elapsed_ms).collect(),
            token: items.iter().map(|d| d.lease.token).collect(),
            open_area: a(&|x| x.open_area),
            density_params: items
                .iter()
                .map(|d| d.model.attrs.density_params.clone())
                .collect(),
        }
    }

    fn typed(&self) -> [(&(dyn ToSql + Sync), Type); 29] {
        use Type as T;
        [
            (&self.id, T::INT8_ARRAY),
            (&self.lod, T::TEXT_ARRAY),
            (&self.geom, T::BYTEA_ARRAY),
            (&self.g12, T::BYTEA_ARRAY),
            (&self.g13, T::BYTEA_ARRAY),
            (&self.g22, T::BYTEA_ARRAY),
            (&self.lod_reason, T::TEXT_ARRAY),
            (&self.roof_type, T::TEXT_ARRAY),
            (&self.roof_planes, T::INT4_ARRAY),
            (&self.ground_height, T::FLOAT8_ARRAY),
            (&self.ground_source, T::TEXT_ARRAY),
            (&self.base_mode, T::TEXT_ARRAY),
            (&self.dtm_filled, T::INT4_ARRAY),
            (&self.h_min, T::FLOAT8_ARRAY),
            (&self.h_50p, T::FLOAT8_ARRAY),
            (&self.h_70p, T::FLOAT8_ARRAY),
            (&self.h_max, T::FLOAT8_ARRAY),
            (&self.volume, T::FLOAT8_ARRAY),
            (&self.roof_area, T::FLOAT8_ARRAY),
            (&self.rmse, T::FLOAT8_ARRAY),
            (&self.point_count, T::INT4_ARRAY),
            (&self.point_density, T::FLOAT8_ARRAY),
            (&self.valid, T::BOOL_ARRAY),
            (&self.codes, T::TEXT_ARRAY),
            (&self.params_hash, T::TEXT_ARRAY),
            (&self.version, T::TEXT_ARRAY),
            (&self.elapsed_ms, T::FLOAT8_ARRAY),
            (&self.token, T::INT8_ARRAY),
            (&self.open_area, T::FLOAT8_ARRAY),
        ]
    }
}

/// Face column arrays for `building_store.sql` ($30..$37): one per face of each best solid.
struct SurfaceColumns {
    id: Vec<i64>,
    token: Vec<i64>,
    face: Vec<i32>,
    kind: Vec<&'static str>,
    geom: Vec<Vec<u8>>,
    area: Vec<f64>,
    slope: Vec<f64>,
    azimuth: Vec<Option<f64>>,
}

impl SurfaceColumns {
    fn new(items: &[Finished], srid: i32) -> SurfaceColumns {
        let n: usize = items.iter().map(|d| d.model.solid.faces.len()).sum();
        let mut c = SurfaceColumns {
            id: Vec::with_capacity(n),
            token: Vec::with_capacity(n),
            face: Vec::with_capacity(n),
            kind: Vec::with_capacity(n),
            geom: Vec::with_capacity(n),
            area: Vec::with_capacity(n),
            slope: Vec::with_capacity(n),
            azimuth: Vec::with_capacity(n),
        };
        for d in items {
            for (i, (face, s)) in d
                .model
                .solid
                .faces
                .iter()
                .zip(&d.model.surfaces)
                .enumerate()
            {
                c.id.push(d.lease.footprint_id);
                c.token.push(d.lease.token);
                c.face.push(i as i32);
                c.kind.push(face.kind.as_str());
                c.geom.push(face_to_ewkb(face, Some(srid)));
                c.area.push(s.area);
                c.slope.push(s.slope_deg);
                c.azimuth.push(s.azimuth_deg);
            }
        }
        c
    }

    fn typed(&self) -> [(&(dyn ToSql + Sync), Type); 8] {
        [
            (&self.id, Type::INT8_ARRAY),
            (&self.token, Type::INT8_ARRAY),
            (&self.face, Type::INT4_ARRAY),
            (&self.kind, Type::TEXT_ARRAY),
            (&self.geom, Type::BYTEA_ARRAY),
            (&self.area, Type::FLOAT8_ARRAY),
            (&self.slope, Type::FLOAT8_ARRAY),
            (&self.azimuth, Type::FLOAT8_ARRAY),
        ]
    }
}

fn int_array_literal(v: &[i32]) -> String {
    let items: Vec<String> = v.iter().map(|c| c.to_string()).collect();
    format!("{{{}}}", items.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Face, SurfaceKind};
    use nalgebra::Point3;

    fn face(kind: SurfaceKind, pts: &[[f64; 3]]) -> Face {
        Face {
            kind,
            exterior: pts.iter().map(|p| Point3::new(p[0], p[1], p[2])).collect(),
            interiors: Vec::new(),
        }
    }

    #[test]
    fn a_model_with_a_nan_is_refused_before_the_database_sees_it() {
        let f = face(
            SurfaceKind::Roof,
            &[[0.0, 0.0, f64::NAN], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        );
        let m = BuildingModel::new(
            Lod::Lod12,
            Solid { faces: vec![f] },
            BuildingAttrs::default(),
        );
        assert!(m.check().unwrap_err().contains("non-finite"));
    }
}
