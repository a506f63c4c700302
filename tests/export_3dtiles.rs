//! `tetto export 3dtiles` on what `tetto work` wrote, checked by the tools and rules
//! clients go by: every `.glb` through the Khronos glTF validator (0 errors), the
//! tileset's regions containing their children's, geometric errors decreasing downward,
//! content URIs resolving, and the vertices, transformed back by PostGIS, lying where
//! the database has the buildings.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use common::{output_text, worked_demo_town, TestDb, DELFT};

/// One tile's content as the test reads it back.
struct Glb {
    json: Value,
    bin: Vec<u8>,
}

impl Glb {
    fn read(path: &Path) -> Glb {
        let bytes = std::fs::read(path).unwrap();
        let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
        Glb {
            json: serde_json::from_slice(&glb.json).unwrap(),
            bin: glb.bin.map(|b| b.to_vec()).unwrap_or_default(),
        }
    }

    fn view(&self, index: &Value) -> &[u8] {
        let v = &self.json["bufferViews"][index.as_u64().unwrap() as usize];
        let offset = v["byteOffset"].as_u64().unwrap_or(0) as usize;
        &self.bin[offset..offset + v["byteLength"].as_u64().unwrap() as usize]
    }

    /// An accessor's floats (tetto writes them tightly packed, no accessor offset).
    fn floats(&self, accessor: &Value) -> Vec<f32> {
        let a = &self.json["accessors"][accessor.as_u64().unwrap() as usize];
        self.view(&a["bufferView"])
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    /// The property table's string column `name`.
    fn strings(&self, name: &str) -> Vec<String> {
        let p = &self.json["extensions"]["EXT_structural_metadata"]["propertyTables"][0]
            ["properties"][name];
        let values = self.view(&p["values"]);
        let offsets: Vec<usize> = self
            .view(&p["stringOffsets"])
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()) as usize)
            .collect();
        offsets
            .windows(2)
            .map(|w| String::from_utf8(values[w[0]..w[1]].to_vec()).unwrap())
            .collect()
    }

    /// The ECEF vertices of every primitive, the tile's translation added back and the
    /// glTF y-up turned back to ECEF z-up.
    fn ecef_vertices(&self, center: [f64; 3]) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for prim in self.json["meshes"][0]["primitives"].as_array().unwrap() {
            for p in self.floats(&prim["attributes"]["POSITION"]).chunks_exact(3) {
                let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
                out.push([x + center[0], -z + center[1], y + center[2]]);
            }
        }
        out
    }
}

fn node() -> Option<PathBuf> {
    tetto::testing::require_tool("node")
}

/// The glTF validator's verdicts on `files`, one JSON object each.
fn gltf_validate(files: &[PathBuf]) -> Option<Vec<Value>> {
    let node = node()?;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/clients/gltf_validate.cjs");
    let module = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/clients/node_modules/gltf-validator/package.json");
    tetto::testing::require(
        module.exists().then_some(()),
        "the glTF validator (tests/clients/node_modules/gltf-validator)",
        "scripts/deps.sh --test installs it (npm ci in tests/clients)",
    )?;
    let out = Command::new(node).arg(script).args(files).output().unwrap();
    assert!(out.status.success(), "{}", output_text(&out));
    Some(
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect(),
    )
}

fn region(tile: &Value) -> [f64; 6] {
    let r: Vec<f64> = tile["boundingVolume"]["region"]
        .as_array()
        .expect("every tile has a region")
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    r.try_into().unwrap()
}

fn contains(outer: &[f64; 6], inner: &[f64; 6]) -> bool {
    outer[0] <= inner[0]
        && outer[1] <= inner[1]
        && outer[2] >= inner[2]
        && outer[3] >= inner[3]
        && outer[4] <= inner[4]
        && outer[5] >= inner[5]
}

/// A leaf of the tileset: its region, translation and content file.
struct Leaf {
    region: [f64; 6],
    center: [f64; 3],
    path: PathBuf,
}

