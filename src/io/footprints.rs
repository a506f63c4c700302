//! Footprint files: GeoJSON and GeoPackage readers into [`FootprintFile`], and
//! [`validate`], the geometry check the importer runs on every footprint.
//!
//! The format is chosen by extension (`.geojson`/`.json`, `.gpkg`), else by the
//! SQLite magic at the start of the file.
//!
//! - **GeoJSON**: a `FeatureCollection` of `Polygon`/`MultiPolygon` features (holes
//!   kept, Z dropped). The CRS is the legacy `crs` member
//!   (`{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::28992"}}`, also
//!   `EPSG:n`, `http(s)://www.opengis.net/def/crs/EPSG/0/n` and `CRS84`), else
//!   EPSG:4326 as RFC 7946 says. The whole file is parsed in memory (a footprint
//!   file is small next to the point clouds; 1 GB of GeoJSON is about 3 GB here).
//! - **GeoPackage**: the first `features` table in `gpkg_contents` (by rowid), or the
//!   one named by [`ReadOptions::layer`]; its geometry column from
//!   `gpkg_geometry_columns`; the SRS from `gpkg_spatial_ref_sys` when its
//!   organization is EPSG. Geometries are GeoPackage binary (header `GP`, flags,
//!   envelope) followed by WKB, decoded by [`crate::geom::wkb`].
//!
//! The reference (`tetto.footprint.ref`) of each feature is the property named by
//! [`ReadOptions::ref_field`]; without one, the GeoJSON feature `id` or the
//! GeoPackage primary key; else, with [`ReadOptions::index_as_ref`], `<file
//! stem>/<index>`; else an error naming the feature. References must be unique in a
//! file. Feature indices count from 0 in file order (GeoPackage: primary key order).
//!
//! Errors name the file, and the feature by index and reference where there is one:
//! `footprint file 'a.geojson': feature 12 ('B3'): coordinate is not a number`.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use geo::algorithm::Validation;
use geo::coordinate_position::{CoordPos, CoordinatePosition};
use geo::line_intersection::{line_intersection, LineIntersection};
use geo::{
    Area, BoundingRect, Coord, CoordsIter, Intersects, Line, LineString, MultiPolygon, Polygon,
};
use serde_json::{Map, Value};

use crate::geom::wkb;

/// How to read a footprint file.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Property (GeoJSON) or column (GeoPackage) holding the reference.
    pub ref_field: Option<String>,
    /// GeoPackage table to read; the first features table when `None`.
    pub layer: Option<String>,
    /// Give features without a reference `<file stem>/<index>` instead of failing.
    pub index_as_ref: bool,
}

/// The footprints of one file.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintFile {
    /// EPSG code of the coordinates, when the file says (GeoJSON: 4326 by default).
    pub epsg: Option<u32>,
    pub features: Vec<FootprintFeature>,
}

/// One footprint.
#[derive(Debug, Clone, PartialEq)]
pub struct FootprintFeature {
    /// Position in the file, from 0.
    pub index: usize,
    pub reference: String,
    pub geom: MultiPolygon<f64>,
    /// All properties (GeoJSON) or non-geometry columns (GeoPackage).
    pub attrs: Map<String, Value>,
}

/// What went wrong reading a footprint file; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum FootprintError {
    #[error("footprint file '{path}': file not found")]
    NotFound { path: PathBuf },
    #[error("footprint file '{path}': cannot read")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    // The cause is in the message (with line and column), so it is not also a source:
    // `{:#}` would print it twice.
    #[error("footprint file '{path}': not valid JSON: {cause}")]
    Json {
        path: PathBuf,
        cause: serde_json::Error,
    },
    #[error("footprint file '{path}': {reason}")]
    Structure { path: PathBuf, reason: String },
    #[error("footprint file '{path}': {feature}: {reason}")]
    Feature {
        path: PathBuf,
        feature: FeatureName,
        reason: String,
    },
    #[error("footprint file '{path}': no feature has the reference field '{field}'; available: {}", .available.join(", "))]
    UnknownRefField {
        path: PathBuf,
        field: String,
        available: Vec<String>,
    },
    #[error("footprint file '{path}': {feature}: no reference (give a reference field, or use the feature index)")]
    NoReference { path: PathBuf, feature: FeatureName },
    #[error("footprint file '{path}': feature {second}: reference '{reference}' already used by feature {first}")]
    DuplicateReference {
        path: PathBuf,
        reference: String,
        first: usize,
        second: usize,
    },
    #[error("footprint file '{path}': unknown coordinate reference system '{name}'")]
    UnknownCrs { path: PathBuf, name: String },
    #[error("footprint file '{path}': no features table{}; available: {}", .layer.as_ref().map(|l| format!(" '{l}'")).unwrap_or_default(), .available.join(", "))]
    NoLayer {
        path: PathBuf,
        layer: Option<String>,
        available: Vec<String>,
    },
    #[error("footprint file '{path}': geopackage query failed")]
    Sqlite {
        path: PathBuf,
        #[source]
        source: rusqlite::Error,
    },
}

/// A feature as errors name it: `feature 12 ('B3')` or `feature 12`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FeatureName {
    pub index: usize,
    pub reference: Option<String>,
}

impl fmt::Display for FeatureName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.reference {
            Some(r) => write!(f, "feature {} ('{r}')", self.index),
            None => write!(f, "feature {}", self.index),
        }
    }
}

/// Reads a GeoJSON or GeoPackage footprint file.
pub fn read(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<FootprintFile, FootprintError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            FootprintError::NotFound {
                path: path.to_path_buf(),
            }
        } else {
            FootprintError::Io {
                path: path.to_path_buf(),
                source,
            }
        }
    })?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let is_gpkg = match ext.as_deref() {
        Some("gpkg") => true,
        Some("geojson" | "json") => false,
        _ => bytes.starts_with(b"SQLite format 3\0"),
    };
    let file = if is_gpkg {
        drop(bytes);
        read_gpkg(path, opts)?
    } else {
        read_geojson_bytes(path, &bytes, opts)?
    };
    check_unique(path, &file.features)?;
    Ok(file)
}

