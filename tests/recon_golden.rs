//! Reconstruction output is pinned: the same inputs give the recorded bytes (no
//! database). The stage refactoring of issue 13 kept the bytes recorded before it; they
//! were re-recorded once after, for the meant changes that followed (val3dity's
//! straight-vertex cleaning, the face attributes of `geom::model`, issue 20's
//! mixed-wing stages), and again in session 5 for the merging of graph vertices closer
//! than 10 cm (`solid::merge_close_vertices`, val3dity 204 at millimetre coordinates).
//!
//! Two building sets are reconstructed single-threaded with the default [`Params`]:
//! a synthetic town with the parameters spelled out in [`town_params`], and the 160
//! Delft footprints of `delft-3dfier-ahn3-bgt` with their AHN3 points, cropped and
//! grounded as `examples/recon_eval.rs` does (0.5 m buffer, a flat ground at the 10th
//! percentile of the class-2 returns within 5 m). Each result is serialized in full
//! as `tests/recon_determinism.rs` does (every solid's coordinates as f64 bits, the
//! LoD, the reason, every attribute except the elapsed times); the test compares one
//! SHA-256 per set, and a short hash per building to name the first that differs.
//!
//! A change that is meant to alter the output (a new generator building mix, a better
//! roof) re-records the constants: on a mismatch the test prints the current tables
//! in Rust syntax to paste over [`TOWN_SHA256`], [`TOWN`], [`DELFT_SHA256`] and
//! [`DELFT`]. The shared data must be present: without it the Delft test fails (or,
//! with `TETTO_ALLOW_SKIP=1`, skips and is listed by `make test`).

mod common;

use common::recon_bytes::serialize;

use std::path::Path;

use geo::{BoundingRect, Contains, Coord, Distance, Euclidean, LineString, MultiPolygon};
use geo::{Point, Polygon};
use rstar::Envelope;
use rstar::{primitives::GeomWithData, RTree, AABB};
use sha2::{Digest, Sha256};
use tetto::geom::{class, FlatGround, Ground, LidarPoint};
use tetto::recon::{reconstruct, BuildingInput, Params};
use tetto::synth::{generate_town, Stock, TerrainKind, TownParams};
use tetto::terrain::DtmMosaic;

/// The town of `tests/recon_determinism.rs`, every field named.
fn town_params() -> TownParams {
    TownParams {
        seed: 11,
        buildings: 150,
        density_pts_m2: 8.0,
        noise_m: 0.04,
        terrain: TerrainKind::Undulating {
            amplitude_m: 0.6,
            wavelength_m: 250.0,
        },
        trees: true,
        gaps: true,
        wall_points: true,
        origin: (85000.0, 447000.0),
        epsg: 28992,
        dtm_cell_m: 0.5,
        stock: Stock::Legacy,
    }
}

/// The bounding box of `fp` grown by `m` metres.
fn grown_box(fp: &MultiPolygon<f64>, m: f64) -> AABB<[f64; 2]> {
    let r = fp.bounding_rect().expect("a footprint has a bounding box");
    AABB::from_corners(
        [r.min().x - m, r.min().y - m],
        [r.max().x + m, r.max().y + m],
    )
}

/// The `candidates` within 0.5 m of `fp`, in their order.
fn crop(fp: &MultiPolygon<f64>, candidates: impl Iterator<Item = LidarPoint>) -> Vec<LidarPoint> {
    let env = grown_box(fp, 0.5);
    candidates
        .filter(|p| env.contains_point(&[p.x, p.y]))
        .filter(|p| {
            let q = Point::new(p.x, p.y);
            fp.contains(&q) || Euclidean.distance(&q, fp) <= 0.5
        })
        .collect()
}

fn read_laz(path: &Path) -> Vec<LidarPoint> {
    let mut reader =
        las::Reader::from_path(path).unwrap_or_else(|e| panic!("opening {}: {e}", path.display()));
    let pd = reader
        .read_all()
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    pd.x()
        .zip(pd.y())
        .zip(pd.z())
        .zip(pd.classification())
        .zip(pd.return_number().zip(pd.number_of_returns()))
        .map(
            |((((x, y), z), class), (return_number, number_of_returns))| LidarPoint {
                x,
                y,
                z,
                class,
                return_number,
                number_of_returns,
            },
        )
        .collect()
}

