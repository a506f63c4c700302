//! CityJSON 2.0 and CityJSONSeq writers for reconstructed buildings.
//!
//! Both take [`ExportBuilding`]s one at a time, independent of the database, and
//! write one `Building` per footprint: the footprint as LoD0 `MultiSurface` at the
//! ground height, then one `Solid` per LoD (`"1.2"`, `"1.3"`, `"2.2"`, ...) with
//! semantic surfaces (`RoofSurface`, `WallSurface`, `GroundSurface`; a face with
//! measured [`FaceAttributes`] gets its own surface object carrying its `slope`,
//! `azimuth` and `area`, as the 3D BAG does for roof slope and azimuth). The CityObject id is the footprint reference; the
//! attributes are the building's plus `tetto_id`.
//!
//! Vertices are integers under `transform` (`scale` given, `translate` the floored
//! minimum corner of the first building's footprint, so it is known before any
//! vertex is written). Rings are written open, as CityJSON wants; after rounding,
//! repeated consecutive vertices are dropped, and a ring left with fewer than three
//! is dropped with a warning (a hole) or drops its surface (an exterior).
//!
//! **Memory.** [`CityJsonWriter`] writes each CityObject to `out` as it comes and
//! each new vertex to a temporary file (in [`std::env::temp_dir`], removed when the
//! writer is dropped); [`CityJsonWriter::finish`] appends the vertex array from that
//! file and then `transform` and `metadata` (keys of a JSON object are unordered, so
//! the header can come last, with the real `geographicalExtent`). Vertices are
//! deduplicated through a map of at most [`DEDUP_CAPACITY`] entries that is cleared
//! when full: exact for files up to that many distinct vertices, and for larger files
//! still exact within each building and mostly across neighbours written in order.
//! [`CityJsonSeqWriter`] holds one building at a time: a header line, then one
//! `CityJSONFeature` per building with its own vertex list.
//!
//! Output is deterministic: the same buildings in the same order give the same bytes
//! (serde_json's maps are sorted; the dedup map is never iterated).

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use geo::BoundingRect;
use nalgebra::Point3;
use serde_json::{json, Map, Value};

use crate::geom::model::{ExportBuilding, FaceAttributes};
use crate::geom::SurfaceKind;

/// What went wrong writing CityJSON.
#[derive(Debug, thiserror::Error)]
pub enum CityJsonError {
    #[error("cityjson: write failed")]
    Io(#[from] std::io::Error),
    #[error("cityjson: serialization failed")]
    Json(#[from] serde_json::Error),
    #[error("cityjson: scale {0} is not a positive finite number")]
    Scale(f64),
    #[error("cityjson: building '{reference}': coordinate is not finite")]
    NonFinite { reference: String },
}

/// Entries in the vertex deduplication map before it is cleared (~64 MB).
pub const DEDUP_CAPACITY: usize = 1 << 20;

/// The CityJSON transform: `real = int * scale + translate`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Transform {
    scale: f64,
    translate: [f64; 3],
}

impl Transform {
    fn for_first(b: &ExportBuilding, scale: f64) -> Transform {
        let (x, y) = b
            .footprint
            .bounding_rect()
            .map(|r| (r.min().x, r.min().y))
            .or_else(|| {
                b.lods
                    .iter()
                    .flat_map(|(_, s)| &s.faces)
                    .flat_map(|f| &f.exterior)
                    .next()
                    .map(|p| (p.x, p.y))
            })
            .unwrap_or((0.0, 0.0));
        let z = if b.ground_z.is_finite() {
            b.ground_z.floor()
        } else {
            0.0
        };
        Transform {
            scale,
            translate: [
                if x.is_finite() { x.floor() } else { 0.0 },
                if y.is_finite() { y.floor() } else { 0.0 },
                z,
            ],
        }
    }

    fn quantize(&self, p: [f64; 3]) -> Option<[i64; 3]> {
        let mut q = [0i64; 3];
        for i in 0..3 {
            let v = ((p[i] - self.translate[i]) / self.scale).round();
            if !v.is_finite() || v.abs() > 9.0e15 {
                return None;
            }
            q[i] = v as i64;
        }
        Some(q)
    }

