//! 3D Tiles 1.1 from reconstructed buildings: a quadtree of tiles sized by building
//! count, each leaf one glTF 2.0 binary (`.glb`) of its buildings.
//!
//! - [`quadtree`] splits the buildings' footprint centroids (database CRS) at the middle
//!   of their bounding box until a tile holds at most `max_per_tile`. The box is the
//!   tight box of the tile's own buildings at every level, so an empty quadrant never
//!   becomes a tile and a split always separates.
//! - [`glb`] writes one leaf: the buildings' faces triangulated in the database CRS
//!   (where the faces are planar and their kinds known) and placed by the same
//!   vertices in ECEF (EPSG:4978, transformed by PostGIS), relative to the tile's centre,
//!   which the tile's `transform` restores; glTF is y-up, so ECEF (x, y, z) is written as
//!   (x, z, -y), the rotation 3D Tiles undoes. One primitive per surface kind, each with
//!   its own colour ([`SURFACE_COLOURS`]), flat normals, and the building's feature ID
//!   (`EXT_mesh_features`) into a property table of the building attributes
//!   (`EXT_structural_metadata`).
//! - [`Tileset`] gathers the leaves into `tileset.json`: every bounding volume is a
//!   `region` (EPSG:4979 radians and metres, from PostGIS), a parent's the union of its
//!   children's, so it contains them; a parent's geometric error is the diagonal of its
//!   buildings' box, a leaf's 0, so the errors decrease downward.

use std::collections::BTreeSet;

use gltf::json;
use gltf::json::validation::Checked::Valid;
use gltf::json::validation::USize64;
use serde_json::{json, Value};

use crate::geom::triangulate::{face_triangles, face_vertices};
use crate::geom::{union_bbox, Solid, SurfaceKind};

/// Base colours (linear RGBA) of the surface kinds: roofs terracotta, walls off-white,
/// ground grey, as 3D BAG viewers and CityGML styles colour them.
pub const SURFACE_COLOURS: [(SurfaceKind, [f32; 4]); 3] = [
    (SurfaceKind::Roof, [0.62, 0.16, 0.10, 1.0]),
    (SurfaceKind::Wall, [0.90, 0.88, 0.82, 1.0]),
    (SurfaceKind::Ground, [0.35, 0.35, 0.35, 1.0]),
];

/// A quadtree stops splitting here even when a tile is still over its count (many
/// buildings on one point).
pub const MAX_DEPTH: usize = 16;

/// Region margins, so that a tile's region holds its vertices after the glTF's
/// 32-bit floats: about 6 mm in angle, 1 cm in height.
const REGION_MARGIN_RAD: f64 = 1e-9;
const REGION_MARGIN_M: f64 = 0.01;

/// One building as a tile holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct TileBuilding {
    /// `tetto.footprint.id`.
    pub id: i64,
    pub reference: String,
    /// The LoD written.
    pub lod: String,
    pub roof_type: Option<String>,
    pub lod_reason: Option<String>,
    pub rmse: Option<f64>,
    pub h_max: Option<f64>,
    /// Roof top above the ground (`h_max - ground_height`), metres.
    pub height: Option<f64>,
    /// The solid in the database's CRS: its faces' kinds and triangles.
    pub solid: Solid,
    /// The same vertices in ECEF, face by face in the order of
    /// [`face_vertices`](crate::geom::triangulate::face_vertices).
    pub ecef: Vec<Vec<[f64; 3]>>,
    /// Where it lies in EPSG:4979: degrees and metres.
    pub extent: Extent4979,
}

/// A box in EPSG:4979: longitude and latitude in degrees, ellipsoidal height in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent4979 {
    pub lon: [f64; 2],
    pub lat: [f64; 2],
    pub height: [f64; 2],
}

/// A 3D Tiles bounding region: west, south, east, north in radians, heights in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region(pub [f64; 6]);

impl Region {
    /// The region of an extent, widened by the float margins.
    pub fn of(e: &Extent4979) -> Region {
        Region([
            e.lon[0].to_radians() - REGION_MARGIN_RAD,
            e.lat[0].to_radians() - REGION_MARGIN_RAD,
            e.lon[1].to_radians() + REGION_MARGIN_RAD,
            e.lat[1].to_radians() + REGION_MARGIN_RAD,
            e.height[0] - REGION_MARGIN_M,
            e.height[1] + REGION_MARGIN_M,
        ])
    }