fn ring(v: &serde_json::Value) -> LineString<f64> {
    let coords = v
        .as_array()
        .expect("a ring is an array")
        .iter()
        .map(|c| Coord {
            x: c[0].as_f64().expect("x"),
            y: c[1].as_f64().expect("y"),
        })
        .collect();
    LineString(coords)
}

fn polygon(v: &serde_json::Value) -> Polygon<f64> {
    let mut rings = v
        .as_array()
        .expect("a polygon is an array")
        .iter()
        .map(ring);
    let exterior = rings.next().expect("an exterior ring");
    Polygon::new(exterior, rings.collect())
}

/// The Delft footprints in file order: (BAG id, footprint).
fn read_footprints(path: &Path) -> Vec<(String, MultiPolygon<f64>)> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let json: serde_json::Value = serde_json::from_str(&text).expect("footprints are JSON");
    json["features"]
        .as_array()
        .expect("features")
        .iter()
        .map(|f| {
            let id = f["properties"]["identificatiebagpnd"]
                .as_str()
                .expect("identificatiebagpnd")
                .to_string();
            let g = &f["geometry"];
            let mp = match g["type"].as_str() {
                Some("Polygon") => MultiPolygon(vec![polygon(&g["coordinates"])]),
                Some("MultiPolygon") => MultiPolygon(
                    g["coordinates"]
                        .as_array()
                        .expect("polygons")
                        .iter()
                        .map(polygon)
                        .collect(),
                ),
                other => panic!("footprint {id}: geometry {other:?}"),
            };
            (id, mp)
        })
        .collect()
}

/// The 10th percentile (nearest rank) of `v`.
fn p10(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((0.1 * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)]
}

/// (building id, serialized result) per building, in input order.
type Outputs = Vec<(String, Vec<u8>)>;

fn town_outputs() -> Outputs {
    let town = generate_town(&town_params());
    let ground = DtmMosaic::new(vec![town.dtm.clone()]).expect("town DTM");
    let params = Params::default();
    town.buildings
        .iter()
        .map(|b| {
            // In the points' order, as tests/recon_determinism.rs crops.
            let points = crop(&b.footprint, town.points.iter().copied());
            let input = BuildingInput {
                footprint: &b.footprint,
                points: &points,
                ground: &ground,
            };
            (
                b.reference.clone(),
                serialize(&reconstruct(&input, &params)),
            )
        })
        .collect()
}

fn delft_outputs() -> Outputs {
    let dir = common::data("delft-3dfier-ahn3-bgt");
    let mut pts = read_laz(&dir.join("ahn3/ahn3_cropped_1.laz"));
    pts.extend(read_laz(&dir.join("ahn3/ahn3_cropped_2.laz")));
    let fps = read_footprints(&dir.join("footprints_bgt_pand.geojson"));
    assert_eq!(fps.len(), 160, "Delft footprints");
    let tree = RTree::bulk_load(
        pts.iter()
            .enumerate()
            .map(|(i, p)| GeomWithData::new([p.x, p.y], i))
            .collect(),
    );
    let params = Params::default();
    fps.iter()
        .map(|(id, fp)| {
            // In the R-tree's order, as examples/recon_eval.rs crops.
            let near = tree
                .locate_in_envelope(&grown_box(fp, 0.5))
                .map(|g| pts[g.data]);
            let points = crop(fp, near);
            let gz: Vec<f64> = tree
                .locate_in_envelope(&grown_box(fp, 5.0))
                .map(|g| &pts[g.data])
                .filter(|p| p.class == class::GROUND)
                .map(|p| p.z)
                .collect();
            let ground = FlatGround(if gz.is_empty() {
                points.iter().map(|p| p.z).fold(f64::MAX, f64::min) - 3.0
            } else {
                p10(&gz)
            });
            let ground: &dyn Ground = &ground;
            let input = BuildingInput {
                footprint: fp,
                points: &points,
                ground,
            };
            (id.clone(), serialize(&reconstruct(&input, &params)))
        })
        .collect()
}

/// SHA-256 of the whole set (ids and bytes, length-prefixed, in order), hex.
fn set_hash(outputs: &Outputs) -> String {
    let mut h = Sha256::new();
    for (id, bytes) in outputs {
        h.update((id.len() as u64).to_le_bytes());
        h.update(id.as_bytes());
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    }
    hex::encode(h.finalize())
}