/// Walks the tile tree checking the rules clients rely on; returns the leaves.
fn check_tree(dir: &Path, tile: &Value, parent: Option<([f64; 6], f64)>, leaves: &mut Vec<Leaf>) {
    let r = region(tile);
    assert!(
        r[0] < r[2] && r[1] < r[3] && r[4] <= r[5],
        "an empty region {r:?}"
    );
    let e = tile["geometricError"].as_f64().expect("a geometric error");
    if let Some((pr, pe)) = parent {
        assert!(contains(&pr, &r), "parent {pr:?} does not contain {r:?}");
        assert!(e <= pe, "geometric error {e} under a parent's {pe}");
    }
    match tile["children"].as_array() {
        Some(children) if !children.is_empty() => {
            assert!(
                tile.get("content").is_none(),
                "inner tiles carry no content"
            );
            for c in children {
                check_tree(dir, c, Some((r, e)), leaves);
            }
        }
        _ => {
            assert_eq!(e, 0.0, "a leaf refines to nothing");
            let uri = tile["content"]["uri"].as_str().expect("a leaf has content");
            let path = dir.join(uri);
            assert!(path.is_file(), "content {uri} does not resolve");
            let t: Vec<f64> = tile["transform"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(t.len(), 16);
            leaves.push(Leaf {
                region: r,
                center: [t[12], t[13], t[14]],
                path,
            });
        }
    }
}

/// What a checked tileset holds.
struct Checked {
    refs: BTreeSet<String>,
    leaves: usize,
    depth_levels: usize,
}

/// Checks the tileset in `dir` whole against the database `db`: tree rules, the glTF
/// validator, the feature tables against `tetto.building`, and every vertex, sent back
/// through PostGIS to EPSG:4979 and to the database CRS, inside its tile's region and
/// within a centimetre of its buildings' height range in `column` (the LoD written).
async fn check_tileset(db: &TestDb, dir: &Path, column: &str) -> Option<Checked> {
    let tileset: Value =
        serde_json::from_slice(&std::fs::read(dir.join("tileset.json")).unwrap()).unwrap();
    assert_eq!(tileset["asset"]["version"], "1.1");
    let root_error = tileset["root"]["geometricError"].as_f64().unwrap();
    assert!(tileset["geometricError"].as_f64().unwrap() >= root_error);
    let mut leaves = Vec::new();
    check_tree(dir, &tileset["root"], None, &mut leaves);
    let depth_levels = {
        fn depth(t: &Value) -> usize {
            1 + t["children"]
                .as_array()
                .map(|c| c.iter().map(depth).max().unwrap_or(0))
                .unwrap_or(0)
        }
        depth(&tileset["root"])
    };

    let files: Vec<PathBuf> = leaves.iter().map(|l| l.path.clone()).collect();
    for verdict in gltf_validate(&files)? {
        assert_eq!(verdict["errors"], 0, "glTF validator: {verdict}");
    }

    let client = db.connect().await;
    let mut refs = BTreeSet::new();
    for leaf in &leaves {
        let glb = Glb::read(&leaf.path);
        let tile_refs = glb.strings("ref");
        let count = glb.json["extensions"]["EXT_structural_metadata"]["propertyTables"][0]["count"]
            .as_u64()
            .unwrap() as usize;
        assert_eq!(tile_refs.len(), count);
        for r in &tile_refs {
            assert!(refs.insert(r.clone()), "building {r} in two tiles");
        }
        // Every feature ID names a row of the table.
        for prim in glb.json["meshes"][0]["primitives"].as_array().unwrap() {
            let ids = glb.floats(&prim["attributes"]["_FEATURE_ID_0"]);
            assert!(ids
                .iter()
                .all(|&i| i >= 0.0 && (i as usize) < count && i.fract() == 0.0));
        }
        // The vertices back through PostGIS: inside the region, and no higher or lower
        // than the tile's buildings are stored.
        let v = glb.ecef_vertices(leaf.center);
        let (xs, ys, zs): (Vec<f64>, Vec<f64>, Vec<f64>) = (
            v.iter().map(|p| p[0]).collect(),
            v.iter().map(|p| p[1]).collect(),
            v.iter().map(|p| p[2]).collect(),
        );
        let sql = format!(
                "WITH v AS (SELECT st_setsrid(st_makepoint(x, y, z), 4978) AS p
                            FROM unnest($1::float8[], $2::float8[], $3::float8[]) AS u(x, y, z)),
                      g AS (SELECT st_transform(p, 4979) AS geo,
                                   st_transform(p, (SELECT srid FROM tetto.settings)) AS local FROM v)
                 SELECT min(radians(st_x(geo))), min(radians(st_y(geo))), max(radians(st_x(geo))),
                        max(radians(st_y(geo))), min(st_z(geo)), max(st_z(geo)),
                        min(st_z(local)), max(st_z(local)),
                        (SELECT min(st_zmin(b.{column})) FROM tetto.building b WHERE b.ref = ANY($4)),
                        (SELECT max(st_zmax(b.{column})) FROM tetto.building b WHERE b.ref = ANY($4))
                 FROM g"
        );
        let row = client
            .query_one(&sql, &[&xs, &ys, &zs, &tile_refs])
            .await
            .unwrap();
        let got: [f64; 6] = [0, 1, 2, 3, 4, 5].map(|i| row.get::<_, f64>(i));
        assert!(
            contains(&leaf.region, &got),
            "{}: vertices {got:?} outside region {:?}",
            leaf.path.display(),
            leaf.region
        );
        let (zmin, zmax, db_zmin, db_zmax): (f64, f64, f64, f64) =
            (row.get(6), row.get(7), row.get(8), row.get(9));
        assert!(
            (zmin - db_zmin).abs() < 0.01 && (zmax - db_zmax).abs() < 0.01,
            "{}: heights {zmin}..{zmax}, stored {db_zmin}..{db_zmax}",
            leaf.path.display()
        );
    }
    Some(Checked {
        refs,
        leaves: leaves.len(),
        depth_levels,
    })
}