    pub fn union(&self, other: &Region) -> Region {
        let (a, b) = (self.0, other.0);
        Region([
            a[0].min(b[0]),
            a[1].min(b[1]),
            a[2].max(b[2]),
            a[3].max(b[3]),
            a[4].min(b[4]),
            a[5].max(b[5]),
        ])
    }

    /// Whether `other` lies inside (boundaries included).
    pub fn contains(&self, other: &Region) -> bool {
        let (a, b) = (self.0, other.0);
        a[0] <= b[0] && a[1] <= b[1] && a[2] >= b[2] && a[3] >= b[3] && a[4] <= b[4] && a[5] >= b[5]
    }
}

/// A node of the tile quadtree. Leaves hold building ids; inner nodes hold children.
#[derive(Debug, Clone, PartialEq)]
pub struct TileNode {
    /// The path from the root, one digit (0-3: SW, SE, NW, NE) per level; the root's is
    /// empty. Names the content file.
    pub key: String,
    /// Leaves only: the buildings, in id order.
    pub ids: Vec<i64>,
    pub children: Vec<TileNode>,
}

impl TileNode {
    /// The leaves, depth first.
    pub fn leaves(&self) -> Vec<&TileNode> {
        if self.children.is_empty() {
            return vec![self];
        }
        self.children.iter().flat_map(|c| c.leaves()).collect()
    }
}

/// The quadtree over `(id, [x, y])` placements (footprint centroids) with at most
/// `max_per_tile` buildings a leaf, unless [`MAX_DEPTH`] is reached or the buildings
/// share one point.
///
/// ```
/// use tetto::io::tiles3d::quadtree;
/// let grid: Vec<(i64, [f64; 2])> = (0..100)
///     .map(|i| (i, [(i % 10) as f64 * 20.0, (i / 10) as f64 * 20.0]))
///     .collect();
/// let tree = quadtree(grid, 30);
/// let leaves = tree.leaves();
/// assert!(leaves.iter().all(|l| l.ids.len() <= 30));
/// assert_eq!(leaves.iter().map(|l| l.ids.len()).sum::<usize>(), 100);
/// ```
pub fn quadtree(mut items: Vec<(i64, [f64; 2])>, max_per_tile: usize) -> TileNode {
    items.sort_by_key(|(id, _)| *id);
    split(String::new(), items, max_per_tile.max(1), 0)
}

fn split(key: String, items: Vec<(i64, [f64; 2])>, max: usize, depth: usize) -> TileNode {
    let (lo, hi) = items.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), (_, p)| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    );
    let one_point = !(hi[0] > lo[0] || hi[1] > lo[1]);
    if items.len() <= max || depth >= MAX_DEPTH || one_point {
        return TileNode {
            key,
            ids: items.into_iter().map(|(id, _)| id).collect(),
            children: Vec::new(),
        };
    }
    let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let mut quadrants: [Vec<(i64, [f64; 2])>; 4] = Default::default();
    for item in items {
        let q = usize::from(item.1[0] > mid[0]) + 2 * usize::from(item.1[1] > mid[1]);
        quadrants[q].push(item);
    }
    let children = quadrants
        .into_iter()
        .enumerate()
        .filter(|(_, q)| !q.is_empty())
        .map(|(i, q)| split(format!("{key}{i}"), q, max, depth + 1))
        .collect();
    TileNode {
        key,
        ids: Vec::new(),
        children,
    }
}

/// Why a tile could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TilesError {
    #[error("building '{reference}': face {face} could not be triangulated")]
    Triangulation { reference: String, face: usize },
    #[error(
        "building '{reference}': its ECEF geometry does not match its stored one (face {face})"
    )]
    Mismatch { reference: String, face: usize },
    #[error("glTF: {0}")]
    Gltf(String),
}

/// One written leaf.
#[derive(Debug, Clone, PartialEq)]
pub struct TileContent {
    /// The `.glb` file.
    pub bytes: Vec<u8>,
    /// ECEF origin of the vertices: the tile's `transform`.
    pub center: [f64; 3],
    /// The union of the buildings' regions.
    pub region: Region,
    /// The buildings' box in the database CRS, `[xmin, ymin, xmax, ymax]`.
    pub bbox: [f64; 4],
    pub buildings: usize,
    pub triangles: usize,
}