    fn to_json(self) -> Value {
        json!({
            "scale": [self.scale, self.scale, self.scale],
            "translate": self.translate,
        })
    }
}

fn reference_system(epsg: Option<u32>) -> Option<String> {
    epsg.map(|e| format!("https://www.opengis.net/def/crs/EPSG/0/{e}"))
}

/// Where a building's vertices go: returns the index of a quantized vertex.
trait VertexSink {
    fn index(&mut self, v: [i64; 3]) -> Result<usize, CityJsonError>;
}

/// The semantic surface object of a measured face: its type and measurements, under
/// `tetto.surface`'s column names.
fn measured_surface(a: &FaceAttributes) -> Value {
    let mut s = Map::new();
    s.insert("type".into(), Value::from(a.kind.as_str()));
    s.insert("area".into(), Value::from(a.area));
    s.insert("slope".into(), Value::from(a.slope_deg));
    if let Some(az) = a.azimuth_deg {
        s.insert("azimuth".into(), Value::from(az));
    }
    Value::Object(s)
}

/// Builds a building's CityObject, asking `sink` for vertex indices.
fn city_object(
    b: &ExportBuilding,
    t: &Transform,
    sink: &mut dyn VertexSink,
) -> Result<Value, CityJsonError> {
    let non_finite = || CityJsonError::NonFinite {
        reference: b.reference.clone(),
    };
    let mut ring_ids =
        |ring: &mut dyn Iterator<Item = [f64; 3]>| -> Result<Vec<usize>, CityJsonError> {
            let mut ids: Vec<usize> = Vec::new();
            for p in ring {
                let q = t.quantize(p).ok_or_else(non_finite)?;
                let i = sink.index(q)?;
                if ids.last() != Some(&i) {
                    ids.push(i);
                }
            }
            while ids.len() > 1 && ids.first() == ids.last() {
                ids.pop();
            }
            Ok(ids)
        };

    let mut geometry = Vec::new();
    let mut lod0 = Vec::new();
    for poly in &b.footprint.0 {
        let mut rings = Vec::new();
        for (ri, ring) in std::iter::once(poly.exterior())
            .chain(poly.interiors())
            .enumerate()
        {
            let ids = ring_ids(&mut ring.0.iter().map(|c| [c.x, c.y, b.ground_z]))?;
            if ids.len() >= 3 {
                rings.push(ids);
            } else if ri == 0 {
                break;
            }
        }
        if !rings.is_empty() {
            lod0.push(rings);
        }
    }
    if !lod0.is_empty() {
        geometry.push(json!({"type": "MultiSurface", "lod": "0", "boundaries": lod0}));
    }

    for (lod, solid) in &b.lods {
        let kinds = [SurfaceKind::Roof, SurfaceKind::Wall, SurfaceKind::Ground];
        let mut surfaces: Vec<Value> = Vec::new();
        let mut kind_slot: [Option<usize>; 3] = [None; 3];
        let mut shell = Vec::new();
        let mut values = Vec::new();
        for (fi, face) in solid.faces.iter().enumerate() {
            let mut rings = Vec::new();
            for (ri, ring) in std::iter::once(&face.exterior)
                .chain(&face.interiors)
                .enumerate()
            {
                let ids = ring_ids(&mut ring.iter().map(|p: &Point3<f64>| [p.x, p.y, p.z]))?;
                if ids.len() >= 3 {
                    rings.push(ids);
                } else if ri == 0 {
                    tracing::warn!(building = %b.reference, lod = %lod, face = fi,
                        "face collapses at the output precision; dropped");
                    rings.clear();
                    break;
                } else {
                    tracing::warn!(building = %b.reference, lod = %lod, face = fi, hole = ri - 1,
                        "hole collapses at the output precision; dropped");
                }
            }
            if rings.is_empty() {
                continue;
            }
            let own = b
                .face_attributes
                .iter()
                .find(|a| a.lod == *lod && a.face == fi);
            let slot = match own {
                Some(a) => {
                    surfaces.push(measured_surface(&a.attributes));
                    surfaces.len() - 1
                }
                None => {
                    let k = kinds.iter().position(|k| *k == face.kind).unwrap_or(0);
                    *kind_slot[k].get_or_insert_with(|| {
                        surfaces.push(json!({"type": face.kind.as_str()}));
                        surfaces.len() - 1
                    })
                }
            };
            shell.push(rings);
            values.push(slot);
        }
        if shell.is_empty() {
            continue;
        }
        geometry.push(json!({
            "type": "Solid",
            "lod": lod,
            "boundaries": [shell],
            "semantics": {"surfaces": surfaces, "values": [values]},
        }));
    }

    let mut attributes = b.attributes.clone();
    attributes
        .entry("tetto_id")
        .or_insert_with(|| Value::from(b.id));
    Ok(json!({
        "type": "Building",
        "attributes": attributes,
        "geometry": geometry,
    }))
}

/// Bounds of the written vertices, for `geographicalExtent`.
#[derive(Debug, Clone, Copy)]
struct Extent {
    min: [i64; 3],
    max: [i64; 3],
}

impl Extent {
    fn empty() -> Extent {
        Extent {
            min: [i64::MAX; 3],
            max: [i64::MIN; 3],
        }
    }
    fn add(&mut self, v: [i64; 3]) {
        for ((lo, hi), x) in self.min.iter_mut().zip(&mut self.max).zip(v) {
            *lo = (*lo).min(x);
            *hi = (*hi).max(x);
        }
    }
    fn to_json(self, t: &Transform) -> Option<Value> {
        if self.min[0] > self.max[0] {
            return None;
        }
        let r = |v: i64, i: usize| v as f64 * t.scale + t.translate[i];
        Some(json!([
            r(self.min[0], 0),
            r(self.min[1], 1),
            r(self.min[2], 2),
            r(self.max[0], 0),
            r(self.max[1], 1),
            r(self.max[2], 2)
        ]))
    }
}

/// A temporary file removed on drop.
struct TempFile {
    path: PathBuf,
    file: BufWriter<File>,
}

impl TempFile {
    fn create() -> std::io::Result<TempFile> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let dir = std::env::temp_dir();
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = dir.join(format!(
                "tetto-cityjson-{}-{n}.vertices",
                std::process::id()
            ));
            match File::options()
                .read(true)
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(f) => {
                    return Ok(TempFile {
                        path,
                        file: BufWriter::with_capacity(1 << 16, f),
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The file-wide vertex list: dedup map plus the temporary file.
struct FileVertices {
    map: HashMap<[i64; 3], usize>,
    count: usize,
    tmp: TempFile,
    extent: Extent,
}

impl VertexSink for FileVertices {
    fn index(&mut self, v: [i64; 3]) -> Result<usize, CityJsonError> {
        if let Some(&i) = self.map.get(&v) {
            return Ok(i);
        }
        if self.map.len() >= DEDUP_CAPACITY {
            self.map.clear();
        }
        let i = self.count;
        if i > 0 {
            self.tmp.file.write_all(b",")?;
        }
        write!(self.tmp.file, "[{},{},{}]", v[0], v[1], v[2])?;
        self.map.insert(v, i);
        self.count += 1;
        self.extent.add(v);
        Ok(i)
    }
}

/// Streaming CityJSON 2.0 writer (see the module doc for the memory layout).
pub struct CityJsonWriter<W: Write> {
    out: W,
    epsg: Option<u32>,
    scale: f64,
    transform: Option<Transform>,
    vertices: FileVertices,
    objects: usize,
}

impl<W: Write> CityJsonWriter<W> {
    /// Starts a file; `scale` is the transform scale (0.001 = millimetres).
    pub fn new(mut out: W, epsg: Option<u32>, scale: f64) -> Result<Self, CityJsonError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(CityJsonError::Scale(scale));
        }
        out.write_all(br#"{"type":"CityJSON","version":"2.0","CityObjects":{"#)?;
        Ok(CityJsonWriter {
            out,
            epsg,
            scale,
            transform: None,
            vertices: FileVertices {
                map: HashMap::new(),
                count: 0,
                tmp: TempFile::create()?,
                extent: Extent::empty(),
            },
            objects: 0,
        })
    }

    /// Writes one building.
    pub fn add(&mut self, b: &ExportBuilding) -> Result<(), CityJsonError> {
        let t = *self
            .transform
            .get_or_insert_with(|| Transform::for_first(b, self.scale));
        let obj = city_object(b, &t, &mut self.vertices)?;
        if self.objects > 0 {
            self.out.write_all(b",")?;
        }
        serde_json::to_writer(&mut self.out, &b.reference)?;
        self.out.write_all(b":")?;
        serde_json::to_writer(&mut self.out, &obj)?;
        self.objects += 1;
        Ok(())
    }

    /// Appends vertices, transform and metadata, and returns the output.
    pub fn finish(mut self) -> Result<W, CityJsonError> {
        self.out.write_all(br#"},"vertices":["#)?;
        let tmp = &mut self.vertices.tmp;
        tmp.file.flush()?;
        let f = tmp.file.get_mut();
        f.seek(SeekFrom::Start(0))?;
        std::io::copy(&mut BufReader::new(Read::by_ref(f)), &mut self.out)?;
        let t = self.transform.unwrap_or(Transform {
            scale: self.scale,
            translate: [0.0; 3],
        });
        let mut metadata = Map::new();
        if let Some(rs) = reference_system(self.epsg) {
            metadata.insert("referenceSystem".into(), Value::from(rs));
        }
        if let Some(e) = self.vertices.extent.to_json(&t) {
            metadata.insert("geographicalExtent".into(), e);
        }
        self.out.write_all(br#"],"transform":"#)?;
        serde_json::to_writer(&mut self.out, &t.to_json())?;
        self.out.write_all(br#","metadata":"#)?;
        serde_json::to_writer(&mut self.out, &metadata)?;
        self.out.write_all(b"}\n")?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// One feature's own vertex list.
#[derive(Default)]
struct LocalVertices {
    map: HashMap<[i64; 3], usize>,
    list: Vec<[i64; 3]>,
}

impl VertexSink for LocalVertices {
    fn index(&mut self, v: [i64; 3]) -> Result<usize, CityJsonError> {
        let next = self.list.len();
        let i = *self.map.entry(v).or_insert(next);
        if i == next {
            self.list.push(v);
        }
        Ok(i)
    }
}

/// CityJSONSeq (`.city.jsonl`) writer: a header line, then one `CityJSONFeature`
/// line per building. The header is written with the first building (its
/// footprint fixes `translate`) or by [`CityJsonSeqWriter::finish`] if none came.
pub struct CityJsonSeqWriter<W: Write> {
    out: W,
    epsg: Option<u32>,
    scale: f64,
    transform: Option<Transform>,
}

impl<W: Write> CityJsonSeqWriter<W> {
    pub fn new(out: W, epsg: Option<u32>, scale: f64) -> Result<Self, CityJsonError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(CityJsonError::Scale(scale));
        }
        Ok(CityJsonSeqWriter {
            out,
            epsg,
            scale,
            transform: None,
        })
    }

    fn header(&mut self, t: Transform) -> Result<(), CityJsonError> {
        let mut metadata = Map::new();
        if let Some(rs) = reference_system(self.epsg) {
            metadata.insert("referenceSystem".into(), Value::from(rs));
        }
        let header = json!({
            "type": "CityJSON",
            "version": "2.0",
            "transform": t.to_json(),
            "metadata": metadata,
            "CityObjects": {},
            "vertices": [],
        });
        serde_json::to_writer(&mut self.out, &header)?;
        self.out.write_all(b"\n")?;
        self.transform = Some(t);
        Ok(())
    }

    /// Writes one building as a `CityJSONFeature` line.
    pub fn add(&mut self, b: &ExportBuilding) -> Result<(), CityJsonError> {
        let t = match self.transform {
            Some(t) => t,
            None => {
                let t = Transform::for_first(b, self.scale);
                self.header(t)?;
                t
            }
        };
        let mut local = LocalVertices::default();
        let obj = city_object(b, &t, &mut local)?;
        let mut objects = Map::new();
        objects.insert(b.reference.clone(), obj);
        let feature = json!({
            "type": "CityJSONFeature",
            "id": b.reference,
            "CityObjects": objects,
            "vertices": local.list,
        });
        serde_json::to_writer(&mut self.out, &feature)?;
        self.out.write_all(b"\n")?;
        Ok(())
    }

    /// Writes the header if no building came, flushes and returns the output.
    pub fn finish(mut self) -> Result<W, CityJsonError> {
        if self.transform.is_none() {
            let t = Transform {
                scale: self.scale,
                translate: [0.0; 3],
            };
            self.header(t)?;
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geom::model::LodFaceAttributes;
    use crate::geom::{Face, Solid};
    use geo::polygon;
    use geo::MultiPolygon;
    use std::path::Path;

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    fn face(kind: SurfaceKind, pts: &[(f64, f64, f64)]) -> Face {
        Face {
            kind,
            exterior: pts.iter().map(|&(x, y, z)| p(x, y, z)).collect(),
            interiors: vec![],
        }
    }

    /// A closed, outward-oriented box or gable house on the footprint
    /// `(x0, y0)-(x0+w, y0+d)`, walls up to `eave`, ridge along x at `ridge`.
    pub(crate) fn house(x0: f64, y0: f64, w: f64, d: f64, eave: f64, ridge: f64) -> Solid {
        use SurfaceKind::*;
        let (x1, y1, ym) = (x0 + w, y0 + d, y0 + d / 2.0);
        let g = 0.0;
        let mut faces = vec![face(
            Ground,
            &[(x0, y0, g), (x0, y1, g), (x1, y1, g), (x1, y0, g)],
        )];
        if ridge > eave {
            faces.extend([
                face(
                    Wall,
                    &[(x0, y0, g), (x1, y0, g), (x1, y0, eave), (x0, y0, eave)],
                ),
                face(
                    Wall,
                    &[(x1, y1, g), (x0, y1, g), (x0, y1, eave), (x1, y1, eave)],
                ),
                face(
                    Wall,
                    &[
                        (x1, y0, g),
                        (x1, y1, g),
                        (x1, y1, eave),
                        (x1, ym, ridge),
                        (x1, y0, eave),
                    ],
                ),
                face(
                    Wall,
                    &[
                        (x0, y1, g),
                        (x0, y0, g),
                        (x0, y0, eave),
                        (x0, ym, ridge),
                        (x0, y1, eave),
                    ],
                ),
                face(
                    Roof,
                    &[
                        (x0, y0, eave),
                        (x1, y0, eave),
                        (x1, ym, ridge),
                        (x0, ym, ridge),
                    ],
                ),
                face(
                    Roof,
                    &[
                        (x1, y1, eave),
                        (x0, y1, eave),
                        (x0, ym, ridge),
                        (x1, ym, ridge),
                    ],
                ),
            ]);
        } else {
            faces.extend([
                face(
                    Wall,
                    &[(x0, y0, g), (x1, y0, g), (x1, y0, eave), (x0, y0, eave)],
                ),
                face(
                    Wall,
                    &[(x1, y0, g), (x1, y1, g), (x1, y1, eave), (x1, y0, eave)],
                ),
                face(
                    Wall,
                    &[(x1, y1, g), (x0, y1, g), (x0, y1, eave), (x1, y1, eave)],
                ),
                face(
                    Wall,
                    &[(x0, y1, g), (x0, y0, g), (x0, y0, eave), (x0, y1, eave)],
                ),
                face(
                    Roof,
                    &[
                        (x0, y0, eave),
                        (x1, y0, eave),
                        (x1, y1, eave),
                        (x0, y1, eave),
                    ],
                ),
            ]);
        }
        Solid { faces }
    }

    pub(crate) fn buildings() -> Vec<ExportBuilding> {
        let bx = house(85000.0, 447000.0, 10.0, 8.0, 6.0, 6.0);
        let gable = house(85010.0, 447000.0, 6.0, 8.0, 5.0, 9.0);
        let lod12 = house(85010.0, 447000.0, 6.0, 8.0, 7.0, 7.0);
        // The south roof: 4 m rise over 4 m, 45 degrees, azimuth 180.
        let roof_face_5 = crate::geom::model::face_attributes(&gable.faces[5]);
        let mut attributes = Map::new();
        attributes.insert("roof_type".into(), Value::from("slanted"));
        vec![
            ExportBuilding {
                id: 1,
                reference: "box".into(),
                footprint: MultiPolygon(vec![polygon![
                    (x: 85000.0, y: 447000.0), (x: 85010.0, y: 447000.0),
                    (x: 85010.0, y: 447008.0), (x: 85000.0, y: 447008.0)
                ]]),
                ground_z: 0.0,
                lods: vec![("1.2".into(), bx.clone()), ("2.2".into(), bx)],
                attributes: Map::new(),
                face_attributes: vec![],
            },
            ExportBuilding {
                id: 2,
                reference: "gable".into(),
                footprint: MultiPolygon(vec![polygon![
                    (x: 85010.0, y: 447000.0), (x: 85016.0, y: 447000.0),
                    (x: 85016.0, y: 447008.0), (x: 85010.0, y: 447008.0)
                ]]),
                ground_z: 0.0,
                lods: vec![("1.2".into(), lod12), ("2.2".into(), gable)],
                attributes,
                face_attributes: vec![LodFaceAttributes {
                    lod: "2.2".into(),
                    face: 5,
                    attributes: roof_face_5,
                }],
            },
        ]
    }

    fn write_city_json(bs: &[ExportBuilding]) -> Vec<u8> {
        let mut w = CityJsonWriter::new(Vec::new(), Some(28992), 0.001).unwrap();
        for b in bs {
            w.add(b).unwrap();
        }
        w.finish().unwrap()
    }

    #[test]
    fn city_json_has_buildings_semantics_and_shared_vertices() {
        let bytes = write_city_json(&buildings());
        let v: Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(v["type"], "CityJSON");
        assert_eq!(v["version"], "2.0");
        assert_eq!(
            v["metadata"]["referenceSystem"],
            "https://www.opengis.net/def/crs/EPSG/0/28992"
        );
        assert_eq!(v["transform"]["translate"], json!([85000.0, 447000.0, 0.0]));
        let gable = &v["CityObjects"]["gable"];
        assert_eq!(gable["type"], "Building");
        assert_eq!(gable["attributes"]["roof_type"], "slanted");
        assert_eq!(gable["attributes"]["tetto_id"], 2);
        let geoms = gable["geometry"].as_array().unwrap();
        assert_eq!(geoms.len(), 3);
        assert_eq!(geoms[0]["lod"], "0");
        assert_eq!(geoms[2]["lod"], "2.2");
        let shell = geoms[2]["boundaries"][0].as_array().unwrap();
        assert_eq!(shell.len(), 7);
        let surfaces = geoms[2]["semantics"]["surfaces"].as_array().unwrap();
        let values = geoms[2]["semantics"]["values"][0].as_array().unwrap();
        assert_eq!(values.len(), 7);
        let kind_of = |i: usize| surfaces[values[i].as_u64().unwrap() as usize]["type"].clone();
        assert_eq!(kind_of(0), "GroundSurface");
        assert_eq!(kind_of(1), "WallSurface");
        assert_eq!(kind_of(5), "RoofSurface");
        let own = &surfaces[values[5].as_u64().unwrap() as usize];
        assert!(
            (own["slope"].as_f64().unwrap() - 45.0).abs() < 1e-9,
            "{own}"
        );
        assert!(
            (own["azimuth"].as_f64().unwrap() - 180.0).abs() < 1e-9,
            "{own}"
        );
        assert!(
            (own["area"].as_f64().unwrap() - 24.0 * 2f64.sqrt()).abs() < 1e-9,
            "{own}"
        );
        assert_eq!(kind_of(6), "RoofSurface");
        assert_ne!(values[5], values[6]);
        // Box: 8 corners. The gable LoD1.2 block adds 6 (two ground corners are the
        // box's), the LoD2.2 gable 4 eave and 2 ridge corners.
        let verts = v["vertices"].as_array().unwrap();
        assert_eq!(verts.len(), 8 + 6 + 6);
        let ext = v["metadata"]["geographicalExtent"].as_array().unwrap();
        assert_eq!(ext[3], 85016.0);
        assert_eq!(ext[5], 9.0);
    }

    #[test]
    fn city_json_is_deterministic() {
        assert_eq!(write_city_json(&buildings()), write_city_json(&buildings()));
    }

    #[test]
    fn city_json_seq_features_have_local_vertices() {
        let mut w = CityJsonSeqWriter::new(Vec::new(), Some(28992), 0.001).unwrap();
        for b in buildings() {
            w.add(&b).unwrap();
        }
        let bytes = w.finish().unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let lines: Vec<Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0]["type"], "CityJSON");
        assert_eq!(lines[0]["vertices"], json!([]));
        assert_eq!(lines[1]["type"], "CityJSONFeature");
        assert_eq!(lines[1]["id"], "box");
        assert_eq!(lines[1]["vertices"].as_array().unwrap().len(), 8);
        assert_eq!(lines[2]["vertices"].as_array().unwrap().len(), 14);
    }

    #[test]
    fn collapsed_face_is_dropped_not_written_degenerate() {
        let mut b = buildings().remove(0);
        b.lods.truncate(1);
        b.lods[0].1.faces.push(face(
            SurfaceKind::Roof,
            &[
                (85000.0, 447000.0, 6.0),
                (85000.0001, 447000.0, 6.0),
                (85000.0, 447000.0001, 6.0),
            ],
        ));
        let v: Value = serde_json::from_slice(&write_city_json(&[b])).unwrap();
        let shell = v["CityObjects"]["box"]["geometry"][1]["boundaries"][0]
            .as_array()
            .unwrap()
            .len();
        assert_eq!(shell, 6);
    }

    /// cjval (`cargo install cjval`); missing, it fails the test unless skips are
    /// allowed ([`crate::testing`]).
    fn cjval() -> Option<PathBuf> {
        crate::testing::require_tool("cjval")
    }

    /// Runs `cjval --report` on a file (or on stdin) and returns its JSON reports.
    fn cjval_reports(cjval: &Path, file: Option<&Path>, stdin: &[u8]) -> (bool, String) {
        use std::process::{Command, Stdio};
        let mut cmd = Command::new(cjval);
        cmd.arg("--report");
        if let Some(f) = file {
            cmd.arg(f);
        }
        let mut child = cmd
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut input = child.stdin.take().unwrap();
        input.write_all(stdin).unwrap();
        drop(input);
        let out = child.wait_with_output().unwrap();
        let report = String::from_utf8_lossy(&out.stdout).to_string();
        let all = report.clone() + &String::from_utf8_lossy(&out.stderr);
        (out.status.success(), all)
    }

    fn assert_valid_without_warnings(ok: bool, report: &str) {
        assert!(ok, "{report}");
        let reports: Vec<Value> = serde_json::Deserializer::from_str(report)
            .into_iter::<Value>()
            .map(|r| r.unwrap_or_else(|e| panic!("{e}: {report}")))
            .collect();
        assert!(!reports.is_empty(), "{report}");
        for r in reports {
            assert_eq!(r["valid"], true, "{report}");
            assert_eq!(r["has_warnings"], false, "{report}");
        }
    }

    #[test]
    fn box_and_gable_house_pass_cjval() {
        let Some(cjval) = cjval() else {
            return;
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("houses.city.json");
        std::fs::write(&path, write_city_json(&buildings())).unwrap();
        let (ok, report) = cjval_reports(&cjval, Some(&path), b"");
        assert_valid_without_warnings(ok, &report);
    }

    #[test]
    fn box_and_gable_house_seq_passes_cjval() {
        let Some(cjval) = cjval() else {
            return;
        };
        let mut w = CityJsonSeqWriter::new(Vec::new(), Some(28992), 0.001).unwrap();
        for b in buildings() {
            w.add(&b).unwrap();
        }
        let bytes = w.finish().unwrap();
        let (ok, report) = cjval_reports(&cjval, None, &bytes);
        assert_valid_without_warnings(ok, &report);
    }

    /// A footprint extruded to a flat-roofed prism, outward oriented, holes kept.
    fn prism(fp: &MultiPolygon<f64>, ground: f64, top: f64) -> Solid {
        use geo::orient::{Direction, Orient};
        let mut faces = Vec::new();
        for poly in &fp.orient(Direction::Default).0 {
            let ring = |r: &geo::LineString<f64>, z: f64| -> Vec<Point3<f64>> {
                let mut v: Vec<Point3<f64>> = r.0.iter().map(|c| p(c.x, c.y, z)).collect();
                v.pop();
                v
            };
            let rev = |mut v: Vec<Point3<f64>>| {
                v.reverse();
                v
            };
            faces.push(Face {
                kind: SurfaceKind::Ground,
                exterior: rev(ring(poly.exterior(), ground)),
                interiors: poly
                    .interiors()
                    .iter()
                    .map(|h| rev(ring(h, ground)))
                    .collect(),
            });
            faces.push(Face {
                kind: SurfaceKind::Roof,
                exterior: ring(poly.exterior(), top),
                interiors: poly.interiors().iter().map(|h| ring(h, top)).collect(),
            });
            for r in std::iter::once(poly.exterior()).chain(poly.interiors()) {
                for w in r.0.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    faces.push(face(
                        SurfaceKind::Wall,
                        &[
                            (a.x, a.y, ground),
                            (b.x, b.y, ground),
                            (b.x, b.y, top),
                            (a.x, a.y, top),
                        ],
                    ));
                }
            }
        }
        Solid { faces }
    }

    #[test]
    fn delft_footprints_as_prisms_pass_cjval() {
        let (Some(path), Some(cjval)) = (
            crate::testing::require_data("delft-3dfier-ahn3-bgt/footprints_bgt_pand.geojson"),
            cjval(),
        ) else {
            return;
        };
        let opts = crate::io::footprints::ReadOptions {
            ref_field: Some("identificatiebagpnd".into()),
            ..Default::default()
        };
        let file = crate::io::footprints::read(&path, &opts).unwrap();
        let buildings: Vec<ExportBuilding> = file
            .features
            .iter()
            .map(|f| ExportBuilding {
                id: f.index as i64,
                reference: f.reference.clone(),
                footprint: f.geom.clone(),
                ground_z: -0.5,
                lods: vec![(
                    "1.2".into(),
                    prism(&f.geom, -0.5, 8.0 + (f.index % 7) as f64),
                )],
                attributes: f.attrs.clone(),
                face_attributes: vec![],
            })
            .collect();
        let bytes = write_city_json(&buildings);
        let v: Value = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(v["CityObjects"].as_object().unwrap().len(), 160);
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("delft.city.json");
        std::fs::write(&out, &bytes).unwrap();
        let (ok, report) = cjval_reports(&cjval, Some(&out), b"");
        assert_valid_without_warnings(ok, &report);
    }

    #[test]
    fn cjval_catches_a_broken_file() {
        let Some(cjval) = cjval() else {
            return;
        };
        let text = String::from_utf8(write_city_json(&buildings())).unwrap();
        let broken = text.replace("\"RoofSurface\"", "\"RooofSurface\"");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("broken.city.json");
        std::fs::write(&path, broken).unwrap();
        let (_, report) = cjval_reports(&cjval, Some(&path), b"");
        assert!(report.contains("\"valid\": false"), "{report}");
    }
}