fn check_unique(path: &Path, features: &[FootprintFeature]) -> Result<(), FootprintError> {
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for f in features {
        if let Some(first) = seen.insert(&f.reference, f.index) {
            return Err(FootprintError::DuplicateReference {
                path: path.to_path_buf(),
                reference: f.reference.clone(),
                first,
                second: f.index,
            });
        }
    }
    Ok(())
}

fn fallback_ref(path: &Path, index: usize) -> String {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("footprints");
    format!("{stem}/{index}")
}

/// A property value usable as a reference: strings as they are, numbers printed.
fn ref_value(v: &Value) -> Option<String> {
    match v {
        Value::String(s) if !s.is_empty() => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

fn read_geojson_bytes(
    path: &Path,
    bytes: &[u8],
    opts: &ReadOptions,
) -> Result<FootprintFile, FootprintError> {
    let structure = |reason: String| FootprintError::Structure {
        path: path.to_path_buf(),
        reason,
    };
    let doc: Value = serde_json::from_slice(bytes).map_err(|cause| FootprintError::Json {
        path: path.to_path_buf(),
        cause,
    })?;
    let Value::Object(doc) = doc else {
        return Err(structure("top level is not a JSON object".into()));
    };
    let epsg = match doc.get("crs") {
        None | Some(Value::Null) => Some(4326),
        Some(crs) => {
            let name = crs
                .get("properties")
                .and_then(|p| p.get("name"))
                .and_then(Value::as_str)
                .ok_or_else(|| structure("'crs' member has no properties.name".into()))?;
            Some(
                epsg_from_name(name).ok_or_else(|| FootprintError::UnknownCrs {
                    path: path.to_path_buf(),
                    name: name.to_string(),
                })?,
            )
        }
    };
    let lone;
    let features: &[Value] = match doc.get("type").and_then(Value::as_str) {
        Some("FeatureCollection") => doc
            .get("features")
            .and_then(Value::as_array)
            .ok_or_else(|| structure("FeatureCollection without a 'features' array".into()))?
            .as_slice(),
        // A lone Feature is a collection of one.
        Some("Feature") => {
            lone = [Value::Object(doc.clone())];
            &lone[..]
        }
        Some(other) => {
            return Err(structure(format!(
                "type '{other}' is not a FeatureCollection"
            )))
        }
        None => return Err(structure("no 'type' member".into())),
    };

    if let Some(field) = &opts.ref_field {
        let has = features.iter().any(|f| {
            f.get("properties")
                .and_then(Value::as_object)
                .is_some_and(|p| p.contains_key(field))
        });
        if !has && !features.is_empty() {
            let available: BTreeSet<String> = features
                .iter()
                .filter_map(|f| f.get("properties").and_then(Value::as_object))
                .flat_map(|p| p.keys().cloned())
                .collect();
            return Err(FootprintError::UnknownRefField {
                path: path.to_path_buf(),
                field: field.clone(),
                available: available.into_iter().collect(),
            });
        }
    }

    let mut out = Vec::with_capacity(features.len());
    for (index, f) in features.iter().enumerate() {
        let fail = |reference: Option<String>, reason: String| FootprintError::Feature {
            path: path.to_path_buf(),
            feature: FeatureName { index, reference },
            reason,
        };
        let Value::Object(f) = f else {
            return Err(fail(None, "is not a JSON object".into()));
        };
        let attrs = match f.get("properties") {
            Some(Value::Object(p)) => p.clone(),
            None | Some(Value::Null) => Map::new(),
            Some(_) => return Err(fail(None, "'properties' is not an object".into())),
        };
        let reference = match &opts.ref_field {
            Some(field) => match attrs.get(field) {
                Some(v) => Some(ref_value(v).ok_or_else(|| {
                    fail(
                        None,
                        format!("reference field '{field}' is {v}, not a string or number"),
                    )
                })?),
                None => None,
            },
            None => f.get("id").and_then(ref_value),
        };
        let reference = match (reference, opts.index_as_ref) {
            (Some(r), _) => r,
            (None, true) => fallback_ref(path, index),
            (None, false) => {
                return Err(match &opts.ref_field {
                    Some(field) => fail(None, format!("has no property '{field}'")),
                    None => FootprintError::NoReference {
                        path: path.to_path_buf(),
                        feature: FeatureName {
                            index,
                            reference: None,
                        },
                    },
                })
            }
        };
        let geom = geojson_geometry(f.get("geometry"))
            .map_err(|reason| fail(Some(reference.clone()), reason))?;
        out.push(FootprintFeature {
            index,
            reference,
            geom,
            attrs,
        });
    }
    Ok(FootprintFile {
        epsg,
        features: out,
    })
}

/// EPSG code from a CRS name as GeoJSON files spell them.
fn epsg_from_name(name: &str) -> Option<u32> {
    let n = name.trim();
    let lower = n.to_ascii_lowercase();
    if lower.ends_with("crs84") || lower.ends_with("crs:84") {
        return Some(4326);
    }
    let code = if let Some(rest) = lower.strip_prefix("urn:ogc:def:crs:epsg:") {
        // "urn:ogc:def:crs:EPSG::28992" or with a version "urn:ogc:def:crs:EPSG:6.6:28992"
        rest.rsplit(':').next()
    } else if let Some(rest) = lower.strip_prefix("epsg:") {
        Some(rest)
    } else if lower.contains("opengis.net/def/crs/epsg/") {
        lower.trim_end_matches('/').rsplit('/').next()
    } else {
        None
    }?;
    code.trim().parse().ok()
}

fn geojson_geometry(g: Option<&Value>) -> Result<MultiPolygon<f64>, String> {
    let g = match g {
        None | Some(Value::Null) => return Err("geometry is null".into()),
        Some(Value::Object(g)) => g,
        Some(_) => return Err("geometry is not an object".into()),
    };
    let kind = g
        .get("type")
        .and_then(Value::as_str)
        .ok_or("geometry has no type")?;
    let coords = g.get("coordinates");
    match kind {
        "Polygon" => Ok(MultiPolygon(vec![geojson_polygon(coords)?])),
        "MultiPolygon" => {
            let polys = coords
                .and_then(Value::as_array)
                .ok_or("MultiPolygon coordinates are not an array")?;
            if polys.is_empty() {
                return Err("MultiPolygon has no polygons".into());
            }
            polys
                .iter()
                .map(|p| geojson_polygon(Some(p)))
                .collect::<Result<Vec<_>, _>>()
                .map(MultiPolygon)
        }
        other => Err(format!(
            "unsupported geometry type '{other}' (expected Polygon or MultiPolygon)"
        )),
    }
}

fn geojson_polygon(coords: Option<&Value>) -> Result<Polygon<f64>, String> {
    let rings = coords
        .and_then(Value::as_array)
        .ok_or("polygon coordinates are not an array")?;
    let mut rings = rings.iter().map(|ring| {
        let positions = ring.as_array().ok_or("ring is not an array")?;
        positions
            .iter()
            .map(|pos| {
                let pos = pos.as_array().ok_or("position is not an array")?;
                if pos.len() < 2 {
                    return Err("position has fewer than 2 coordinates");
                }
                let num = |v: &Value| v.as_f64().ok_or("coordinate is not a number");
                Ok(Coord {
                    x: num(&pos[0])?,
                    y: num(&pos[1])?,
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(LineString)
    });
    let exterior = rings.next().ok_or("polygon has no rings")??;
    let interiors = rings.collect::<Result<Vec<_>, _>>()?;
    Ok(Polygon::new(exterior, interiors))
}

fn read_gpkg(path: &Path, opts: &ReadOptions) -> Result<FootprintFile, FootprintError> {
    use rusqlite::{types::ValueRef, Connection, OpenFlags};
    let sql = |source| FootprintError::Sqlite {
        path: path.to_path_buf(),
        source,
    };
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(sql)?;
    let tables: Vec<String> = conn
        .prepare("SELECT table_name FROM gpkg_contents WHERE data_type = 'features' ORDER BY rowid")
        .and_then(|mut s| {
            let names = s
                .query_map([], |r| r.get::<_, String>(0))?
                .collect::<Result<Vec<_>, _>>();
            names
        })
        .map_err(sql)?;
    let table = match &opts.layer {
        Some(l) => tables.iter().find(|t| *t == l),
        None => tables.first(),
    }
    .cloned()
    .ok_or_else(|| FootprintError::NoLayer {
        path: path.to_path_buf(),
        layer: opts.layer.clone(),
        available: tables.clone(),
    })?;
    let (geom_col, srs_id): (String, i64) = conn
        .query_row(
            "SELECT column_name, srs_id FROM gpkg_geometry_columns WHERE table_name = ?1",
            [&table],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .map_err(sql)?;
    let epsg = conn
        .query_row(
            "SELECT organization, organization_coordsys_id FROM gpkg_spatial_ref_sys WHERE srs_id = ?1",
            [srs_id],
            |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)?)),
        )
        .ok()
        .filter(|(org, _)| org.eq_ignore_ascii_case("EPSG"))
        .and_then(|(_, id)| u32::try_from(id).ok())
        .filter(|&id| id > 0);

    let quoted = |name: &str| format!("\"{}\"", name.replace('"', "\"\""));
    let mut pk: Option<String> = None;
    let mut columns = Vec::new();
    {
        let mut s = conn
            .prepare(&format!("PRAGMA table_info({})", quoted(&table)))
            .map_err(sql)?;
        let mut rows = s.query([]).map_err(sql)?;
        while let Some(r) = rows.next().map_err(sql)? {
            let name: String = r.get(1).map_err(sql)?;
            let is_pk: i64 = r.get(5).map_err(sql)?;
            if is_pk == 1 && pk.is_none() {
                pk = Some(name.clone());
            }
            columns.push(name);
        }
    }
    if let Some(field) = &opts.ref_field {
        if !columns.iter().any(|c| c == field) {
            return Err(FootprintError::UnknownRefField {
                path: path.to_path_buf(),
                field: field.clone(),
                available: columns
                    .iter()
                    .filter(|c| **c != geom_col)
                    .cloned()
                    .collect(),
            });
        }
    }
    let order = pk.as_deref().map(quoted).unwrap_or_else(|| "rowid".into());
    let select: Vec<String> = columns.iter().map(|c| quoted(c)).collect();
    let mut stmt = conn
        .prepare(&format!(
            "SELECT {} FROM {} ORDER BY {order}",
            select.join(", "),
            quoted(&table)
        ))
        .map_err(sql)?;
    let mut rows = stmt.query([]).map_err(sql)?;
    let mut features = Vec::new();
    let mut index = 0;
    while let Some(row) = rows.next().map_err(sql)? {
        let mut attrs = Map::new();
        let mut blob: Option<Vec<u8>> = None;
        for (i, name) in columns.iter().enumerate() {
            let v = row.get_ref(i).map_err(sql)?;
            if *name == geom_col {
                if let ValueRef::Blob(b) = v {
                    blob = Some(b.to_vec());
                }
                continue;
            }
            let json = match v {
                ValueRef::Null => Value::Null,
                ValueRef::Integer(n) => Value::from(n),
                ValueRef::Real(x) => serde_json::Number::from_f64(x)
                    .map(Value::Number)
                    .unwrap_or(Value::Null),
                ValueRef::Text(t) => Value::String(String::from_utf8_lossy(t).into_owned()),
                // Binary attributes have no JSON form worth storing.
                ValueRef::Blob(_) => continue,
            };
            attrs.insert(name.clone(), json);
        }
        let reference = match &opts.ref_field {
            Some(field) => attrs.get(field).and_then(ref_value),
            None => pk.as_ref().and_then(|k| attrs.get(k)).and_then(ref_value),
        };
        let reference = match (reference, opts.index_as_ref) {
            (Some(r), _) => r,
            (None, true) => fallback_ref(path, index),
            (None, false) => {
                return Err(FootprintError::NoReference {
                    path: path.to_path_buf(),
                    feature: FeatureName {
                        index,
                        reference: None,
                    },
                })
            }
        };
        let geom = blob
            .ok_or_else(|| "geometry is null".to_string())
            .and_then(|b| gpkg_geometry(&b))
            .map_err(|reason| FootprintError::Feature {
                path: path.to_path_buf(),
                feature: FeatureName {
                    index,
                    reference: Some(reference.clone()),
                },
                reason,
            })?;
        features.push(FootprintFeature {
            index,
            reference,
            geom,
            attrs,
        });
        index += 1;
    }
    Ok(FootprintFile { epsg, features })
}

/// Decodes a GeoPackage binary geometry (header + WKB).
fn gpkg_geometry(b: &[u8]) -> Result<MultiPolygon<f64>, String> {
    if b.len() < 8 || &b[..2] != b"GP" {
        return Err("geometry is not GeoPackage binary (no 'GP' magic)".into());
    }
    let flags = b[3];
    if flags & 0b0010_0000 != 0 {
        return Err("extended GeoPackage geometry types are not supported".into());
    }
    if flags & 0b0001_0000 != 0 {
        return Err("geometry is empty".into());
    }
    let envelope = match (flags >> 1) & 0b111 {
        0 => 0,
        1 => 32,
        2 | 3 => 48,
        4 => 64,
        e => return Err(format!("invalid GeoPackage envelope indicator {e}")),
    };
    let wkb_bytes = b
        .get(8 + envelope..)
        .ok_or("GeoPackage geometry header is cut off")?;
    let (mp, _) = wkb::read_multipolygon(wkb_bytes).map_err(|e| e.to_string())?;
    Ok(mp)
}

/// Why a footprint geometry is not usable, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("footprint '{reference}' (feature {index}): {problem}{}", .at.map(|(x, y)| format!(" at ({x:.3}, {y:.3})")).unwrap_or_default())]
pub struct InvalidGeometry {
    pub index: usize,
    pub reference: String,
    pub problem: GeometryProblem,
    /// A coordinate at or near the problem.
    pub at: Option<(f64, f64)>,
}

/// Which ring of which polygon of a footprint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RingId {
    pub polygon: usize,
    /// 0 is the exterior, `1 + i` the hole `i`.
    pub ring: usize,
}

impl fmt::Display for RingId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.ring == 0 {
            write!(f, "polygon {} exterior ring", self.polygon)
        } else {
            write!(f, "polygon {} hole {}", self.polygon, self.ring - 1)
        }
    }
}

/// The kinds of invalid footprint geometry [`validate`] reports.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryProblem {
    #[error("footprint has no polygons")]
    Empty,
    #[error("{0}: coordinate is not finite")]
    NonFinite(RingId),
    #[error("{0}: fewer than 3 distinct points")]
    TooFewPoints(RingId),
    #[error("polygon {0}: zero area")]
    ZeroArea(usize),
    #[error("{0}: spike (the ring turns back on itself)")]
    Spike(RingId),
    #[error("{0}: self-intersection")]
    SelfIntersection(RingId),
    #[error("{0} and {1} intersect")]
    RingsIntersect(RingId, RingId),
    #[error("polygon {polygon}: hole {hole} lies outside the exterior ring")]
    HoleOutside { polygon: usize, hole: usize },
    #[error("polygons {0} and {1} overlap or share an edge")]
    PolygonsOverlap(usize, usize),
}