/// One primitive's arrays: a surface kind's triangles.
#[derive(Default)]
struct PrimitiveArrays {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    feature_ids: Vec<f32>,
    indices: Vec<u32>,
    features: BTreeSet<u32>,
}

/// The binary buffer and its views, each view starting at a multiple of 8 bytes as
/// `EXT_structural_metadata` requires of its property tables.
struct BufferBuilder<'a> {
    bytes: Vec<u8>,
    root: &'a mut json::Root,
}

impl BufferBuilder<'_> {
    fn view(&mut self, data: &[u8], target: Option<json::buffer::Target>) -> u32 {
        while self.bytes.len() % 8 != 0 {
            self.bytes.push(0);
        }
        let offset = self.bytes.len();
        self.bytes.extend_from_slice(data);
        let index = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(data.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        });
        index.value() as u32
    }

    fn accessor(
        &mut self,
        data: &[u8],
        count: usize,
        (component, kind): (json::accessor::ComponentType, json::accessor::Type),
        target: json::buffer::Target,
        bounds: Option<(Value, Value)>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(data, Some(target));
        let (min, max) = bounds.unzip();
        self.root.push(json::Accessor {
            buffer_view: Some(json::Index::new(view)),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}

fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// The `.glb` of one leaf's buildings.
pub fn glb(buildings: &[TileBuilding]) -> Result<TileContent, TilesError> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in buildings.iter().flat_map(|b| b.ecef.iter().flatten()) {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let center = if buildings.is_empty() {
        [0.0; 3]
    } else {
        [0, 1, 2].map(|k| (lo[k] + hi[k]) / 2.0)
    };
    // ECEF relative to the centre, turned y-up.
    let local = |v: &[f64; 3]| -> [f64; 3] {
        let d = [v[0] - center[0], v[1] - center[1], v[2] - center[2]];
        [d[0], d[2], -d[1]]
    };

    let mut prims: [PrimitiveArrays; 3] = Default::default();
    let mut triangles = 0;
    let mut bbox = union_bbox([]);
    for (feature, b) in buildings.iter().enumerate() {
        let feature = feature as u32;
        if b.ecef.len() != b.solid.faces.len() {
            return Err(TilesError::Mismatch {
                reference: b.reference.clone(),
                face: b.ecef.len().min(b.solid.faces.len()),
            });
        }
        for (fi, (face, ecef)) in b.solid.faces.iter().zip(&b.ecef).enumerate() {
            if face_vertices(face).count() != ecef.len() {
                return Err(TilesError::Mismatch {
                    reference: b.reference.clone(),
                    face: fi,
                });
            }
            bbox = union_bbox(
                std::iter::once(bbox).chain(face_vertices(face).map(|p| [p.x, p.y, p.x, p.y])),
            );
            let tris = face_triangles(face).ok_or_else(|| TilesError::Triangulation {
                reference: b.reference.clone(),
                face: fi,
            })?;
            let pts: Vec<[f64; 3]> = ecef.iter().map(local).collect();
            // The face's normal from its triangles in the output frame (Newell's sum).
            let mut n = [0.0f64; 3];
            for t in &tris {
                let (a, b, c) = (pts[t[0]], pts[t[1]], pts[t[2]]);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                n[0] += u[1] * v[2] - u[2] * v[1];
                n[1] += u[2] * v[0] - u[0] * v[2];
                n[2] += u[0] * v[1] - u[1] * v[0];
            }
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if len == 0.0 {
                return Err(TilesError::Triangulation {
                    reference: b.reference.clone(),
                    face: fi,
                });
            }
            let normal = n.map(|c| (c / len) as f32);
            let slot = SURFACE_COLOURS
                .iter()
                .position(|(k, _)| *k == face.kind)
                .unwrap_or(1);
            let prim = &mut prims[slot];
            let base = prim.positions.len() as u32;
            for p in &pts {
                prim.positions.push(p.map(|c| c as f32));
                prim.normals.push(normal);
                prim.feature_ids.push(feature as f32);
            }
            prim.indices
                .extend(tris.iter().flat_map(|t| t.map(|i| base + i as u32)));
            prim.features.insert(feature);
            triangles += tris.len();
        }
    }

    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("tetto {}", env!("CARGO_PKG_VERSION"))),
            version: "2.0".into(),
            ..Default::default()
        },
        extensions_used: vec!["EXT_mesh_features".into(), "EXT_structural_metadata".into()],
        ..Default::default()
    };
    let mut buffer = BufferBuilder {
        bytes: Vec::new(),
        root: &mut root,
    };
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target;
    let mut primitives = Vec::new();
    for (slot, prim) in prims.iter().enumerate() {
        if prim.indices.is_empty() {
            continue;
        }
        let mut pmin = [f32::INFINITY; 3];
        let mut pmax = [f32::NEG_INFINITY; 3];
        for p in &prim.positions {
            for k in 0..3 {
                pmin[k] = pmin[k].min(p[k]);
                pmax[k] = pmax[k].max(p[k]);
            }
        }
        let n = prim.positions.len();
        let position = buffer.accessor(
            &f32_bytes(prim.positions.iter().flatten().copied()),
            n,
            (C::F32, T::Vec3),
            Target::ArrayBuffer,
            Some((json!(pmin), json!(pmax))),
        );
        let normal = buffer.accessor(
            &f32_bytes(prim.normals.iter().flatten().copied()),
            n,
            (C::F32, T::Vec3),
            Target::ArrayBuffer,
            None,
        );
        let feature_id = buffer.accessor(
            &f32_bytes(prim.feature_ids.iter().copied()),
            n,
            (C::F32, T::Scalar),
            Target::ArrayBuffer,
            None,
        );
        let index_bytes: Vec<u8> = prim.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = buffer.accessor(
            &index_bytes,
            prim.indices.len(),
            (C::U32, T::Scalar),
            Target::ElementArrayBuffer,
            None,
        );
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), position);
        attributes.insert(Valid(json::mesh::Semantic::Normals), normal);
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("FEATURE_ID_0".into())),
            feature_id,
        );
        let mut extensions = json::extensions::mesh::Primitive::default();
        extensions.others.insert(
            "EXT_mesh_features".into(),
            json!({"featureIds": [{
                "featureCount": prim.features.len(),
                "attribute": 0,
                "propertyTable": 0,
            }]}),
        );
        primitives.push(json::mesh::Primitive {
            attributes,
            extensions: Some(extensions),
            extras: Default::default(),
            indices: Some(indices),
            material: Some(json::Index::new(slot as u32)),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        });
    }
    let properties = property_table(&mut buffer, buildings);
    let bytes = buffer.bytes;

    for (kind, colour) in SURFACE_COLOURS {
        root.push(json::Material {
            name: Some(kind.as_str().into()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(colour),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(1.0),
                ..Default::default()
            },
            ..Default::default()
        });
    }
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: None,
        primitives,
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);
    root.push(json::Buffer {
        byte_length: USize64::from(bytes.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let mut root_ext = json::extensions::root::Root::default();
    root_ext
        .others
        .insert("EXT_structural_metadata".into(), properties);
    root.extensions = Some(root_ext);

    let json_bytes = root.to_vec().map_err(|e| TilesError::Gltf(e.to_string()))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            // to_vec computes the length.
            length: 0,
        },
        json: json_bytes.into(),
        bin: Some(bytes.into()),
    };
    let bytes = glb.to_vec().map_err(|e| TilesError::Gltf(e.to_string()))?;
    let region = buildings
        .iter()
        .map(|b| Region::of(&b.extent))
        .reduce(|a, b| a.union(&b))
        .unwrap_or(Region([0.0; 6]));
    Ok(TileContent {
        bytes,
        center,
        region,
        bbox,
        buildings: buildings.len(),
        triangles,
    })
}

