//! Town files: `points.laz` (LAS 1.2, point format 1, GeoTIFF CRS keys),
//! `footprints.geojson` (with the legacy `crs` member) and `truth.json`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use geo::MultiPolygon;
use serde_json::{json, Value};

use crate::geom::LidarPoint;

use super::model::{SynthBuilding, Tree};
use super::terrain::{TerrainKind, TERRAIN_BASE_M};
use super::{PointCounts, SynthError, TownParams};

/// Where the town files went and how many points were written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TownFiles {
    pub points: PathBuf,
    pub footprints: PathBuf,
    pub truth: PathBuf,
    /// The DTM GeoTIFF (`dtm.tif`), or its tiles.
    pub dtm: Vec<PathBuf>,
    pub point_count: u64,
}

/// Points handed to the LAZ writer at once: five LAZ chunks, which the parallel
/// compressor spreads over the cores (about 35 MB of points in flight).
const LAZ_BATCH_POINTS: usize = 250_000;

/// LAZ output that takes points one at a time, so a town never has to be in memory.
pub struct LazSink {
    writer: las::Writer<BufWriter<File>>,
    path: PathBuf,
    pulses: u64,
    count: u64,
    pending: Vec<las::Point>,
}

impl LazSink {
    /// Opens `path` for points of a town whose south-west corner is `origin`, which
    /// sets the coordinate offsets (rounded down to 100 m; scale 1 mm).
    pub fn create(path: &Path, epsg: u32, origin: (f64, f64)) -> Result<Self, SynthError> {
        let las_err = |source| SynthError::Las {
            path: path.to_path_buf(),
            source,
        };
        let mut b = las::Builder::from((1, 2));
        b.point_format = las::point::Format::new(1).map_err(las_err)?;
        b.point_format.is_compressed = true;
        let offset = |v: f64| {
            if v.is_finite() {
                (v / 100.0).floor() * 100.0
            } else {
                0.0
            }
        };
        b.transforms = las::Vector {
            x: las::Transform {
                scale: 0.001,
                offset: offset(origin.0),
            },
            y: las::Transform {
                scale: 0.001,
                offset: offset(origin.1),
            },
            z: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
        };
        // a fixed date (none) keeps the bytes the same for the same seed
        b.date = None;
        b.generating_software = "tetto synth".to_string();
        b.system_identifier = "tetto synthetic town".to_string();
        b.vlrs.push(geokey_vlr(epsg)?);
        let header = b.into_header().map_err(las_err)?;
        let writer = las::Writer::from_path(path, header).map_err(las_err)?;
        Ok(LazSink {
            writer,
            path: path.to_path_buf(),
            pulses: 0,
            count: 0,
            pending: Vec::with_capacity(LAZ_BATCH_POINTS),
        })
    }

    /// Appends one point; a pulse starts at each first return, and all returns of a
    /// pulse share its GPS time (10 microseconds apart, a 100 kHz scanner).
    pub fn push(&mut self, p: &LidarPoint) -> Result<(), SynthError> {
        if p.return_number <= 1 {
            self.pulses += 1;
        }
        let las_err = |source| SynthError::Las {
            path: self.path.clone(),
            source,
        };
        let point = las::Point {
            x: p.x,
            y: p.y,
            z: p.z,
            return_number: p.return_number,
            number_of_returns: p.number_of_returns,
            classification: las::point::Classification::new(p.class).map_err(las_err)?,
            gps_time: Some(self.pulses as f64 * 1e-5),
            ..Default::default()
        };
        self.pending.push(point);
        self.count += 1;
        if self.pending.len() >= LAZ_BATCH_POINTS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), SynthError> {
        let las_err = |source| SynthError::Las {
            path: self.path.clone(),
            source,
        };
        let slab = las::PointDataBuilder::new()
            .for_header(self.writer.header())
            .build_from_points(self.pending.drain(..))
            .map_err(las_err)?;
        self.writer.write_points(&slab).map_err(las_err)
    }

    /// Closes the file and returns the number of points written.
    pub fn finish(mut self) -> Result<u64, SynthError> {
        self.flush()?;
        self.writer.close().map_err(|source| SynthError::Las {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.count)
    }
}

/// The GeoKeyDirectoryTag VLR (LASF_Projection 34735) naming a projected EPSG CRS in
/// metres: GTModelType = projected, ProjectedCSType = `epsg`, linear and vertical
/// units = metre.
pub(crate) fn geokey_vlr(epsg: u32) -> Result<las::Vlr, SynthError> {
    let code = u16::try_from(epsg).map_err(|_| SynthError::Epsg(epsg))?;
    let keys: [(u16, u16); 4] = [(1024, 1), (3072, code), (3076, 9001), (4099, 9001)];
    let mut words: Vec<u16> = vec![1, 1, 0, keys.len() as u16];
    for (id, value) in keys {
        words.extend([id, 0, 1, value]);
    }
    Ok(las::Vlr {
        user_id: "LASF_Projection".to_string(),
        record_id: 34735,
        description: "GeoKeyDirectoryTag".to_string(),
        data: words.iter().flat_map(|w| w.to_le_bytes()).collect(),
    })
}

fn create(path: &Path) -> Result<BufWriter<File>, SynthError> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|source| SynthError::Io {
            path: path.to_path_buf(),
            source,
        })
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SynthError + '_ {
    move |source| SynthError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn json_err(path: &Path) -> impl Fn(serde_json::Error) -> SynthError + '_ {
    move |source| SynthError::Json {
        path: path.to_path_buf(),
        source,
    }
}