/// Area under which a polygon counts as degenerate, in squared CRS units.
const MIN_AREA: f64 = 1e-6;
/// Turning angle below which a vertex is a spike (radians; about 0.06 degrees).
const SPIKE_ANGLE: f64 = 1e-3;
/// Footprints with more coordinates skip geo's `Validation` pass, which is
/// quadratic (10 s for one 4,000-vertex ring); tetto's own checks above it are
/// near-linear and cover the same rules except interior connectivity.
const GEO_CHECK_MAX_COORDS: usize = 1_000;

/// Checks that a footprint is a valid (OGC simple features) multipolygon, naming
/// the first problem and a coordinate near it. Spikes (a vertex where the ring
/// turns back by more than 179.94 degrees) count as invalid: they break wall
/// construction even when the ring does not touch itself.
pub fn validate(f: &FootprintFeature) -> Result<(), InvalidGeometry> {
    let fail = |problem: GeometryProblem, at: Option<Coord<f64>>| InvalidGeometry {
        index: f.index,
        reference: f.reference.clone(),
        problem,
        at: at.map(|c| (c.x, c.y)),
    };
    if f.geom.0.is_empty() {
        return Err(fail(GeometryProblem::Empty, None));
    }
    for (pi, poly) in f.geom.0.iter().enumerate() {
        let rings: Vec<&LineString<f64>> = std::iter::once(poly.exterior())
            .chain(poly.interiors())
            .collect();
        for (ri, ring) in rings.iter().enumerate() {
            let id = RingId {
                polygon: pi,
                ring: ri,
            };
            if let Some(c) = ring.0.iter().find(|c| !c.x.is_finite() || !c.y.is_finite()) {
                return Err(fail(GeometryProblem::NonFinite(id), Some(*c)));
            }
            let pts = open_ring(ring);
            if pts.len() < 3 {
                return Err(fail(
                    GeometryProblem::TooFewPoints(id),
                    pts.first().copied(),
                ));
            }
            if let Some(v) = spike(&pts) {
                return Err(fail(GeometryProblem::Spike(id), Some(v)));
            }
        }
        for (ri, ring) in rings.iter().enumerate() {
            if let Some(at) = self_intersection(ring) {
                let id = RingId {
                    polygon: pi,
                    ring: ri,
                };
                return Err(fail(GeometryProblem::SelfIntersection(id), Some(at)));
            }
        }
        if poly.unsigned_area() < MIN_AREA
            || Polygon::new(poly.exterior().clone(), vec![]).unsigned_area() < MIN_AREA
        {
            return Err(fail(
                GeometryProblem::ZeroArea(pi),
                poly.exterior().0.first().copied(),
            ));
        }
        for a in 0..rings.len() {
            for b in a + 1..rings.len() {
                if let Some(at) = rings_cross(rings[a], rings[b]) {
                    return Err(fail(
                        GeometryProblem::RingsIntersect(
                            RingId {
                                polygon: pi,
                                ring: a,
                            },
                            RingId {
                                polygon: pi,
                                ring: b,
                            },
                        ),
                        Some(at),
                    ));
                }
            }
        }
        for (h, hole) in poly.interiors().iter().enumerate() {
            let exterior = Polygon::new(poly.exterior().clone(), vec![]);
            if let Some(c) = position_of(hole, &exterior, CoordPos::Outside) {
                return Err(fail(
                    GeometryProblem::HoleOutside {
                        polygon: pi,
                        hole: h,
                    },
                    Some(c),
                ));
            }
            for (g, other) in poly.interiors().iter().enumerate() {
                let other = Polygon::new(other.clone(), vec![]);
                if g != h {
                    if let Some(c) = position_of(hole, &other, CoordPos::Inside) {
                        return Err(fail(
                            GeometryProblem::RingsIntersect(
                                RingId {
                                    polygon: pi,
                                    ring: g + 1,
                                },
                                RingId {
                                    polygon: pi,
                                    ring: h + 1,
                                },
                            ),
                            Some(c),
                        ));
                    }
                }
            }
        }
        let small =
            f.geom.0.iter().map(|p| p.coords_count()).sum::<usize>() <= GEO_CHECK_MAX_COORDS;
        if !small {
            continue;
        }
        if let Err(e) = poly.check_validation() {
            use geo::algorithm::validation::{InvalidPolygon as P, RingRole};
            let ring_index = |r: &RingRole| match r {
                RingRole::Exterior => 0,
                RingRole::Interior(i) => i + 1,
            };
            let problem = match &e {
                P::InteriorRingNotContainedInExteriorRing(RingRole::Interior(h)) => {
                    GeometryProblem::HoleOutside {
                        polygon: pi,
                        hole: *h,
                    }
                }
                P::IntersectingRingsOnALine(a, b) | P::IntersectingRingsOnAnArea(a, b) => {
                    GeometryProblem::RingsIntersect(
                        RingId {
                            polygon: pi,
                            ring: ring_index(a),
                        },
                        RingId {
                            polygon: pi,
                            ring: ring_index(b),
                        },
                    )
                }
                P::SelfIntersection(r) => GeometryProblem::SelfIntersection(RingId {
                    polygon: pi,
                    ring: ring_index(r),
                }),
                P::TooFewPointsInRing(r) => GeometryProblem::TooFewPoints(RingId {
                    polygon: pi,
                    ring: ring_index(r),
                }),
                P::NonFiniteCoord(r, _) => GeometryProblem::NonFinite(RingId {
                    polygon: pi,
                    ring: ring_index(r),
                }),
                P::InteriorRingNotContainedInExteriorRing(RingRole::Exterior) => {
                    GeometryProblem::HoleOutside {
                        polygon: pi,
                        hole: 0,
                    }
                }
            };
            return Err(fail(problem, poly.exterior().0.first().copied()));
        }
    }
    for (i, a) in f.geom.0.iter().enumerate() {
        for (j, b) in f.geom.0.iter().enumerate().skip(i + 1) {
            let (Some(ra), Some(rb)) = (a.bounding_rect(), b.bounding_rect()) else {
                continue;
            };
            if !ra.intersects(&rb) {
                continue;
            }
            let at = rings_cross(a.exterior(), b.exterior())
                .or_else(|| position_of(b.exterior(), a, CoordPos::Inside))
                .or_else(|| position_of(a.exterior(), b, CoordPos::Inside));
            if at.is_some() {
                return Err(fail(GeometryProblem::PolygonsOverlap(i, j), at));
            }
        }
    }
    let small = f.geom.0.iter().map(|p| p.coords_count()).sum::<usize>() <= GEO_CHECK_MAX_COORDS;
    if !small {
        return Ok(());
    }
    if let Err(e) = f.geom.check_validation() {
        use geo::algorithm::validation::InvalidMultiPolygon as M;
        let problem = match e {
            M::ElementsOverlaps(a, b) | M::ElementsTouchOnALine(a, b) => {
                GeometryProblem::PolygonsOverlap(a.0, b.0)
            }
            M::InvalidPolygon(i, _) => GeometryProblem::SelfIntersection(RingId {
                polygon: i.0,
                ring: 0,
            }),
        };
        return Err(fail(problem, None));
    }
    Ok(())
}