/// The schema and property table of the buildings (`EXT_structural_metadata`), its
/// columns written to `buffer`. Missing values are the `noData` the schema names.
fn property_table(buffer: &mut BufferBuilder<'_>, buildings: &[TileBuilding]) -> Value {
    const NO_NUMBER: f64 = -9999.0;
    let mut table = serde_json::Map::new();
    let mut strings = |buffer: &mut BufferBuilder<'_>, name: &str, values: Vec<&str>| {
        let mut data = Vec::new();
        let mut offsets = vec![0u32];
        for v in values {
            data.extend_from_slice(v.as_bytes());
            offsets.push(data.len() as u32);
        }
        // A column of nothing but "" (no building has a reason) is left out: an absent
        // optional property is noData, and glTF allows no empty buffer view.
        if data.is_empty() {
            return;
        }
        let offsets: Vec<u8> = offsets.iter().flat_map(|o| o.to_le_bytes()).collect();
        let values = buffer.view(&data, None);
        let string_offsets = buffer.view(&offsets, None);
        table.insert(
            name.into(),
            json!({"values": values, "stringOffsets": string_offsets, "stringOffsetType": "UINT32"}),
        );
    };
    strings(
        buffer,
        "ref",
        buildings.iter().map(|b| b.reference.as_str()).collect(),
    );
    strings(
        buffer,
        "lod",
        buildings.iter().map(|b| b.lod.as_str()).collect(),
    );
    strings(
        buffer,
        "roof_type",
        buildings
            .iter()
            .map(|b| b.roof_type.as_deref().unwrap_or(""))
            .collect(),
    );
    strings(
        buffer,
        "lod_reason",
        buildings
            .iter()
            .map(|b| b.lod_reason.as_deref().unwrap_or(""))
            .collect(),
    );
    let ids: Vec<u8> = buildings.iter().flat_map(|b| b.id.to_le_bytes()).collect();
    let ids = buffer.view(&ids, None);
    table.insert("footprint_id".into(), json!({ "values": ids }));
    for (name, get) in [
        (
            "rmse",
            (|b: &TileBuilding| b.rmse) as fn(&TileBuilding) -> Option<f64>,
        ),
        ("h_max", |b: &TileBuilding| b.h_max),
        ("height", |b: &TileBuilding| b.height),
    ] {
        let data: Vec<u8> = buildings
            .iter()
            .flat_map(|b| get(b).unwrap_or(NO_NUMBER).to_le_bytes())
            .collect();
        let view = buffer.view(&data, None);
        table.insert(name.into(), json!({ "values": view }));
    }
    json!({
        "schema": {
            "id": "tetto",
            "classes": {"building": {
                "name": "Building",
                "properties": {
                    "footprint_id": {"type": "SCALAR", "componentType": "INT64", "required": true,
                                     "description": "tetto.footprint.id"},
                    "ref": {"type": "STRING", "required": true,
                            "description": "the footprint's reference in its source"},
                    "lod": {"type": "STRING", "required": true},
                    "roof_type": {"type": "STRING", "noData": ""},
                    "lod_reason": {"type": "STRING", "noData": "",
                                   "description": "why the LoD is lower than 2.2"},
                    "rmse": {"type": "SCALAR", "componentType": "FLOAT64", "noData": NO_NUMBER,
                             "description": "roof RMSE against the points (m)"},
                    "h_max": {"type": "SCALAR", "componentType": "FLOAT64", "noData": NO_NUMBER,
                              "description": "highest roof point (m)"},
                    "height": {"type": "SCALAR", "componentType": "FLOAT64", "noData": NO_NUMBER,
                               "description": "roof top above the ground (m)"},
                },
            }},
        },
        "propertyTables": [{
            "name": "buildings",
            "class": "building",
            "count": buildings.len(),
            "properties": table,
        }],
    })
}