async fn stored_refs(db: &TestDb) -> BTreeSet<String> {
    let client = db.connect().await;
    client
        .query("SELECT ref FROM tetto.building", &[])
        .await
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect()
}

#[tokio::test]
async fn demo_town_as_3d_tiles_passes_the_validators_and_lies_where_the_buildings_are() {
    let (db, _town) = worked_demo_town().await;
    let out_dir = tempfile::tempdir().unwrap();
    let dir = out_dir.path().join("tiles");
    let dir_s = dir.to_str().unwrap();
    let out = db.tetto(&["export", "3dtiles", dir_s, "--max-per-tile", "20"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let Some(checked) = check_tileset(&db, &dir, "geom").await else {
        return;
    };
    assert_eq!(checked.refs, stored_refs(&db).await, "every building once");
    assert!(
        checked.leaves >= 6,
        "{} leaves for 120 buildings at 20",
        checked.leaves
    );
    assert!(checked.depth_levels >= 3, "a tree, not a list");

    // Again into the same directory: replaced whole, nothing left beside it.
    let out = db.tetto(&["export", "3dtiles", dir_s, "--lod", "1.2"]);
    assert!(out.status.success(), "{}", output_text(&out));
    check_tileset(&db, &dir, "geom_lod12").await;
    let beside: Vec<String> = std::fs::read_dir(out_dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(beside, ["tiles"]);
    let lods: BTreeSet<String> = std::fs::read_dir(dir.join("content"))
        .unwrap()
        .flat_map(|e| Glb::read(&e.unwrap().path()).strings("lod"))
        .collect();
    assert_eq!(lods, BTreeSet::from(["1.2".to_string()]));
}

#[tokio::test]
async fn bad_3dtiles_arguments_are_refused_and_touch_nothing() {
    let (db, _town) = worked_demo_town().await;
    let out_dir = tempfile::tempdir().unwrap();
    let dir = out_dir.path().join("tiles");
    let dir_s = dir.to_str().unwrap();
    // A typo in the LoD, at the door.
    let out = db.tetto(&["export", "3dtiles", dir_s, "--lod", "2.3"]);
    assert!(!out.status.success());
    assert!(output_text(&out).contains("2.3"), "{}", output_text(&out));
    // A bad --where: the database's message, and no directory.
    let out = db.tetto(&[
        "export",
        "3dtiles",
        dir_s,
        "--where",
        "b.no_such_column > 1",
    ]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("no_such_column"),
        "{}",
        output_text(&out)
    );
    // Nothing matching: an error, not an empty tileset.
    let out = db.tetto(&["export", "3dtiles", dir_s, "--where", "false"]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("no buildings match"),
        "{}",
        output_text(&out)
    );
    assert!(!dir.exists());
    let leftovers = std::fs::read_dir(out_dir.path()).unwrap().count();
    assert_eq!(leftovers, 0, "no temporary directory left");
    // A directory of other files is not overwritten.
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let out = db.tetto(&["export", "3dtiles", dir_s]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("no tileset.json"),
        "{}",
        output_text(&out)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[tokio::test]
async fn delft_as_3d_tiles_passes_the_validators() {
    if !common::have_data(DELFT) {
        return;
    }
    let db = TestDb::migrated(28992).await;
    common::work_delft(&db);
    let out_dir = tempfile::tempdir().unwrap();
    let dir = out_dir.path().join("delft");
    let out = db.tetto(&[
        "export",
        "3dtiles",
        dir.to_str().unwrap(),
        "--max-per-tile",
        "40",
    ]);
    assert!(out.status.success(), "{}", output_text(&out));
    let Some(checked) = check_tileset(&db, &dir, "geom").await else {
        return;
    };
    assert_eq!(checked.refs.len(), 160);
    assert_eq!(checked.refs, stored_refs(&db).await);
    // The roof types reached the feature table.
    let types: BTreeMap<String, usize> = std::fs::read_dir(dir.join("content"))
        .unwrap()
        .flat_map(|e| Glb::read(&e.unwrap().path()).strings("roof_type"))
        .fold(BTreeMap::new(), |mut m, t| {
            *m.entry(t).or_default() += 1;
            m
        });
    assert!(types.len() >= 3, "{types:?}");
}