/// The first vertex of `ring` whose position relative to `area` is `pos`.
fn position_of(ring: &LineString<f64>, area: &Polygon<f64>, pos: CoordPos) -> Option<Coord<f64>> {
    ring.0
        .iter()
        .find(|c| area.coordinate_position(c) == pos)
        .copied()
}

/// The ring's distinct consecutive points, without the closing repeat.
fn open_ring(ring: &LineString<f64>) -> Vec<Coord<f64>> {
    let mut pts: Vec<Coord<f64>> = Vec::with_capacity(ring.0.len());
    for c in &ring.0 {
        if pts.last() != Some(c) {
            pts.push(*c);
        }
    }
    while pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    pts
}

fn spike(pts: &[Coord<f64>]) -> Option<Coord<f64>> {
    let n = pts.len();
    (0..n).find_map(|i| {
        let prev = pts[(i + n - 1) % n];
        let v = pts[i];
        let next = pts[(i + 1) % n];
        let (ax, ay) = (prev.x - v.x, prev.y - v.y);
        let (bx, by) = (next.x - v.x, next.y - v.y);
        let angle = (ax * by - ay * bx).abs().atan2(ax * bx + ay * by);
        (angle < SPIKE_ANGLE).then_some(v)
    })
}

fn segments(ring: &LineString<f64>) -> Vec<Line<f64>> {
    let pts = open_ring(ring);
    let n = pts.len();
    (0..n)
        .map(|i| Line::new(pts[i], pts[(i + 1) % n]))
        .collect()
}