/// The first 16 hex digits of a building's SHA-256.
fn building_hash(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))[..16].to_string()
}

/// Fails naming the first building that differs from `recorded`, after printing the
/// current tables to paste when the change is meant.
fn assert_same(name: &str, outputs: &Outputs, set_recorded: &str, recorded: &[(&str, &str)]) {
    let got = set_hash(outputs);
    if got == set_recorded {
        return;
    }
    let upper = name.to_uppercase();
    eprintln!("const {upper}_SHA256: &str = \"{got}\";");
    eprintln!("const {upper}: [(&str, &str); {}] = [", outputs.len());
    for (id, bytes) in outputs {
        eprintln!("    (\"{id}\", \"{}\"),", building_hash(bytes));
    }
    eprintln!("];");
    let first = outputs.iter().enumerate().find(|(i, (id, bytes))| {
        recorded
            .get(*i)
            .is_none_or(|(rid, rh)| rid != id || *rh != building_hash(bytes))
    });
    let differing = outputs
        .iter()
        .enumerate()
        .filter(|(i, (id, bytes))| {
            recorded
                .get(*i)
                .is_none_or(|(rid, rh)| rid != id || *rh != building_hash(bytes))
        })
        .count();
    match first {
        Some((i, (id, _))) => panic!(
            "{name}: set hash {got} is not the recorded {set_recorded}; {differing} of {} \
             buildings differ, the first is #{i} {id} (recorded: {:?})",
            outputs.len(),
            recorded.get(i)
        ),
        None => panic!(
            "{name}: set hash {got} is not the recorded {set_recorded}, yet every building \
             hash matches ({} recorded for {} buildings)",
            recorded.len(),
            outputs.len()
        ),
    }
}

#[test]
fn the_synthetic_town_reconstructs_to_the_recorded_bytes() {
    let outputs = town_outputs();
    assert_eq!(outputs.len(), 150);
    assert!(
        outputs.iter().all(|(_, b)| b.len() > 1000),
        "every building gives a solid"
    );
    assert_same("town", &outputs, TOWN_SHA256, &TOWN);
}

#[test]
fn the_delft_buildings_reconstruct_to_the_recorded_bytes() {
    if !common::have_data("delft-3dfier-ahn3-bgt") {
        return;
    }
    let outputs = delft_outputs();
    assert_same("delft", &outputs, DELFT_SHA256, &DELFT);
}

