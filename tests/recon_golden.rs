//! Reconstruction output is pinned: the same inputs give the recorded bytes (no
//! database). The stage refactoring of issue 13 kept the bytes recorded before it; they
//! were re-recorded once after, for the meant changes that followed (val3dity's
//! straight-vertex cleaning, the face attributes of `geom::model`, issue 20's
//! mixed-wing stages), and again in session 5 for the merging of graph vertices closer
//! than 10 cm (`solid::merge_close_vertices`, val3dity 204 at millimetre coordinates),
//! and in session 8 for the arrangement's cells thinner than 3 cm (`arrangement::
//! MIN_CELL_WIDTH_M`: a thin piece of a cut is folded across it, or the cut refused),
//! and for the feet that inner vertices within 6 cm of the outline get on it
//! (`solid::SPIKE_TOL`: a thin roof spike is triangulated across, val3dity 204 at
//! millimetre coordinates; 6 town and 19 Delft buildings gain outline vertices),
//! and in session 9 for the footprint corners kept where a line meets the outline
//! millimetres beside them (`solid::MAX_STRAIGHT_TURN_SIN`; 5 town buildings and 1
//! Delft building change), and in session 10 for step edges that count only the links
//! crossing them and the steps traced by links a ridge leaves unexplained
//! (`lines::MIN_CROSS_SIN`; 84 town and 133 Delft buildings change), and in
//! session 11 for planes that merge only when each one's points fit the joint plane
//! about as well as their own, and for small superstructure tops left out
//! (`planes::MERGE_RESIDUAL_GROWTH`, `planes::SUPERSTRUCTURE_MAX_RATIO`; 27 town and 19
//! Delft buildings change), and in session 13 for the length of a line inside a
//! cell counted per stretch between boundary crossings, with a line along a cell's
//! edge (within a micrometre) not inside it (`arrangement::length_inside`; 1 town and
//! 5 Delft buildings change), and in session 14 for near-flat planes levelled only
//! where levelling moves their points by at most twice their scatter
//! (`planes::levelling_fits`; no town and 2 Delft buildings change).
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
const TOWN_SHA256: &str = "0a32c7512a196c45c728f78ab6ec465111ee71d5f2397036187d87d38db081ff";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "7e70a08262d33ee4"),
    ("synth-000001", "60ff0011395efd68"),
    ("synth-000002", "5bf52167b97db10a"),
    ("synth-000003", "34a5d42f36f40b1e"),
    ("synth-000004", "ee10fd656ec4ce43"),
    ("synth-000005", "3eec52c0a423b9c2"),
    ("synth-000006", "7bec6c67c22a091f"),
    ("synth-000007", "f2a99072b1428f04"),
    ("synth-000008", "15a2a0bae3280b6b"),
    ("synth-000009", "fa3172149c80adba"),
    ("synth-000010", "f23454d2c4c8d8d1"),
    ("synth-000011", "b8aaf6cb6064594d"),
    ("synth-000012", "31d7ef4f82882502"),
    ("synth-000013", "3e1f15796a7aaa2e"),
    ("synth-000014", "7259a2b9065503a2"),
    ("synth-000015", "24f9592227745f6c"),
    ("synth-000016", "35d5ee35bec40243"),
    ("synth-000017", "fb3c7615bda3c2be"),
    ("synth-000018", "91700bfb228e68b2"),
    ("synth-000019", "8120e9e42ef6b89b"),
    ("synth-000020", "72a2b891be12dca1"),
    ("synth-000021", "17e3e2cd6d285df8"),
    ("synth-000022", "c3e7209652921c7e"),
    ("synth-000023", "a218a9e5f14d317b"),
    ("synth-000024", "b3d88bb1329182df"),
    ("synth-000025", "15a2d151b77c9112"),
    ("synth-000026", "0fde0ed3f6d24ff2"),
    ("synth-000027", "e0755625bc5c48de"),
    ("synth-000028", "df812eec6b7d0fc6"),
    ("synth-000029", "9f384d62c7fbaef5"),
    ("synth-000030", "de9edc85afb3f3ae"),
    ("synth-000031", "82fccb9bc94bdc8a"),
    ("synth-000032", "ace5ee5d51d3bc10"),
    ("synth-000033", "dcc4e1df78041d7b"),
    ("synth-000034", "a335012671b2dbf0"),
    ("synth-000035", "365d8b9222a9ea14"),
    ("synth-000036", "2fb65972f016d863"),
    ("synth-000037", "9530f081445145fc"),
    ("synth-000038", "88e0a4f813999177"),
    ("synth-000039", "3feb19a56fbd9c56"),
    ("synth-000040", "338675936f7e071b"),
    ("synth-000041", "fe22e26060d17c6f"),
    ("synth-000042", "df4250d185bb716d"),
    ("synth-000043", "dc85c40617a5ceb4"),
    ("synth-000044", "20710446689e48bc"),
    ("synth-000045", "3da3e44e62a96242"),
    ("synth-000046", "abed2063fcd1df88"),
    ("synth-000047", "fc70018e6029ba2f"),
    ("synth-000048", "60a5f77c35cd2e73"),
    ("synth-000049", "2eae745b0d659274"),
    ("synth-000050", "a76a2e22453eb668"),
    ("synth-000051", "511cf9a3cfa46a0e"),
    ("synth-000052", "489976bfc760fadc"),
    ("synth-000053", "b933a2256486483e"),
    ("synth-000054", "cd537c61a5e128fb"),
    ("synth-000055", "b157a719122a820f"),
    ("synth-000056", "5b00d5feeb311efe"),
    ("synth-000057", "959695434a0bba2a"),
    ("synth-000058", "cb05b24eda1fd3b0"),
    ("synth-000059", "3af77ebf6433d730"),
    ("synth-000060", "6720bbb351dece3e"),
    ("synth-000061", "1810293ed7b607d7"),
    ("synth-000062", "9b3021a058d2d02d"),
    ("synth-000063", "bb52a27263e8d564"),
    ("synth-000064", "d8c9c9fd2d8b98dc"),
    ("synth-000065", "920e2b2edf0f3612"),
    ("synth-000066", "4f7682f4e326f155"),
    ("synth-000067", "27b77a879145af44"),
    ("synth-000068", "1a36868ed01bb998"),
    ("synth-000069", "55c933f36fe945e2"),
    ("synth-000070", "787911376df09495"),
    ("synth-000071", "a70027af36e2dba4"),
    ("synth-000072", "5c1829d692b30207"),
    ("synth-000073", "5ac7c16088c9490e"),
    ("synth-000074", "afb9fa218e234815"),
    ("synth-000075", "92597ddb478639a8"),
    ("synth-000076", "832a26be2b9e9631"),
    ("synth-000077", "ec7a7326d385705e"),
    ("synth-000078", "c31bfd0199b0c950"),
    ("synth-000079", "c9517e430f786024"),
    ("synth-000080", "0c81467bfe928976"),
    ("synth-000081", "b7ccaa7c371d0018"),
    ("synth-000082", "4ff78e9404debad4"),
    ("synth-000083", "9d09218e4a1e79d3"),
    ("synth-000084", "300e046a9d84bf8d"),
    ("synth-000085", "078743a9eeb25275"),
    ("synth-000086", "b2b876833b0d8292"),
    ("synth-000087", "a24376d8e8b59747"),
    ("synth-000088", "1804c19eb296d8ac"),
    ("synth-000089", "58c39ccb0e3ace3f"),
    ("synth-000090", "f77c904f1314c704"),
    ("synth-000091", "7414814267facadb"),
    ("synth-000092", "89c78d50724a8e34"),
    ("synth-000093", "1d441a8c216f7eb8"),
    ("synth-000094", "01f2d7c59683f38e"),
    ("synth-000095", "68edf2d9b65b959b"),
    ("synth-000096", "75a0e29246939ab2"),
    ("synth-000097", "f56e330d42e2b53e"),
    ("synth-000098", "f3a528a00e165199"),
    ("synth-000099", "b9b9c41bb1831d7f"),
    ("synth-000100", "94d73f7a4bdd29a6"),
    ("synth-000101", "68820d6268ad500a"),
    ("synth-000102", "b9a3b1d459ebc795"),
    ("synth-000103", "c796ab67e0118243"),
    ("synth-000104", "91470d943b939fa5"),
    ("synth-000105", "571b7287917deca6"),
    ("synth-000106", "7ec342b4ff40c46a"),
    ("synth-000107", "93ad75114bfcd406"),
    ("synth-000108", "a090ededaf06d610"),
    ("synth-000109", "23be0335f547a594"),
    ("synth-000110", "37e38a1a2ecb8107"),
    ("synth-000111", "8b013d373b316456"),
    ("synth-000112", "0fd150af256aa926"),
    ("synth-000113", "5373970f234640b8"),
    ("synth-000114", "6446281436cc447e"),
    ("synth-000115", "6e7182cc4ff6e62b"),
    ("synth-000116", "b5e4a70480f77cbf"),
    ("synth-000117", "ed6a31bcdbf504cb"),
    ("synth-000118", "43fe700bae283640"),
    ("synth-000119", "0b140abdbcebba1c"),
    ("synth-000120", "3d05535739763ef1"),
    ("synth-000121", "89f10b0c9dafcfd3"),
    ("synth-000122", "5178c02f48a4bacc"),
    ("synth-000123", "4ee2be749d32c863"),
    ("synth-000124", "48f80fe84b7a0972"),
    ("synth-000125", "3d07bd3b2535b0d0"),
    ("synth-000126", "70ebc4358139497c"),
    ("synth-000127", "5b024d1820c8d625"),
    ("synth-000128", "35c50ee36d332956"),
    ("synth-000129", "104c73bc2d271c2a"),
    ("synth-000130", "798ab8c985fab87f"),
    ("synth-000131", "e522e4a8b90f869c"),
    ("synth-000132", "8993a1b5c0ae1536"),
    ("synth-000133", "ae82ffaa0f451211"),
    ("synth-000134", "e8c7409437c63d6e"),
    ("synth-000135", "8c60363c68eaa43d"),
    ("synth-000136", "5d187de1e3b95881"),
    ("synth-000137", "92c5a172cf2c05eb"),
    ("synth-000138", "e05592c42de59d7e"),
    ("synth-000139", "ca30b3baa34c0af0"),
    ("synth-000140", "2be8eeb50381beca"),
    ("synth-000141", "48fb7869576442c7"),
    ("synth-000142", "38a71a51135aa072"),
    ("synth-000143", "f72996cf8f47e903"),
    ("synth-000144", "fe8ede3f08ea386c"),
    ("synth-000145", "1e8f650b904fc9d7"),
    ("synth-000146", "99768d0734f756a6"),
    ("synth-000147", "16941db6dbe12aa8"),
    ("synth-000148", "db6e29de79e0ca01"),
    ("synth-000149", "9d03337eec5e3065"),
];
const DELFT_SHA256: &str = "1d784d97b6b48b5ee3e3e4ffd8c5f9f51998cf5bd15efbf3dc68669e4244e63a";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "fc68f2649368ecf5"),
    ("503100000017303", "221542e14db01f38"),
    ("503100000022860", "5d40a81af210e3f5"),
    ("503100000028000", "7a877d4d240652c2"),
    ("503100000026158", "e4e9bf876e5234ec"),
    ("503100000026151", "ffebb050ba35ca26"),
    ("503100000022861", "7c990c4cf48c69c1"),
    ("503100000004645", "cb561dfe3cc614c5"),
    ("503100000017310", "e3a49fa8ce538df3"),
    ("503100000004637", "3dc4a4519f1c4941"),
    ("503100000026308", "d5c050ec9c5435fb"),
    ("503100000026230", "6a0877c62cc72c9b"),
    ("503100000026153", "14c885e15004ce44"),
    ("503100000004643", "baf3dbf02b475d5b"),
    ("503100000004636", "ccb79a7bcd0c3461"),
    ("503100000026237", "490cc5ee1e8a8dbf"),
    ("503100000026235", "bdf435e766d1f99c"),
    ("503100000026219", "559c671e7176a7cb"),
    ("503100000029881", "c11f9947da9c9b14"),
    ("503100000018519", "a1c296076db4a4ce"),
    ("503100000026302", "9bd87ac9874d292e"),
    ("503100000027996", "4e994535580b4b67"),
    ("503100000026299", "f8b4b144ceb2c166"),
    ("503100000018596", "7bba179286df71d0"),
    ("503100000026312", "220d39636fe05793"),
    ("503100000032235", "5848a8dc95e1be11"),
    ("503100000027889", "c6b2496956c4e0e5"),
    ("503100000017311", "013e8ba7d6609db9"),
    ("503100000027998", "65deea338dd2b827"),
    ("503100000018601", "99f3cfd9d04f511c"),
    ("503100000017409", "85a4867bb189ed79"),
    ("503100000017313", "bb6aa2f4fcb89f5c"),
    ("503100000029882", "7b51f1002d4f63da"),
    ("503100000017405", "ebf48d2350b7c995"),
    ("503100000027887", "be80b10025d1c447"),
    ("503100000017219", "dec59396063cbab8"),
    ("503100000017415", "2b616c3f3a5dca4e"),
    ("503100000032720", "b3a9470fd79e47cb"),
    ("503100000018593", "eab1672d6a7bc376"),
    ("503100000018591", "165d039d997bfaee"),
    ("503100000017414", "b3779470551845e0"),
    ("503100000026227", "1ce999f41d5c8631"),
    ("503100000027891", "6bd83d265014539c"),
    ("503100000032723", "1e13f2519bdf6f42"),
    ("503100000018588", "5787f576222aadb6"),
    ("503100000027890", "3fb2f9e641f6e910"),
    ("503100000017309", "715ff4dc6aad7530"),
    ("503100000026231", "b7025f9c227d5e6b"),
    ("503100000017420", "52e0bc2810bd458b"),
    ("503100000026313", "20afff56b96f085f"),
    ("503100000022862", "dc0fef004a78cf51"),
    ("503100000017215", "5c35664bb71ee50a"),
    ("503100000026218", "302c0894a3d88725"),
    ("503100000018606", "99a8c4d1d9908f52"),
    ("503100000026304", "9d2a2bd348250511"),
    ("503100000018594", "e666b5e233a9c46b"),
    ("503100000026306", "ed6380518ca60516"),
    ("503100000022859", "21186b8dc9b893fc"),
    ("503100000022786", "ad0b6f6d905947a3"),
    ("503100000022788", "7fee0d797eec77f3"),
    ("503100000029914", "7c558c79483e1f1b"),
    ("503100000004640", "4f0e751e0faca2e6"),
    ("503100000004048", "fb351e02b8246e6b"),
    ("503100000018598", "8c7c4977b15ea70b"),
    ("503100000018600", "2cb851ec6e09085d"),
    ("503100000017408", "445cf90a5d916cf7"),
    ("503100000018590", "f912099a37b84922"),
    ("503100000005344", "35e25d0a9ab66f3e"),
    ("503100000018610", "22a12efe5f43ab85"),
    ("503100000017220", "64f28aba75090e09"),
    ("503100000017412", "f95fc53f5c5f39fc"),
    ("503100000017315", "c0d082ba26d78729"),
    ("503100000032718", "70a50f30a2a30a88"),
    ("503100000004647", "78fb8b8e8c2cef9e"),
    ("503100000004642", "2cf5e27c3fc29184"),
    ("503100000026236", "98a8b810b476e9a3"),
    ("503100000026226", "5669489928de0665"),
    ("503100000026220", "09fd6865f2748369"),
    ("503100000026154", "286cd53a33dd95e2"),
    ("503100000026229", "145d9d1b9e74dc11"),
    ("503100000017410", "cbb37e4ca7355d14"),
    ("503100000017422", "3f0c8a73e7c6edcd"),
    ("503100000026233", "adea9351a2a0b1d3"),
    ("503100000017218", "c5834cb3a3015228"),
    ("503100000022858", "27ce5d07a20844ad"),
    ("503100000026300", "8096b96c74eb4d76"),
    ("503100000026232", "11d6d9df9aa83b7f"),
    ("503100000022857", "770132626ca1e2b3"),
    ("503100000017424", "4d77aa7434f63478"),
    ("503100000029913", "14b3eb6402f49c5a"),
    ("503100000004646", "45db0462604af370"),
    ("503100000018589", "98a3de7e2deb3012"),
    ("503100000027892", "23a40bfbd5adca9b"),
    ("503100000017418", "ac4b34280be9142f"),
    ("503100000000035", "7c45908003d2f341"),
    ("503100000017416", "271e2d7145873a07"),
    ("503100000026298", "7047c6929302f398"),
    ("503100000018599", "ae97b5528507e1ad"),
    ("503100000017502", "6bec77a26c3a07c5"),
    ("503100000018609", "b8b12bd12e0b204e"),
    ("503100000027999", "1334b0f56cf28464"),
    ("503100000018605", "5a18dfd6f141662d"),
    ("503100000004630", "c5e8895acbbab2bf"),
    ("503100000018611", "658820db53908c6a"),
    ("503100000026225", "12b757d379753216"),
    ("503100000018602", "72274296672326b2"),
    ("503100000022856", "8f74dafede0dd940"),
    ("503100000017308", "ad44fbfc9244d4a5"),
    ("503100000026307", "eae4469fb0a0ff19"),
    ("503100000017407", "407c8a33b16339d7"),
    ("503100000004571", "e8a28812a7af4865"),
    ("503100000018608", "0cb4f005af9dc294"),
    ("503100000018517", "ffbbc2673fbb6f54"),
    ("503100000026152", "6317ce218b794206"),
    ("503100000026305", "145f7f9aec5fb8b1"),
    ("503100000017403", "aabb2a2d690e23f4"),
    ("503100000018607", "7d0f384f55d0e091"),
    ("503100000027997", "6ea4b3f960cfeb86"),
    ("503100000026310", "792ef0126bef7406"),
    ("503100000026228", "1f75aacb1f1c28df"),
    ("503100000017045", "0f6905cf5e66594b"),
    ("503100000017304", "44707d344a70d726"),
    ("503100000032234", "e10ae0788e1f1613"),
    ("503100000026222", "88316bd2e7a5d14d"),
    ("503100000017318", "384d9ec46c4dd5f2"),
    ("503100000022863", "6c2eadaea8856e0a"),
    ("503100000026309", "8bab949deb1b026c"),
    ("503100000017317", "230f51ff7a13681b"),
    ("503100000032719", "4432412262b24f35"),
    ("503100000026315", "9313565d3f715a82"),
    ("503100000026234", "bb2197f2e2277a67"),
    ("503100000026157", "51cdcf839d6fc6d7"),
    ("503100000022784", "14fe4ce83a8e36e3"),
    ("503100000017417", "9c9119943d77cd28"),
    ("503100000017501", "2d972d0aafda1259"),
    ("503100000018604", "a261de9a4634d60e"),
    ("503100000025336", "e132fa9c0e0161cc"),
    ("503100000004644", "d38e6a06c975e529"),
    ("503100000026303", "d36771e67c3f7778"),
    ("503100000017316", "7c68ded6faddadd3"),
    ("503100000032721", "1cc95526e70cc2bf"),
    ("503100000018587", "dec7992137e6105b"),
    ("503100000018595", "e28335b65f393ef2"),
    ("503100000026224", "4a64b0e7be1c5344"),
    ("503100000017307", "a03964ad3769e1fa"),
    ("503100000026221", "ff08be955c8e0e5c"),
    ("503100000018597", "3397c563e9dd56f7"),
    ("503100000017221", "10fe77a34d3e6c8d"),
    ("503100000026156", "4433744e18f9eff1"),
    ("503100000032725", "b28be4e09f353bb8"),
    ("503100000022785", "84d5a25e13f6bdf2"),
    ("503100000017319", "4cd3fbd1b64624ac"),
    ("503100000026155", "b907b15ecc3b4e09"),
    ("503100000017320", "481f371cae2e95f4"),
    ("503100000033625", "2e7f5dda39ad6d3f"),
    ("503100000026301", "e42ca16a88465f60"),
    ("503100000026311", "9a31e8afa80365cd"),
    ("503100000022787", "fa811325580408c8"),
    ("503100000017314", "1968da77c840b2d0"),
    ("503100000028346", "ec136763c368563a"),
];