/// Calls `f(i, j)` (`i < j`) for the segment pairs whose x-ranges overlap, found by a
/// sweep over x (near-linear for footprint rings, where a brute-force pair test is
/// quadratic), and returns the first `Some`.
fn sweep_pairs(
    segs: &[Line<f64>],
    mut f: impl FnMut(usize, usize) -> Option<Coord<f64>>,
) -> Option<Coord<f64>> {
    let min_x = |s: &Line<f64>| s.start.x.min(s.end.x);
    let max_x = |s: &Line<f64>| s.start.x.max(s.end.x);
    let mut order: Vec<usize> = (0..segs.len()).collect();
    order.sort_by(|&a, &b| min_x(&segs[a]).total_cmp(&min_x(&segs[b])).then(a.cmp(&b)));
    for (k, &i) in order.iter().enumerate() {
        let hi = max_x(&segs[i]);
        for &j in &order[k + 1..] {
            if min_x(&segs[j]) > hi {
                break;
            }
            if let Some(c) = f(i.min(j), i.max(j)) {
                return Some(c);
            }
        }
    }
    None
}

/// A point where two non-neighbouring edges of a ring meet, or where neighbouring
/// edges overlap.
fn self_intersection(ring: &LineString<f64>) -> Option<Coord<f64>> {
    let segs = segments(ring);
    let n = segs.len();
    sweep_pairs(&segs, |i, j| {
        let adjacent = j == i + 1 || (i == 0 && j == n - 1);
        match line_intersection(segs[i], segs[j]) {
            Some(LineIntersection::SinglePoint { intersection, .. }) if !adjacent => {
                Some(intersection)
            }
            Some(LineIntersection::Collinear { intersection }) => Some(intersection.start),
            _ => None,
        }
    })
}

