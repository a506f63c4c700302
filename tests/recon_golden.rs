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
//! Delft building change).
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
const TOWN_SHA256: &str = "6c6813eddeaa35eee882c6fafdc81a561a27c5d0ffcc96ce67854f876c5450cb";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "243c96145aa81ca1"),
    ("synth-000001", "c6d1491729efe1a2"),
    ("synth-000002", "cc86bf2145173df3"),
    ("synth-000003", "83c0349550b34248"),
    ("synth-000004", "ee10fd656ec4ce43"),
    ("synth-000005", "3eec52c0a423b9c2"),
    ("synth-000006", "e021948acfe7332c"),
    ("synth-000007", "f2a99072b1428f04"),
    ("synth-000008", "76260ebea441ca77"),
    ("synth-000009", "fa3172149c80adba"),
    ("synth-000010", "f23454d2c4c8d8d1"),
    ("synth-000011", "b8aaf6cb6064594d"),
    ("synth-000012", "6607dd95e9fc00ab"),
    ("synth-000013", "40dbb730ff677bdd"),
    ("synth-000014", "ee82a40fc0153cd1"),
    ("synth-000015", "b34a46e940e0dd55"),
    ("synth-000016", "22dbf35521aa37b4"),
    ("synth-000017", "fb3c7615bda3c2be"),
    ("synth-000018", "91700bfb228e68b2"),
    ("synth-000019", "8120e9e42ef6b89b"),
    ("synth-000020", "0948cb71bfe7ff6d"),
    ("synth-000021", "17e3e2cd6d285df8"),
    ("synth-000022", "3cfa159796a0975f"),
    ("synth-000023", "a2469ed317c94c13"),
    ("synth-000024", "5a9f9d7d37bfe037"),
    ("synth-000025", "a93d3282b2be1b13"),
    ("synth-000026", "9d9f3c18371fd650"),
    ("synth-000027", "fe6426b893fa425a"),
    ("synth-000028", "df812eec6b7d0fc6"),
    ("synth-000029", "9f384d62c7fbaef5"),
    ("synth-000030", "de9edc85afb3f3ae"),
    ("synth-000031", "82fccb9bc94bdc8a"),
    ("synth-000032", "ace5ee5d51d3bc10"),
    ("synth-000033", "92357ce33bdb0212"),
    ("synth-000034", "b66ddb7ef4eb022d"),
    ("synth-000035", "365d8b9222a9ea14"),
    ("synth-000036", "2fb65972f016d863"),
    ("synth-000037", "9530f081445145fc"),
    ("synth-000038", "88e0a4f813999177"),
    ("synth-000039", "3feb19a56fbd9c56"),
    ("synth-000040", "338675936f7e071b"),
    ("synth-000041", "fe22e26060d17c6f"),
    ("synth-000042", "df4250d185bb716d"),
    ("synth-000043", "10611c335e101c92"),
    ("synth-000044", "20710446689e48bc"),
    ("synth-000045", "50dfd25be2d3ea4e"),
    ("synth-000046", "05a0197fe8304147"),
    ("synth-000047", "782f188c7dd0f267"),
    ("synth-000048", "f2c4e3d3ef1ba02c"),
    ("synth-000049", "2eae745b0d659274"),
    ("synth-000050", "9f326eec51111e15"),
    ("synth-000051", "eec4153852f64d21"),
    ("synth-000052", "f633f32c7b367a96"),
    ("synth-000053", "6c560fe95f1ad573"),
    ("synth-000054", "b0b1b07c04f19394"),
    ("synth-000055", "b157a719122a820f"),
    ("synth-000056", "5b00d5feeb311efe"),
    ("synth-000057", "a691bf954b0cd859"),
    ("synth-000058", "6ff836546e4b380d"),
    ("synth-000059", "7bd50cf07dcc1e5e"),
    ("synth-000060", "1130cc49be8f2403"),
    ("synth-000061", "1810293ed7b607d7"),
    ("synth-000062", "9b3021a058d2d02d"),
    ("synth-000063", "bb52a27263e8d564"),
    ("synth-000064", "4f5db8e273b97292"),
    ("synth-000065", "49e1e5002ea97f35"),
    ("synth-000066", "63aef1e9bd3114f7"),
    ("synth-000067", "033057828026cb9a"),
    ("synth-000068", "a8c7810d29c948bf"),
    ("synth-000069", "8939cdd84e396ff9"),
    ("synth-000070", "34de48ce52957163"),
    ("synth-000071", "1f8c91c808fdac7b"),
    ("synth-000072", "5d27470702099c30"),
    ("synth-000073", "5ac7c16088c9490e"),
    ("synth-000074", "52e3acb916016fd1"),
    ("synth-000075", "cb6f20591d6bd3a5"),
    ("synth-000076", "832a26be2b9e9631"),
    ("synth-000077", "f0354c5e4edfcc36"),
    ("synth-000078", "f7a6271b4df20587"),
    ("synth-000079", "c9517e430f786024"),
    ("synth-000080", "46b1533429ffbc29"),
    ("synth-000081", "75547537ca3bf43e"),
    ("synth-000082", "b18711db4f16cc1c"),
    ("synth-000083", "a81426ea554a0e97"),
    ("synth-000084", "8d0be750eaa0ed05"),
    ("synth-000085", "b2583464a3dfb74d"),
    ("synth-000086", "e358f69e732ac6c6"),
    ("synth-000087", "638e356fa87e1bfd"),
    ("synth-000088", "8d48a74c93197e77"),
    ("synth-000089", "948df0ac706c15b9"),
    ("synth-000090", "8a68a4473dc5df83"),
    ("synth-000091", "4d5cbe2a91c619fc"),
    ("synth-000092", "89c78d50724a8e34"),
    ("synth-000093", "1d441a8c216f7eb8"),
    ("synth-000094", "ac879bfc34bad968"),
    ("synth-000095", "c56fb8fb29ae5737"),
    ("synth-000096", "75a0e29246939ab2"),
    ("synth-000097", "c2b31ca47bd3bfe9"),
    ("synth-000098", "301b70905078e7e1"),
    ("synth-000099", "321468db8a1c6312"),
    ("synth-000100", "087b5d06dfe62378"),
    ("synth-000101", "68820d6268ad500a"),
    ("synth-000102", "b9a3b1d459ebc795"),
    ("synth-000103", "c796ab67e0118243"),
    ("synth-000104", "91470d943b939fa5"),
    ("synth-000105", "7c961bdc804194aa"),
    ("synth-000106", "7ec342b4ff40c46a"),
    ("synth-000107", "93ad75114bfcd406"),
    ("synth-000108", "ac1cb1075908d1af"),
    ("synth-000109", "a62ca576ba2c35bc"),
    ("synth-000110", "1de1ed10074e0ee8"),
    ("synth-000111", "0afa5b526b4013ce"),
    ("synth-000112", "4628038daafea18e"),
    ("synth-000113", "5373970f234640b8"),
    ("synth-000114", "6446281436cc447e"),
    ("synth-000115", "59e20c08f4f03d09"),
    ("synth-000116", "0fe24141dd9640b6"),
    ("synth-000117", "433181c38e2b7537"),
    ("synth-000118", "43fe700bae283640"),
    ("synth-000119", "93d6fc35565cc5db"),
    ("synth-000120", "ed072c7c8f8c4f6b"),
    ("synth-000121", "51559571cd9a1d12"),
    ("synth-000122", "86f93e07d7feadce"),
    ("synth-000123", "fd675c16d419df73"),
    ("synth-000124", "ea6fb12d69e912b9"),
    ("synth-000125", "2884e9ee0098339e"),
    ("synth-000126", "70ebc4358139497c"),
    ("synth-000127", "5b024d1820c8d625"),
    ("synth-000128", "35c50ee36d332956"),
    ("synth-000129", "fb0ddeab743c55e9"),
    ("synth-000130", "e8048c241a7f8421"),
    ("synth-000131", "6b14c4cac0f31b92"),
    ("synth-000132", "34b536e0ebdf5e65"),
    ("synth-000133", "2c8465f6ad305fc5"),
    ("synth-000134", "e8c7409437c63d6e"),
    ("synth-000135", "8c60363c68eaa43d"),
    ("synth-000136", "5d187de1e3b95881"),
    ("synth-000137", "e2b436c1641f30ab"),
    ("synth-000138", "049b611c30e5adfa"),
    ("synth-000139", "82f66192a079b99a"),
    ("synth-000140", "2be8eeb50381beca"),
    ("synth-000141", "48fb7869576442c7"),
    ("synth-000142", "76ff2fcdaea1d87d"),
    ("synth-000143", "f72996cf8f47e903"),
    ("synth-000144", "fe8ede3f08ea386c"),
    ("synth-000145", "1e8f650b904fc9d7"),
    ("synth-000146", "99768d0734f756a6"),
    ("synth-000147", "16941db6dbe12aa8"),
    ("synth-000148", "db6e29de79e0ca01"),
    ("synth-000149", "9d03337eec5e3065"),
];
const DELFT_SHA256: &str = "fb68a7478c3bee040d9ef7c77f125b8b03c87a2a9606a7f37d2d4a80f29b5079";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "fc68f2649368ecf5"),
    ("503100000017303", "97897c191c42c2ad"),
    ("503100000022860", "a73b8929f5facf5b"),
    ("503100000028000", "c9933d7465c3f572"),
    ("503100000026158", "8ea5580bc503bf8a"),
    ("503100000026151", "abe95e01287cd22b"),
    ("503100000022861", "7c990c4cf48c69c1"),
    ("503100000004645", "3fd73cec1d94c35b"),
    ("503100000017310", "e117e9c216ef46a2"),
    ("503100000004637", "f75b075c5bc87bf5"),
    ("503100000026308", "7e51f6699cc425cf"),
    ("503100000026230", "504e8228c797d92f"),
    ("503100000026153", "b72727e52b920397"),
    ("503100000004643", "9785224cd0642d47"),
    ("503100000004636", "4a7f28cdb9c6c738"),
    ("503100000026237", "16568d344fa7f707"),
    ("503100000026235", "3afc6fabb5434610"),
    ("503100000026219", "294481b373a6ba34"),
    ("503100000029881", "bc1b38653201d423"),
    ("503100000018519", "81c6b9e35c63d577"),
    ("503100000026302", "ff450b42da9ff630"),
    ("503100000027996", "1e857f2d277fdafb"),
    ("503100000026299", "a7a5948a090f22b4"),
    ("503100000018596", "9019ea26694b4674"),
    ("503100000026312", "e10bf7ef17676b0d"),
    ("503100000032235", "acd19b5bc4b156ea"),
    ("503100000027889", "722768a8ad50f619"),
    ("503100000017311", "3a94bb9792c0614c"),
    ("503100000027998", "e5bf910fa4b10c16"),
    ("503100000018601", "f8632b5860cef337"),
    ("503100000017409", "8a5033336f3861ff"),
    ("503100000017313", "2a9df6a16ea17d80"),
    ("503100000029882", "5c23d10a2446e79e"),
    ("503100000017405", "ebf48d2350b7c995"),
    ("503100000027887", "256523a80c464bf4"),
    ("503100000017219", "37fbaaaf1f6942b6"),
    ("503100000017415", "896d18fbc7dd33fc"),
    ("503100000032720", "436cd78855b2c7a5"),
    ("503100000018593", "d34ab4a1c49ac206"),
    ("503100000018591", "b2996ddbd572041d"),
    ("503100000017414", "7b88fc86851af958"),
    ("503100000026227", "1a28986c2046e7c9"),
    ("503100000027891", "6bd83d265014539c"),
    ("503100000032723", "176f666d8327960f"),
    ("503100000018588", "6a02d82232656fce"),
    ("503100000027890", "25b0ea20e68df2ea"),
    ("503100000017309", "ac805da3524641db"),
    ("503100000026231", "ce34ed5999d61959"),
    ("503100000017420", "9596e1d235da5f17"),
    ("503100000026313", "04f908716f5e3c0c"),
    ("503100000022862", "c346237bcf94faee"),
    ("503100000017215", "7775a9ab784db86b"),
    ("503100000026218", "1cec63b3a1eef3d1"),
    ("503100000018606", "b4893740d6329f6b"),
    ("503100000026304", "c0a762fb3cb98213"),
    ("503100000018594", "512d10af73b1f95a"),
    ("503100000026306", "5b4eb7e1632b98fd"),
    ("503100000022859", "ac814f8af7914441"),
    ("503100000022786", "c8636cf8b5abef65"),
    ("503100000022788", "f6f21f8a78ac068e"),
    ("503100000029914", "ca99d7b6958741bb"),
    ("503100000004640", "737d20db9748473a"),
    ("503100000004048", "8f9f82de1e904873"),
    ("503100000018598", "4ec7d79a6bee20db"),
    ("503100000018600", "2cb851ec6e09085d"),
    ("503100000017408", "6e5f53b0c88724ae"),
    ("503100000018590", "265e8da8cf5b0e64"),
    ("503100000005344", "d5583dbf8e498cb4"),
    ("503100000018610", "22a12efe5f43ab85"),
    ("503100000017220", "64f28aba75090e09"),
    ("503100000017412", "5c9d368fdf3e524c"),
    ("503100000017315", "3ada6c20625493bb"),
    ("503100000032718", "2844282e0fd99b63"),
    ("503100000004647", "f11ce8d57711db5a"),
    ("503100000004642", "2cf5e27c3fc29184"),
    ("503100000026236", "2d5c68345ee0d1bc"),
    ("503100000026226", "5669489928de0665"),
    ("503100000026220", "465bfb2c581e1761"),
    ("503100000026154", "902697ff0f8a0109"),
    ("503100000026229", "2b8866c665cbf96a"),
    ("503100000017410", "930af41ae350aa6b"),
    ("503100000017422", "42c4e131622c8517"),
    ("503100000026233", "a9b273d6f2cb74fa"),
    ("503100000017218", "59ae9e046c267986"),
    ("503100000022858", "bd8af79d46cd5b4a"),
    ("503100000026300", "49eff0566124e053"),
    ("503100000026232", "4aa13b0b6d334376"),
    ("503100000022857", "dfc95bed9d999695"),
    ("503100000017424", "567bbc945eba74c1"),
    ("503100000029913", "f90fce9714f7e883"),
    ("503100000004646", "87f504fa7fb2ca85"),
    ("503100000018589", "98a3de7e2deb3012"),
    ("503100000027892", "a294635a584e0d95"),
    ("503100000017418", "ac4b34280be9142f"),
    ("503100000000035", "de4d7ff9c6152df1"),
    ("503100000017416", "ccad4ebbeb55923e"),
    ("503100000026298", "4ccfdbac5b21f577"),
    ("503100000018599", "ae97b5528507e1ad"),
    ("503100000017502", "6bec77a26c3a07c5"),
    ("503100000018609", "b8b12bd12e0b204e"),
    ("503100000027999", "27d00be9c2d221c9"),
    ("503100000018605", "28315b472ac2945e"),
    ("503100000004630", "b86515dc6b135259"),
    ("503100000018611", "5d4a39b437badff9"),
    ("503100000026225", "f90f0e9fe18aa67d"),
    ("503100000018602", "5548e41945f19fda"),
    ("503100000022856", "6dc0cbcaabbe531e"),
    ("503100000017308", "f389aa500443301e"),
    ("503100000026307", "0ec484cfb68f11e1"),
    ("503100000017407", "d1e63c3f74ceed00"),
    ("503100000004571", "d2e2851407f85d79"),
    ("503100000018608", "7583035826f43c0c"),
    ("503100000018517", "ffbbc2673fbb6f54"),
    ("503100000026152", "2000a6f40e9ebccd"),
    ("503100000026305", "0b2b81ac993e1f94"),
    ("503100000017403", "dee642e12bc1da57"),
    ("503100000018607", "7d0f384f55d0e091"),
    ("503100000027997", "f3dff688addf3994"),
    ("503100000026310", "5434efa2b05a8251"),
    ("503100000026228", "d0adeb686adda0e6"),
    ("503100000017045", "9936e44d414b8c59"),
    ("503100000017304", "526679ccad1e4c65"),
    ("503100000032234", "20503fd9dc6b03c8"),
    ("503100000026222", "91b2c94c4e370aa0"),
    ("503100000017318", "e551bca78be07fab"),
    ("503100000022863", "40ce954d9cd5d359"),
    ("503100000026309", "9e6f7025eb11f7ee"),
    ("503100000017317", "2a960944ec3b17aa"),
    ("503100000032719", "9813f9fc7d4b9bba"),
    ("503100000026315", "9313565d3f715a82"),
    ("503100000026234", "2e5f84b9111e0492"),
    ("503100000026157", "4ce7b6d4885c2bd4"),
    ("503100000022784", "671af9f9521def3a"),
    ("503100000017417", "9c9119943d77cd28"),
    ("503100000017501", "2d972d0aafda1259"),
    ("503100000018604", "a261de9a4634d60e"),
    ("503100000025336", "58b5fa8003d981ad"),
    ("503100000004644", "d2dddd8c10d99c60"),
    ("503100000026303", "d36771e67c3f7778"),
    ("503100000017316", "7c68ded6faddadd3"),
    ("503100000032721", "4e2e8f1ad9691bf2"),
    ("503100000018587", "dec7992137e6105b"),
    ("503100000018595", "7d8597e5ed425df1"),
    ("503100000026224", "996002befc4d6ff1"),
    ("503100000017307", "5ce4179333158df3"),
    ("503100000026221", "ff08be955c8e0e5c"),
    ("503100000018597", "3397c563e9dd56f7"),
    ("503100000017221", "b42ed408013f1dec"),
    ("503100000026156", "9b46a739a9fd0fdd"),
    ("503100000032725", "2ec58ccdb7c78474"),
    ("503100000022785", "84d5a25e13f6bdf2"),
    ("503100000017319", "f47c0eec8ddaa8de"),
    ("503100000026155", "4bd9f6194e180c73"),
    ("503100000017320", "481f371cae2e95f4"),
    ("503100000033625", "c003556249d3396a"),
    ("503100000026301", "31c69f907f03c28c"),
    ("503100000026311", "e7655c59b62997b1"),
    ("503100000022787", "b14249664c5c0be4"),
    ("503100000017314", "4f3f749d94877d1c"),
    ("503100000028346", "5971f0ae143b05cf"),
];