// Recorded from commit 7b7caf3 (before the stage refactoring), release profile.
const TOWN_SHA256: &str = "5ce508d7d894c9299a6cd4e4041cf32565a95d77eb1eb5abea11b10ee84df7a6";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "0561adaae2c06a1b"),
    ("synth-000001", "b3e54645dee68c56"),
    ("synth-000002", "d61dc330c7313230"),
    ("synth-000003", "c4f39a328a36af69"),
    ("synth-000004", "5a60a17c13b9026c"),
    ("synth-000005", "830a60df213a0d0f"),
    ("synth-000006", "590367c4c89cd1d4"),
    ("synth-000007", "9b45992925443093"),
    ("synth-000008", "147f1b5331f014e1"),
    ("synth-000009", "9318558831d2f38b"),
    ("synth-000010", "8ac61433c4673bd5"),
    ("synth-000011", "dcd3d1e8e354d1a7"),
    ("synth-000012", "4f627f7f6ea8f10a"),
    ("synth-000013", "2d92e0e144f8fba7"),
    ("synth-000014", "269b802b1ea8ff04"),
    ("synth-000015", "0578d0d5b8c342d2"),
    ("synth-000016", "7557eaae292c6fb5"),
    ("synth-000017", "a95621fa392bb869"),
    ("synth-000018", "94836beb8657e509"),
    ("synth-000019", "67899e4133ebab42"),
    ("synth-000020", "134db22d505f7ae4"),
    ("synth-000021", "2ce13a90df933e44"),
    ("synth-000022", "47931693b28a1aff"),
    ("synth-000023", "c6defa0d1aa60a9a"),
    ("synth-000024", "fbb73364e060097d"),
    ("synth-000025", "ac83448897981500"),
    ("synth-000026", "e5519c7c43b6609f"),
    ("synth-000027", "78942e5f65b78329"),
    ("synth-000028", "4b5dc50ac5537f78"),
    ("synth-000029", "b524913895dff77a"),
    ("synth-000030", "a03b31f6db49d802"),
    ("synth-000031", "cf9f795da70b04b4"),
    ("synth-000032", "ecc24c68e72afc9c"),
    ("synth-000033", "3ccb2c9198ac8a78"),
    ("synth-000034", "a44650fed9f8c601"),
    ("synth-000035", "74719401df83ea61"),
    ("synth-000036", "71dafa0afafb2e36"),
    ("synth-000037", "6d96b4dd41432ab7"),
    ("synth-000038", "d4f009ee69807443"),
    ("synth-000039", "ed5e9bc562eef706"),
    ("synth-000040", "c59fbeb42625a67a"),
    ("synth-000041", "b5276c3b1b4d67eb"),
    ("synth-000042", "971a5c4caf6c1c07"),
    ("synth-000043", "024f1b6ce4bfed90"),
    ("synth-000044", "cc19d5ecec6f730a"),
    ("synth-000045", "01825c87f105aa66"),
    ("synth-000046", "5e979000e83e2683"),
    ("synth-000047", "72c3f7a438ca7d2b"),
    ("synth-000048", "d481703995f9ba62"),
    ("synth-000049", "27480d3e49cb105f"),
    ("synth-000050", "782897c4755cf513"),
    ("synth-000051", "a9335fd8ac9bf218"),
    ("synth-000052", "587ab796290e5978"),
    ("synth-000053", "ec477d2894c66f3f"),
    ("synth-000054", "8d7b87d4ffd715e3"),
    ("synth-000055", "f7f3193c497b4f9a"),
    ("synth-000056", "35cfb5dac6034cc2"),
    ("synth-000057", "91f290b5e966d5e4"),
    ("synth-000058", "178b7efb1ed9392b"),
    ("synth-000059", "98a585d60721854e"),
    ("synth-000060", "f213164312c626f1"),
    ("synth-000061", "7d2d78356327cc01"),
    ("synth-000062", "1e5f57536c3d61cd"),
    ("synth-000063", "533558781e9e9c1d"),
    ("synth-000064", "8e18c86432d76171"),
    ("synth-000065", "b4e882539b8aff3d"),
    ("synth-000066", "69e87fc66fdf15cd"),
    ("synth-000067", "a7263b815b0c777a"),
    ("synth-000068", "3907804218f469bc"),
    ("synth-000069", "35a7e72e44059fa3"),
    ("synth-000070", "308d5baf8c1b1413"),
    ("synth-000071", "c269fae063fe51ad"),
    ("synth-000072", "656f778582d4d351"),
    ("synth-000073", "7fc627f9998b4cda"),
    ("synth-000074", "81aa56c57ea2a1c1"),
    ("synth-000075", "06223be729cbb9a9"),
    ("synth-000076", "1434e65cfc99550d"),
    ("synth-000077", "07709a6c064c622e"),
    ("synth-000078", "1131035c10a710c0"),
    ("synth-000079", "5e51fde8e0b4d4ae"),
    ("synth-000080", "1dd26c0dba4c114f"),
    ("synth-000081", "3aec5ac5e157d780"),
    ("synth-000082", "a8c17abfac3b005e"),
    ("synth-000083", "fee791ef974dbaef"),
    ("synth-000084", "72c43a1aeb275506"),
    ("synth-000085", "3d9c64bd52d22198"),
    ("synth-000086", "3a0e05e45a083606"),
    ("synth-000087", "fec85fa959d18d50"),
    ("synth-000088", "bcd50bd4a709bf35"),
    ("synth-000089", "10ed615be4675b76"),
    ("synth-000090", "0d74248e989b9a5e"),
    ("synth-000091", "874cf4baf50e36c0"),
    ("synth-000092", "4a3966d590ea4195"),
    ("synth-000093", "3b60509f5478d570"),
    ("synth-000094", "1f5a12b8a6b30916"),
    ("synth-000095", "b434efdcf8f47764"),
    ("synth-000096", "13aa1f7c434a55e3"),
    ("synth-000097", "21195811d427ed43"),
    ("synth-000098", "af7306da7743d741"),
    ("synth-000099", "0e6e6c5245efa1c0"),
    ("synth-000100", "58dd080a2c2f0174"),
    ("synth-000101", "e110ee7829c78e12"),
    ("synth-000102", "a8f635b172030fc3"),
    ("synth-000103", "4088df1dd1951740"),
    ("synth-000104", "6a48dd15a91938b4"),
    ("synth-000105", "ec27d57355209436"),
    ("synth-000106", "c6b613707cf1fb45"),
    ("synth-000107", "a5b57888519436f1"),
    ("synth-000108", "553041c6c4280dd5"),
    ("synth-000109", "2d10bbd8a5c85455"),
    ("synth-000110", "f2f230cf0193937c"),
    ("synth-000111", "264488d9e3f2e166"),
    ("synth-000112", "0543e9ebe2bde6bd"),
    ("synth-000113", "9ec1ea0425c3b7ab"),
    ("synth-000114", "099c7ade88b6815c"),
    ("synth-000115", "c0ff24b9c897eebf"),
    ("synth-000116", "0a67ed71644f84b7"),
    ("synth-000117", "91b441c03c31b73e"),
    ("synth-000118", "939bbe588c42a37e"),
    ("synth-000119", "8a3bc2c25eb64850"),
    ("synth-000120", "5a5fc01a8d13f038"),
    ("synth-000121", "f8e64393b9bf69d1"),
    ("synth-000122", "c3e2991bc6de4036"),
    ("synth-000123", "c74d8d883a422d44"),
    ("synth-000124", "1f90e34503a9b26c"),
    ("synth-000125", "460e834b762a8638"),
    ("synth-000126", "36934e3287ee9e8c"),
    ("synth-000127", "93cf6a080ca30edc"),
    ("synth-000128", "e316ad6927885467"),
    ("synth-000129", "e7192e7d7909d673"),
    ("synth-000130", "ffc4eaebbcf342bf"),
    ("synth-000131", "71427fcfbe721ca9"),
    ("synth-000132", "b35c1fb90751edc1"),
    ("synth-000133", "d894a19ed5f4f865"),
    ("synth-000134", "981354d93955a783"),
    ("synth-000135", "9f5d0e35b62d91b8"),
    ("synth-000136", "7e0267ae8216bddc"),
    ("synth-000137", "01a94ec907865a25"),
    ("synth-000138", "f6e4f4947bc1677f"),
    ("synth-000139", "29b89ddb1638a453"),
    ("synth-000140", "bff59d345e828668"),
    ("synth-000141", "bf5c9b42f2e62898"),
    ("synth-000142", "bb8891f4bc026aee"),
    ("synth-000143", "1b99a0bc295c0c79"),
    ("synth-000144", "80eb7a6bfd014dd4"),
    ("synth-000145", "b1cfb2be84d7208c"),
    ("synth-000146", "11ba7bc994e1c7f9"),
    ("synth-000147", "527e5e442cc80922"),
    ("synth-000148", "5ba05c46969fa2aa"),
    ("synth-000149", "5321514d9c6d6602"),
];
const DELFT_SHA256: &str = "f5c4a17ee4586a6e3891d139cfc3093e4707c3333a377016dc81229b1fe97676";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "af5306064c290b25"),
    ("503100000017303", "30e2d33350698dfc"),
    ("503100000022860", "33ad4080421cebe5"),
    ("503100000028000", "d251eb3c96ba64d5"),
    ("503100000026158", "42eca3ffd9040324"),
    ("503100000026151", "ee0166f51e2f9e2f"),
    ("503100000022861", "b9ba20120f29d7a9"),
    ("503100000004645", "bca0f26dd8c4ec1a"),
    ("503100000017310", "362e262bdc22f1bb"),
    ("503100000004637", "bd1dec0ba8defd0e"),
    ("503100000026308", "2744e5706e96f616"),
    ("503100000026230", "5b4c2206317655d5"),
    ("503100000026153", "a16f4504125998c1"),
    ("503100000004643", "a37b740aaf4c586c"),
    ("503100000004636", "60d09a1aa0e96428"),
    ("503100000026237", "55cc14b643d7a7d1"),
    ("503100000026235", "bd7f91de20bcdcd7"),
    ("503100000026219", "6b0bd3f7d6cbedf8"),
    ("503100000029881", "663fb767f5746825"),
    ("503100000018519", "5214c0c931415390"),
    ("503100000026302", "cfa78d62b136af25"),
    ("503100000027996", "3e186cf275bf27c7"),
    ("503100000026299", "ca5cad7aeae99754"),
    ("503100000018596", "a9af3cc96aaa7d57"),
    ("503100000026312", "fbae7f2c273356a3"),
    ("503100000032235", "d74b7bedc3ae9e22"),
    ("503100000027889", "32278bb0eae8a9cc"),
    ("503100000017311", "efcfb6bada5e7f66"),
    ("503100000027998", "301273e2fc33adb3"),
    ("503100000018601", "145ebe4df9e65269"),
    ("503100000017409", "0758c3f0dcfd0c73"),
    ("503100000017313", "a4f7cc8390f4fd09"),
    ("503100000029882", "a6cc2f6b9d9d6798"),
    ("503100000017405", "9189ecf167c4d475"),
    ("503100000027887", "d4fbc78810e8bab2"),
    ("503100000017219", "6d68ee9c070f3ac0"),
    ("503100000017415", "555a92f3cfaba8c7"),
    ("503100000032720", "1011d20d14d7b5a7"),
    ("503100000018593", "3c9611a0da5779f2"),
    ("503100000018591", "12fd60304133e9e8"),
    ("503100000017414", "59dd0ca1d3dd470e"),
    ("503100000026227", "f70ffe29257e59e3"),
    ("503100000027891", "6efecc38efb31ba6"),
    ("503100000032723", "3678bb98e9e46ba0"),
    ("503100000018588", "397f3734a0081eea"),
    ("503100000027890", "9a091e6590661f77"),
    ("503100000017309", "9d34db06d60faf1c"),
    ("503100000026231", "25dd1d5e2b3d783d"),
    ("503100000017420", "0eb240957a055edf"),
    ("503100000026313", "623064d71950623b"),
    ("503100000022862", "31a22019a1ca368e"),
    ("503100000017215", "cafead9f7ddc387d"),
    ("503100000026218", "787f8cae6016eba5"),
    ("503100000018606", "3f63b9de6d32f8c5"),
    ("503100000026304", "a3f3c5fa42528066"),
    ("503100000018594", "acd2c6bb45b92d3b"),
    ("503100000026306", "f9a228698fb9a750"),
    ("503100000022859", "cdf3c0d9b7380c27"),
    ("503100000022786", "2d3ca553875e301c"),
    ("503100000022788", "c482f2c67185217f"),
    ("503100000029914", "a64f27a7d6dd2af5"),
    ("503100000004640", "6328298d2e4650a6"),
    ("503100000004048", "79206fa1870e216e"),
    ("503100000018598", "e85aad62e57719da"),
    ("503100000018600", "511202c2d11aa068"),
    ("503100000017408", "8286d940c12598cf"),
    ("503100000018590", "c452a050f3b1e38a"),
    ("503100000005344", "8aaf214bf7584fb7"),
    ("503100000018610", "ae03c23294fac82d"),
    ("503100000017220", "c4f9521de7406198"),
    ("503100000017412", "d310a7500e97e7ab"),
    ("503100000017315", "8d26fc07c1959b7e"),
    ("503100000032718", "ae59e6e01b9c8450"),
    ("503100000004647", "4fc99cd51644f9c3"),
    ("503100000004642", "61881830d7a6f8c8"),
    ("503100000026236", "8fc1929be12ef052"),
    ("503100000026226", "2d97d7be169a03f5"),
    ("503100000026220", "4b976493a1cd5e0d"),
    ("503100000026154", "843b5b76cff262a9"),
    ("503100000026229", "d2a7eb86e4edb4fb"),
    ("503100000017410", "8ed79ea9b100c092"),
    ("503100000017422", "75b739aea753053a"),
    ("503100000026233", "e1f22278aa5366da"),
    ("503100000017218", "9cad3465e8b5dee2"),
    ("503100000022858", "c290c960a3e3b3d5"),
    ("503100000026300", "f6868f8def4e7fa6"),
    ("503100000026232", "19ba1c417e197bdd"),
    ("503100000022857", "8b4dc1fe5b119e54"),
    ("503100000017424", "e7299f91507d48c7"),
    ("503100000029913", "cdef0739489d3a56"),
    ("503100000004646", "53ff7c8aa25be256"),
    ("503100000018589", "8611968b7e8ea156"),
    ("503100000027892", "e1f5ea81bbd792c6"),
    ("503100000017418", "cc4537c9b3be1574"),
    ("503100000000035", "673034ad4f820754"),
    ("503100000017416", "f9b1a723ea59d2f7"),
    ("503100000026298", "dee57c6a081e9f61"),
    ("503100000018599", "0d816b5879fd38c7"),
    ("503100000017502", "dada404f26f1be10"),
    ("503100000018609", "09812617fcfa312f"),
    ("503100000027999", "8f94fd02d5725ff4"),
    ("503100000018605", "6ff4a0fbf704ceb1"),
    ("503100000004630", "4a11f60c07647952"),
    ("503100000018611", "019529f4e9200eb3"),
    ("503100000026225", "8e6fe593b43fbe55"),
    ("503100000018602", "7de7673624249afe"),
    ("503100000022856", "aac0ac45b1d04f1f"),
    ("503100000017308", "70f0048ceac1c0bd"),
    ("503100000026307", "c7ad6fa2dd530e5c"),
    ("503100000017407", "3c00751f08d82a8c"),
    ("503100000004571", "9040bfa5cf6c9596"),
    ("503100000018608", "7c0b5f97dd21da03"),
    ("503100000018517", "a9959d9543d6ab27"),
    ("503100000026152", "5c951cadd1891795"),
    ("503100000026305", "6089d11bfd685a1e"),
    ("503100000017403", "8679b7db116ec39e"),
    ("503100000018607", "a8d267d93b78bfe0"),
    ("503100000027997", "4958e8de84ac8120"),
    ("503100000026310", "8da74c821aed390f"),
    ("503100000026228", "09047b8c7f151b7a"),
    ("503100000017045", "8b57b42f4b81cc67"),
    ("503100000017304", "5d37b1920c16810a"),
    ("503100000032234", "4cb2fec4626f8536"),
    ("503100000026222", "c16c22ddc52674ca"),
    ("503100000017318", "ce93b40981a05a92"),
    ("503100000022863", "55379bd0c5e5a560"),
    ("503100000026309", "a8a86b9287f8ab21"),
    ("503100000017317", "818e6255795651c1"),
    ("503100000032719", "e4f188feddd568f4"),
    ("503100000026315", "052cd80eb4bbbcaa"),
    ("503100000026234", "ca6eb1850c5e0043"),
    ("503100000026157", "147cc50d7f9e2ff7"),
    ("503100000022784", "2b5af33a6fce6d19"),
    ("503100000017417", "1f6164a7e379428d"),
    ("503100000017501", "6d4e837ebfd0c03b"),
    ("503100000018604", "5548b8499fc16898"),
    ("503100000025336", "096515cdcaf8c63f"),
    ("503100000004644", "61028d27054047fe"),
    ("503100000026303", "62177cc5976ef8f7"),
    ("503100000017316", "49047c28ac3b94dd"),
    ("503100000032721", "57f1abb447907f03"),
    ("503100000018587", "eeee0c72282c55e2"),
    ("503100000018595", "4a1ab13b1671e712"),
    ("503100000026224", "f2d3183901e22e8f"),
    ("503100000017307", "b6a86137316c3fcc"),
    ("503100000026221", "ea8c1289d8b0157a"),
    ("503100000018597", "6d341f5d6447d215"),
    ("503100000017221", "ddbf90151f8fa5a4"),
    ("503100000026156", "fdc874820729f197"),
    ("503100000032725", "33ef2972e58a8a6f"),
    ("503100000022785", "1e34aff93f71809f"),
    ("503100000017319", "27b3f97f363a838d"),
    ("503100000026155", "72b4770b2ce0fd81"),
    ("503100000017320", "06eb3ee5b4178ae9"),
    ("503100000033625", "143888cf9825d55f"),
    ("503100000026301", "88af99c2337a0918"),
    ("503100000026311", "20a9cba86490bac6"),
    ("503100000022787", "8b7d63eafa357991"),
    ("503100000017314", "b48243e817a38faf"),
    ("503100000028346", "235127b6bd373514"),
];