/// A proper crossing or shared stretch between two rings (touching at a point is
/// allowed, as in OGC simple features).
fn rings_cross(a: &LineString<f64>, b: &LineString<f64>) -> Option<Coord<f64>> {
    let mut segs = segments(a);
    let na = segs.len();
    segs.extend(segments(b));
    sweep_pairs(&segs, |i, j| {
        if (i < na) == (j < na) {
            return None;
        }
        match line_intersection(segs[i], segs[j]) {
            Some(LineIntersection::SinglePoint {
                intersection,
                is_proper: true,
            }) => Some(intersection),
            Some(LineIntersection::Collinear { intersection })
                if intersection.start != intersection.end =>
            {
                Some(intersection.start)
            }
            _ => None,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::polygon;

    /// A shared data file; missing, it fails the test unless skips are allowed
    /// ([`crate::testing`]).
    fn data(rel: &str) -> Option<PathBuf> {
        crate::testing::require_data(rel)
    }

    fn bgt_opts() -> ReadOptions {
        ReadOptions {
            ref_field: Some("identificatiebagpnd".into()),
            ..Default::default()
        }
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn delft_geojson_and_gpkg_give_the_same_160_valid_footprints() {
        let (Some(gj), Some(gp)) = (
            data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.geojson"),
            data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.gpkg"),
        ) else {
            return;
        };
        let a = read(&gj, &bgt_opts()).unwrap();
        let b = read(&gp, &bgt_opts()).unwrap();
        assert_eq!(a.epsg, Some(28992));
        assert_eq!(b.epsg, Some(28992));
        assert_eq!(a.features.len(), 160);
        assert_eq!(b.features.len(), 160);
        assert_eq!(a.features[0].reference, "503100000018603");
        for (x, y) in a.features.iter().zip(&b.features) {
            assert_eq!(x.reference, y.reference);
            assert_eq!(x.geom, y.geom);
            validate(x).unwrap();
        }
        let holes: usize = a
            .features
            .iter()
            .flat_map(|f| &f.geom.0)
            .map(|p| p.interiors().len())
            .sum();
        assert_eq!(holes, 1);
        let area: f64 = a.features.iter().map(|f| f.geom.unsigned_area()).sum();
        assert!(area > 160.0 * 5.0, "total area {area}");
        assert_eq!(
            a.features[0].attrs.get("bgt_status"),
            Some(&Value::String("bestaand".into()))
        );
        assert_eq!(b.features[0].attrs.get("fid"), Some(&Value::from(1)));
    }

    #[test]
    fn gpkg_reference_defaults_to_primary_key() {
        let Some(gp) = data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.gpkg") else {
            return;
        };
        let f = read(&gp, &ReadOptions::default()).unwrap();
        assert_eq!(f.features[0].reference, "1");
        assert_eq!(f.features[159].reference, "160");
        let e = read(
            &gp,
            &ReadOptions {
                layer: Some("nope".into()),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("footprints_bgt_pand"), "{e}");
    }

    #[test]
    fn france_and_amsterdam_files_without_ids_read_with_index_refs() {
        for (rel, epsg, n) in [
            (
                "france-ignlidarhd-lidarprod/footprints_bdtopo_2d.geojson",
                2154,
                40,
            ),
            ("amsterdam-ahn-bag-bgt/footprints_bag.geojson", 28992, 31),
            ("amsterdam-ahn-bag-bgt/footprints_bgt.geojson", 28992, 31),
        ] {
            let Some(p) = data(rel) else { return };
            let e = read(&p, &ReadOptions::default()).unwrap_err();
            assert!(
                matches!(e, FootprintError::NoReference { ref feature, .. } if feature.index == 0),
                "{e}"
            );
            let f = read(
                &p,
                &ReadOptions {
                    index_as_ref: true,
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(f.epsg, Some(epsg));
            assert_eq!(f.features.len(), n);
            let stem = p.file_stem().unwrap().to_str().unwrap();
            assert_eq!(f.features[3].reference, format!("{stem}/3"));
            for ft in &f.features {
                validate(ft).unwrap_or_else(|e| panic!("{rel}: {e}"));
            }
        }
    }

    #[test]
    fn unknown_ref_field_lists_available_properties() {
        let Some(p) = data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.geojson") else {
            return;
        };
        let e = read(
            &p,
            &ReadOptions {
                ref_field: Some("bag_id".into()),
                ..Default::default()
            },
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("'bag_id'"), "{msg}");
        assert!(msg.contains("identificatiebagpnd"), "{msg}");
        assert!(msg.contains("gml_id"), "{msg}");
    }

    const TWO: &str = r#"{"type":"FeatureCollection","features":[
 {"type":"Feature","id":"B1","properties":{"h":3},"geometry":{"type":"Polygon","coordinates":[[[0,0],[4,0],[4,4],[0,4],[0,0]],[[1,1],[1,2],[2,2],[2,1],[1,1]]]}},
 {"type":"Feature","id":7,"properties":null,"geometry":{"type":"MultiPolygon","coordinates":[[[[10,0,1],[14,0,1],[14,4,1],[10,0,1]]],[[[20,0],[24,0],[24,4],[20,0]]]]}}
]}"#;

    #[test]
    fn geojson_without_crs_is_4326_with_ids_and_holes() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), "two.geojson", TWO);
        let f = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(f.epsg, Some(4326));
        assert_eq!(f.features[0].reference, "B1");
        assert_eq!(f.features[1].reference, "7");
        assert_eq!(f.features[0].geom.0[0].interiors().len(), 1);
        assert_eq!(f.features[0].geom.unsigned_area(), 15.0);
        assert_eq!(f.features[1].geom.0.len(), 2);
        assert_eq!(f.features[0].attrs.get("h"), Some(&Value::from(3)));
        validate(&f.features[0]).unwrap();
        validate(&f.features[1]).unwrap();
    }

    #[test]
    fn crs_names_are_understood() {
        assert_eq!(epsg_from_name("urn:ogc:def:crs:EPSG::28992"), Some(28992));
        assert_eq!(epsg_from_name("urn:ogc:def:crs:EPSG:6.6:2154"), Some(2154));
        assert_eq!(epsg_from_name("EPSG:28992"), Some(28992));
        assert_eq!(
            epsg_from_name("http://www.opengis.net/def/crs/EPSG/0/7415"),
            Some(7415)
        );
        assert_eq!(epsg_from_name("urn:ogc:def:crs:OGC:1.3:CRS84"), Some(4326));
        assert_eq!(epsg_from_name("local"), None);
    }

    #[test]
    fn bad_geojson_inputs_are_named_errors() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();

        let e = read(d.join("missing.geojson"), &ReadOptions::default()).unwrap_err();
        assert!(matches!(e, FootprintError::NotFound { .. }), "{e}");

        let cut = write(d, "cut.geojson", &TWO[..TWO.len() / 2]);
        let msg = read(&cut, &ReadOptions::default()).unwrap_err().to_string();
        assert!(
            msg.contains("cut.geojson") && msg.contains("line 2 column"),
            "{msg}"
        );

        let s = TWO.replace("[14,0,1]", "[\"14\",0,1]");
        let p = write(d, "string.geojson", &s);
        let msg = read(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(
            msg.ends_with("feature 1 ('7'): coordinate is not a number"),
            "{msg}"
        );

        let s = TWO.replace("\"MultiPolygon\"", "\"LineString\"");
        let p = write(d, "line.geojson", &s);
        let msg = read(&p, &ReadOptions::default()).unwrap_err().to_string();
        assert!(
            msg.contains("feature 1 ('7'): unsupported geometry type 'LineString'"),
            "{msg}"
        );

        let s = TWO.replace("\"id\":7,", "");
        let p = write(d, "noid.geojson", &s);
        let e = read(&p, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(&e, FootprintError::NoReference { feature, .. } if feature.index == 1),
            "{e}"
        );

        let s = TWO.replace("\"id\":7", "\"id\":\"B1\"");
        let p = write(d, "dup.geojson", &s);
        let e = read(&p, &ReadOptions::default()).unwrap_err();
        assert!(
            matches!(
                e,
                FootprintError::DuplicateReference {
                    first: 0,
                    second: 1,
                    ..
                }
            ),
            "{e}"
        );

        let s = TWO.replace(
            "{\"type\":\"FeatureCollection\",",
            "{\"type\":\"FeatureCollection\",\"crs\":{\"type\":\"name\",\"properties\":{\"name\":\"urn:ogc:def:crs:EPSG::28992\"}},",
        );
        let p = write(d, "rd.geojson", &s);
        assert_eq!(read(&p, &ReadOptions::default()).unwrap().epsg, Some(28992));
    }

    fn feature(geom: MultiPolygon<f64>) -> FootprintFeature {
        FootprintFeature {
            index: 4,
            reference: "B12".into(),
            geom,
            attrs: Map::new(),
        }
    }

    #[test]
    fn bowtie_is_reported_with_its_crossing_point() {
        let bowtie =
            polygon![(x: 0.0, y: 0.0), (x: 2.0, y: 2.0), (x: 2.0, y: 0.0), (x: 0.0, y: 2.0)];
        let e = validate(&feature(MultiPolygon(vec![bowtie]))).unwrap_err();
        assert_eq!(
            e.problem,
            GeometryProblem::SelfIntersection(RingId {
                polygon: 0,
                ring: 0
            })
        );
        assert_eq!(e.at, Some((1.0, 1.0)));
        assert_eq!(
            e.to_string(),
            "footprint 'B12' (feature 4): polygon 0 exterior ring: self-intersection at (1.000, 1.000)"
        );
    }

    #[test]
    fn large_rings_validate_quickly_and_crossings_are_found() {
        // A 20,000-vertex circle: valid; then with a stretch reversed (two chords
        // that cross): self-intersecting.
        let n = 20_000;
        let mut pts: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                (85_000.0 + 50.0 * a.cos(), 447_000.0 + 50.0 * a.sin())
            })
            .collect();
        let ring = |pts: &[(f64, f64)]| {
            feature(MultiPolygon(vec![Polygon::new(
                LineString::from(pts.to_vec()),
                vec![],
            )]))
        };
        let t = std::time::Instant::now();
        validate(&ring(&pts)).unwrap();
        pts[100..200].reverse();
        let e = validate(&ring(&pts)).unwrap_err();
        assert!(
            matches!(e.problem, GeometryProblem::SelfIntersection(_)),
            "{e}"
        );
        assert!(t.elapsed().as_secs_f64() < 20.0);
    }

    #[test]
    fn degenerate_rings_are_reported() {
        let two = polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 1.0, y: 0.0)];
        let e = validate(&feature(MultiPolygon(vec![two]))).unwrap_err();
        assert!(matches!(e.problem, GeometryProblem::TooFewPoints(_)), "{e}");

        let flat = polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 2.0, y: 0.0), (x: 3.0, y: 0.0)];
        let e = validate(&feature(MultiPolygon(vec![flat]))).unwrap_err();
        assert!(
            matches!(
                e.problem,
                GeometryProblem::Spike(_) | GeometryProblem::ZeroArea(0)
            ),
            "{e}"
        );

        let nan = polygon![(x: 0.0, y: 0.0), (x: f64::NAN, y: 0.0), (x: 1.0, y: 1.0)];
        let e = validate(&feature(MultiPolygon(vec![nan]))).unwrap_err();
        assert!(matches!(e.problem, GeometryProblem::NonFinite(_)), "{e}");

        let spike = polygon![(x: 0.0, y: 0.0), (x: 4.0, y: 0.0), (x: 4.0, y: 4.0), (x: 2.0, y: 4.0), (x: 2.0, y: 9.0), (x: 2.0, y: 4.0), (x: 0.0, y: 4.0)];
        let e = validate(&feature(MultiPolygon(vec![spike]))).unwrap_err();
        assert!(matches!(e.problem, GeometryProblem::Spike(_)), "{e}");
        assert_eq!(e.at, Some((2.0, 9.0)));

        let e = validate(&feature(MultiPolygon(vec![]))).unwrap_err();
        assert_eq!(e.problem, GeometryProblem::Empty);
    }

    #[test]
    fn hole_outside_and_overlapping_parts_are_reported() {
        let p = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]),
            vec![LineString::from(vec![(5.0, 5.0), (6.0, 5.0), (6.0, 6.0)])],
        );
        let e = validate(&feature(MultiPolygon(vec![p]))).unwrap_err();
        assert_eq!(
            e.problem,
            GeometryProblem::HoleOutside {
                polygon: 0,
                hole: 0
            }
        );

        let crossing_hole = Polygon::new(
            LineString::from(vec![(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]),
            vec![LineString::from(vec![
                (1.0, 1.0),
                (5.0, 1.0),
                (5.0, 2.0),
                (1.0, 2.0),
            ])],
        );
        let e = validate(&feature(MultiPolygon(vec![crossing_hole]))).unwrap_err();
        assert!(
            matches!(e.problem, GeometryProblem::RingsIntersect(..)),
            "{e}"
        );
        assert_eq!(e.at, Some((4.0, 1.0)));

        let a = polygon![(x: 0.0, y: 0.0), (x: 4.0, y: 0.0), (x: 4.0, y: 4.0), (x: 0.0, y: 4.0)];
        let b = polygon![(x: 2.0, y: 2.0), (x: 6.0, y: 2.0), (x: 6.0, y: 6.0), (x: 2.0, y: 6.0)];
        let e = validate(&feature(MultiPolygon(vec![a, b]))).unwrap_err();
        assert_eq!(e.problem, GeometryProblem::PolygonsOverlap(0, 1));
    }

    #[test]
    fn gpkg_binary_header_variants() {
        let mp = MultiPolygon(vec![
            polygon![(x: 0.0, y: 0.0), (x: 1.0, y: 0.0), (x: 1.0, y: 1.0)],
        ]);
        let w = wkb::multipolygon_to_ewkb(&mp, None);
        let mut no_env = b"GP\x00\x01".to_vec();
        no_env.extend_from_slice(&28992i32.to_le_bytes());
        no_env.extend_from_slice(&w);
        assert_eq!(gpkg_geometry(&no_env).unwrap(), mp);
        let mut env = b"GP\x00\x03".to_vec(); // little endian, 32-byte envelope
        env.extend_from_slice(&28992i32.to_le_bytes());
        env.extend_from_slice(&[0u8; 32]);
        env.extend_from_slice(&w);
        assert_eq!(gpkg_geometry(&env).unwrap(), mp);
        let empty = b"GP\x00\x11\0\0\0\0".to_vec();
        assert_eq!(gpkg_geometry(&empty).unwrap_err(), "geometry is empty");
        assert!(gpkg_geometry(b"XX\x00\x01\0\0\0\0").is_err());
    }
}