/// The footprints as a GeoJSON FeatureCollection with `ref`, `kind` and `roof_type`
/// properties, written feature by feature.
pub(crate) fn write_footprints(
    path: &Path,
    buildings: &[SynthBuilding],
    epsg: u32,
) -> Result<(), SynthError> {
    let mut w = create(path)?;
    let head =
        json!({"type": "name", "properties": {"name": format!("urn:ogc:def:crs:EPSG::{epsg}")}});
    write!(
        w,
        "{{\"type\":\"FeatureCollection\",\"crs\":{head},\"features\":["
    )
    .map_err(io_err(path))?;
    for (i, b) in buildings.iter().enumerate() {
        let feature = json!({
            "type": "Feature",
            "properties": {
                "ref": b.reference,
                "kind": b.kind.as_str(),
                "roof_type": b.roof_type.as_str(),
            },
            "geometry": {"type": "MultiPolygon", "coordinates": coordinates(&b.footprint)},
        });
        let sep = if i == 0 { "\n" } else { ",\n" };
        w.write_all(sep.as_bytes()).map_err(io_err(path))?;
        serde_json::to_writer(&mut w, &feature).map_err(json_err(path))?;
    }
    w.write_all(b"\n]}\n").map_err(io_err(path))?;
    w.flush().map_err(io_err(path))
}

fn coordinates(mp: &MultiPolygon<f64>) -> Value {
    let ring =
        |ls: &geo::LineString<f64>| -> Value { ls.0.iter().map(|c| json!([c.x, c.y])).collect() };
    mp.0.iter()
        .map(|p| {
            std::iter::once(p.exterior())
                .chain(p.interiors())
                .map(ring)
                .collect::<Value>()
        })
        .collect()
}

/// Everything `truth.json` needs.
pub(crate) struct TruthInput<'a> {
    pub params: &'a TownParams,
    pub buildings: &'a [SynthBuilding],
    pub counts: &'a [PointCounts],
    pub trees: &'a [Tree],
}

/// `truth.json`: the town parameters, the terrain function, and per building its
/// ref, kind, roof type, heights, wings, details, gap and point counts.
pub(crate) fn write_truth(path: &Path, t: &TruthInput<'_>) -> Result<(), SynthError> {
    let p = t.params;
    let terrain = match p.terrain {
        TerrainKind::Flat => json!({"kind": "flat", "base_m": TERRAIN_BASE_M}),
        TerrainKind::Slope {
            grade,
            direction_deg,
        } => {
            json!({"kind": "slope", "base_m": TERRAIN_BASE_M, "grade": grade, "direction_deg": direction_deg})
        }
        TerrainKind::Undulating {
            amplitude_m,
            wavelength_m,
        } => {
            json!({"kind": "undulating", "base_m": TERRAIN_BASE_M, "amplitude_m": amplitude_m, "wavelength_m": wavelength_m})
        }
    };
    let mut w = create(path)?;
    let mut head = json!({
        "generator": "tetto synth",
        "seed": p.seed,
        "epsg": p.epsg,
        "origin": [p.origin.0, p.origin.1],
        "density_pts_m2": p.density_pts_m2,
        "noise_m": p.noise_m,
        "dtm_cell_m": p.dtm_cell_m,
        "terrain": terrain,
        "roof_height": "maximum over the wings covering a point; chimneys and dormers excluded",
        "trees": t.trees.iter().map(|tr| json!({
            "center": tr.center, "radius_m": tr.radius_m, "top_z": tr.top_z,
            "crown_depth_m": tr.crown_depth_m,
        })).collect::<Value>(),
    });
    // Only the real stock says so: legacy towns keep the bytes they always had.
    if let (super::Stock::Real, Some(o)) = (p.stock, head.as_object_mut()) {
        o.insert("stock".into(), json!(p.stock.as_str()));
        o.insert(
            "roof_height".into(),
            json!("maximum over the wings covering a point; chimneys, dormers and roof boxes excluded"),
        );
    }
    let head = serde_json::to_string(&head).map_err(json_err(path))?;
    // reopen the object to append the (possibly long) building list in a stream
    let head = head.strip_suffix('}').unwrap_or(&head);
    write!(w, "{head},\"buildings\":[").map_err(io_err(path))?;
    for (i, b) in t.buildings.iter().enumerate() {
        let counts = t.counts.get(i).copied().unwrap_or_default();
        let rect = |r: &super::model::OrientedRect| json!({"center": r.center, "axis": r.axis, "length_m": r.length_m, "width_m": r.width_m});
        let record = json!({
            "ref": b.reference,
            "kind": b.kind.as_str(),
            "roof_type": b.roof_type.as_str(),
            "area_m2": geo::Area::unsigned_area(&b.footprint),
            "ground_z": b.ground_z,
            "eave_z_min": b.eave_min(),
            "roof_z_max": b.roof_max(),
            "wings": b.wings.iter().map(|w| json!({
                "roof": w.roof.as_str(), "rect": rect(&w.rect),
                "eave_z": w.eave_z, "ridge_z": w.ridge_z,
            })).collect::<Value>(),
            "details": b.details.iter().map(|d| json!({
                "kind": d.kind.as_str(), "rect": rect(&d.rect), "top_z": d.top_z,
            })).collect::<Value>(),
            "gap": b.gap.map(|g| json!({"center": g.center, "radius_m": g.radius_m})),
            "open": b.open.as_ref().map(rect),
            "points": {"roof": counts.roof, "detail": counts.detail, "wall": counts.wall},
        });
        let sep = if i == 0 { "\n" } else { ",\n" };
        w.write_all(sep.as_bytes()).map_err(io_err(path))?;
        serde_json::to_writer(&mut w, &record).map_err(json_err(path))?;
    }
    w.write_all(b"\n]}\n").map_err(io_err(path))?;
    w.flush().map_err(io_err(path))
}