/// A written leaf as the tileset knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct LeafTile {
    pub uri: String,
    pub center: [f64; 3],
    pub region: Region,
    pub bbox: [f64; 4],
}

/// `tileset.json` from the quadtree and its written leaves (`leaf(key)`; a leaf that
/// wrote nothing, all its buildings skipped, is `None` and left out). `None` when no
/// leaf was written.
pub fn tileset(tree: &TileNode, leaf: &dyn Fn(&str) -> Option<LeafTile>) -> Option<Value> {
    let (root, _, bbox) = tile_json(tree, leaf)?;
    Some(json!({
        "asset": {"version": "1.1", "generator": format!("tetto {}", env!("CARGO_PKG_VERSION"))},
        "geometricError": diagonal(&bbox).max(1.0),
        "root": root,
    }))
}

fn diagonal(b: &[f64; 4]) -> f64 {
    ((b[2] - b[0]).powi(2) + (b[3] - b[1]).powi(2)).sqrt()
}

fn tile_json(
    node: &TileNode,
    leaf: &dyn Fn(&str) -> Option<LeafTile>,
) -> Option<(Value, Region, [f64; 4])> {
    if node.children.is_empty() {
        let l = leaf(&node.key)?;
        let c = l.center;
        let transform = [
            1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, c[0], c[1], c[2], 1.0,
        ];
        let tile = json!({
            "boundingVolume": {"region": l.region.0},
            "geometricError": 0.0,
            "refine": "ADD",
            "transform": transform,
            "content": {"uri": l.uri},
        });
        return Some((tile, l.region, l.bbox));
    }
    let children: Vec<(Value, Region, [f64; 4])> = node
        .children
        .iter()
        .filter_map(|c| tile_json(c, leaf))
        .collect();
    if children.len() == 1 {
        return children.into_iter().next();
    }
    let region = children.iter().map(|c| c.1).reduce(|a, b| a.union(&b))?;
    let bbox = union_bbox(children.iter().map(|c| c.2));
    let tile = json!({
        "boundingVolume": {"region": region.0},
        "geometricError": diagonal(&bbox),
        "refine": "ADD",
        "children": children.into_iter().map(|c| c.0).collect::<Vec<_>>(),
    });
    Some((tile, region, bbox))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::prism::prism;
    use geo::{polygon, MultiPolygon};

    /// A 10 x 6 m box, 5 m high, at (x0, 0); its "ECEF" is the same coordinates
    /// shifted, which is all [`glb`] needs to be checked.
    fn box_building(id: i64, x0: f64) -> TileBuilding {
        let footprint = MultiPolygon(vec![polygon![
            (x: x0, y: 0.0), (x: x0 + 10.0, y: 0.0), (x: x0 + 10.0, y: 6.0), (x: x0, y: 6.0)
        ]]);
        let solid = prism(&footprint, 0.0, 5.0).unwrap();
        let ecef = solid
            .faces
            .iter()
            .map(|f| {
                face_vertices(f)
                    .map(|v| [v.x + 1e6, v.y + 2e6, v.z + 3e6])
                    .collect()
            })
            .collect();
        TileBuilding {
            id,
            reference: format!("b{id}"),
            lod: "2.2".into(),
            roof_type: Some("flat".into()),
            lod_reason: None,
            rmse: Some(0.05),
            h_max: None,
            height: Some(5.0),
            solid,
            ecef,
            extent: Extent4979 {
                lon: [4.0, 4.001],
                lat: [52.0, 52.001],
                height: [0.0, 5.0],
            },
        }
    }

    #[test]
    fn glb_holds_one_feature_per_building_and_three_coloured_primitives() {
        let content = glb(&[box_building(7, 0.0), box_building(9, 20.0)]).unwrap();
        assert_eq!(content.triangles, 2 * 12);
        assert_eq!(content.buildings, 2);
        let glb = gltf::binary::Glb::from_slice(&content.bytes).unwrap();
        let root: Value = serde_json::from_slice(&glb.json).unwrap();
        let prims = root["meshes"][0]["primitives"].as_array().unwrap();
        assert_eq!(prims.len(), 3);
        let materials: Vec<&str> = prims
            .iter()
            .map(|p| {
                root["materials"][p["material"].as_u64().unwrap() as usize]["name"]
                    .as_str()
                    .unwrap()
            })
            .collect();
        assert_eq!(materials, ["RoofSurface", "WallSurface", "GroundSurface"]);
        for p in prims {
            assert_eq!(
                p["extensions"]["EXT_mesh_features"]["featureIds"][0]["featureCount"],
                2
            );
        }
        let table = &root["extensions"]["EXT_structural_metadata"]["propertyTables"][0];
        assert_eq!(table["count"], 2);
        assert!(
            table["properties"].get("lod_reason").is_none(),
            "an all-empty column"
        );
        // The ref column reads back as the two refs.
        let bin = glb.bin.unwrap();
        let views = root["bufferViews"].as_array().unwrap();
        let view = |i: &Value| {
            let v = &views[i.as_u64().unwrap() as usize];
            let o = v["byteOffset"].as_u64().unwrap() as usize;
            assert_eq!(o % 8, 0);
            &bin[o..o + v["byteLength"].as_u64().unwrap() as usize]
        };
        let values = view(&table["properties"]["ref"]["values"]);
        assert_eq!(values, b"b7b9");
        let h_max = view(&table["properties"]["h_max"]["values"]);
        assert_eq!(f64::from_le_bytes(h_max[..8].try_into().unwrap()), -9999.0);
        // Positions are relative to the centre and y-up: the roof is 5 m above the
        // ground along ECEF z, which is glTF y; its normal points +y.
        let roof = &prims[0];
        let acc = &root["accessors"][roof["attributes"]["POSITION"].as_u64().unwrap() as usize];
        let (min, max) = (&acc["min"], &acc["max"]);
        assert_eq!(min[1].as_f64().unwrap(), max[1].as_f64().unwrap());
        assert!((max[1].as_f64().unwrap() - 2.5).abs() < 1e-6, "{acc}");
        assert_eq!(content.center, [1e6 + 15.0, 2e6 + 3.0, 3e6 + 2.5]);
    }

    #[test]
    fn mismatched_ecef_is_an_error_naming_the_building() {
        let mut b = box_building(1, 0.0);
        b.ecef[2].pop();
        let e = glb(&[b]).unwrap_err().to_string();
        assert!(e.contains("'b1'") && e.contains("face 2"), "{e}");
    }

    #[test]
    fn tileset_regions_contain_children_and_errors_decrease() {
        let items: Vec<(i64, [f64; 2])> = (0..50)
            .map(|i| (i, [(i % 10) as f64 * 30.0, (i / 10) as f64 * 30.0]))
            .collect();
        let tree = quadtree(items.clone(), 8);
        assert!(tree.leaves().len() >= 7);
        let leaf = |key: &str| {
            let l = tree.leaves().into_iter().find(|l| l.key == key)?;
            let xs: Vec<[f64; 2]> = l.ids.iter().map(|id| items[*id as usize].1).collect();
            let (x0, y0) = xs.iter().fold((f64::INFINITY, f64::INFINITY), |a, p| {
                (a.0.min(p[0]), a.1.min(p[1]))
            });
            let (x1, y1) = xs
                .iter()
                .fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |a, p| {
                    (a.0.max(p[0]), a.1.max(p[1]))
                });
            Some(LeafTile {
                uri: format!("content/{key}.glb"),
                center: [0.0; 3],
                region: Region([x0 * 1e-6, y0 * 1e-6, x1 * 1e-6, y1 * 1e-6, 0.0, 10.0]),
                bbox: [x0, y0, x1, y1],
            })
        };
        let ts = tileset(&tree, &leaf).unwrap();
        fn check(t: &Value, parent: Option<(&Value, f64)>) -> usize {
            let r: Vec<f64> = t["boundingVolume"]["region"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let e = t["geometricError"].as_f64().unwrap();
            if let Some((pr, pe)) = parent {
                let pr: Vec<f64> = pr
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect();
                let region = |v: &[f64]| Region([v[0], v[1], v[2], v[3], v[4], v[5]]);
                assert!(region(&pr).contains(&region(&r)));
                assert!(e <= pe);
            }
            let kids = t["children"]
                .as_array()
                .map(|c| c.as_slice())
                .unwrap_or(&[]);
            if kids.is_empty() {
                assert_eq!(e, 0.0);
                return 1;
            }
            kids.iter()
                .map(|k| check(k, Some((&t["boundingVolume"]["region"], e))))
                .sum()
        }
        assert_eq!(check(&ts["root"], None), tree.leaves().len());
        assert!(
            ts["geometricError"].as_f64().unwrap()
                >= ts["root"]["geometricError"].as_f64().unwrap()
        );
    }

    #[test]
    fn buildings_on_one_point_stay_one_leaf() {
        let tree = quadtree((0..40).map(|i| (i, [5.0, 5.0])).collect(), 4);
        assert_eq!(tree.leaves().len(), 1);
        assert_eq!(tree.ids.len(), 40);
    }
}
