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
const TOWN_SHA256: &str = "d3d146b16590a88df68f075b6cbe9e5e471b023c723a76391ba1b79d92e71f75";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "acbb0c9688e00221"),
    ("synth-000001", "b3e54645dee68c56"),
    ("synth-000002", "d61dc330c7313230"),
    ("synth-000003", "c4f39a328a36af69"),
    ("synth-000004", "5a60a17c13b9026c"),
    ("synth-000005", "830a60df213a0d0f"),
    ("synth-000006", "9fb38fd7a234f2f1"),
    ("synth-000007", "9b45992925443093"),
    ("synth-000008", "147f1b5331f014e1"),
    ("synth-000009", "9318558831d2f38b"),
    ("synth-000010", "8ac61433c4673bd5"),
    ("synth-000011", "dcd3d1e8e354d1a7"),
    ("synth-000012", "46756c296645cce2"),
    ("synth-000013", "8ad1d7367534c45e"),
    ("synth-000014", "269b802b1ea8ff04"),
    ("synth-000015", "ad98a46dbaaeab6b"),
    ("synth-000016", "69fb228854cd6d3c"),
    ("synth-000017", "a95621fa392bb869"),
    ("synth-000018", "94836beb8657e509"),
    ("synth-000019", "67899e4133ebab42"),
    ("synth-000020", "55047a2cd7f02ffc"),
    ("synth-000021", "2ce13a90df933e44"),
    ("synth-000022", "47931693b28a1aff"),
    ("synth-000023", "1910df38743b0b80"),
    ("synth-000024", "1e3e554964255746"),
    ("synth-000025", "ac83448897981500"),
    ("synth-000026", "8bd0506cbd6b9ed4"),
    ("synth-000027", "78942e5f65b78329"),
    ("synth-000028", "4b5dc50ac5537f78"),
    ("synth-000029", "b524913895dff77a"),
    ("synth-000030", "a03b31f6db49d802"),
    ("synth-000031", "cf9f795da70b04b4"),
    ("synth-000032", "ecc24c68e72afc9c"),
    ("synth-000033", "4a0e9f8b2d0e64d8"),
    ("synth-000034", "a44650fed9f8c601"),
    ("synth-000035", "74719401df83ea61"),
    ("synth-000036", "71dafa0afafb2e36"),
    ("synth-000037", "6d96b4dd41432ab7"),
    ("synth-000038", "d4f009ee69807443"),
    ("synth-000039", "ed5e9bc562eef706"),
    ("synth-000040", "c59fbeb42625a67a"),
    ("synth-000041", "b5276c3b1b4d67eb"),
    ("synth-000042", "971a5c4caf6c1c07"),
    ("synth-000043", "e804ad924ba1d6ff"),
    ("synth-000044", "cc19d5ecec6f730a"),
    ("synth-000045", "bed3ae9fa1cd9270"),
    ("synth-000046", "fb0b5a904d604339"),
    ("synth-000047", "162e519ecb02cfe9"),
    ("synth-000048", "602ac292bf17285d"),
    ("synth-000049", "27480d3e49cb105f"),
    ("synth-000050", "3127b2ac6b60e357"),
    ("synth-000051", "a9335fd8ac9bf218"),
    ("synth-000052", "587ab796290e5978"),
    ("synth-000053", "ec477d2894c66f3f"),
    ("synth-000054", "c06474594a595a86"),
    ("synth-000055", "f7f3193c497b4f9a"),
    ("synth-000056", "35cfb5dac6034cc2"),
    ("synth-000057", "ecb5f4b784e6869b"),
    ("synth-000058", "72f686ae5669da0f"),
    ("synth-000059", "98a585d60721854e"),
    ("synth-000060", "db3953b4eaca04bc"),
    ("synth-000061", "7d2d78356327cc01"),
    ("synth-000062", "1e5f57536c3d61cd"),
    ("synth-000063", "533558781e9e9c1d"),
    ("synth-000064", "bbad81a7909856f0"),
    ("synth-000065", "b4e882539b8aff3d"),
    ("synth-000066", "d06326239651647c"),
    ("synth-000067", "083ca54db7410a8c"),
    ("synth-000068", "3907804218f469bc"),
    ("synth-000069", "35a7e72e44059fa3"),
    ("synth-000070", "308d5baf8c1b1413"),
    ("synth-000071", "c269fae063fe51ad"),
    ("synth-000072", "656f778582d4d351"),
    ("synth-000073", "7fc627f9998b4cda"),
    ("synth-000074", "88ea872acd2fbd66"),
    ("synth-000075", "a88298b6b118ad7c"),
    ("synth-000076", "1434e65cfc99550d"),
    ("synth-000077", "9904c75ec4b251f4"),
    ("synth-000078", "7b383c1cb415b40d"),
    ("synth-000079", "5e51fde8e0b4d4ae"),
    ("synth-000080", "0dda915669e6b333"),
    ("synth-000081", "3aec5ac5e157d780"),
    ("synth-000082", "bb2e398f59d346b8"),
    ("synth-000083", "1d060eaa81a2d505"),
    ("synth-000084", "e02e9c35cef6f9c9"),
    ("synth-000085", "7186eb44cf6e0a92"),
    ("synth-000086", "3a0e05e45a083606"),
    ("synth-000087", "fec85fa959d18d50"),
    ("synth-000088", "1049ec9bae583c6b"),
    ("synth-000089", "4c82cdae47a0e50f"),
    ("synth-000090", "0d74248e989b9a5e"),
    ("synth-000091", "874cf4baf50e36c0"),
    ("synth-000092", "4a3966d590ea4195"),
    ("synth-000093", "3b60509f5478d570"),
    ("synth-000094", "3e3964568920da0a"),
    ("synth-000095", "b434efdcf8f47764"),
    ("synth-000096", "13aa1f7c434a55e3"),
    ("synth-000097", "21195811d427ed43"),
    ("synth-000098", "af7306da7743d741"),
    ("synth-000099", "107cc60bb0b1f0f2"),
    ("synth-000100", "7735608c7454e2d8"),
    ("synth-000101", "e110ee7829c78e12"),
    ("synth-000102", "a8f635b172030fc3"),
    ("synth-000103", "4088df1dd1951740"),
    ("synth-000104", "6a48dd15a91938b4"),
    ("synth-000105", "ec27d57355209436"),
    ("synth-000106", "c6b613707cf1fb45"),
    ("synth-000107", "a5b57888519436f1"),
    ("synth-000108", "45db42ce1c579b11"),
    ("synth-000109", "2fe8d5e0964a7e8a"),
    ("synth-000110", "512e41d4e5ea36f0"),
    ("synth-000111", "8ec4e793225fb43a"),
    ("synth-000112", "0543e9ebe2bde6bd"),
    ("synth-000113", "30fe4cc5be20e00a"),
    ("synth-000114", "099c7ade88b6815c"),
    ("synth-000115", "c0ff24b9c897eebf"),
    ("synth-000116", "6d20070de2593950"),
    ("synth-000117", "91b441c03c31b73e"),
    ("synth-000118", "939bbe588c42a37e"),
    ("synth-000119", "41367ae081f3a06f"),
    ("synth-000120", "08ef19cc7364f244"),
    ("synth-000121", "85d81aa18b92ae1c"),
    ("synth-000122", "c3e2991bc6de4036"),
    ("synth-000123", "c74d8d883a422d44"),
    ("synth-000124", "1f90e34503a9b26c"),
    ("synth-000125", "460e834b762a8638"),
    ("synth-000126", "36934e3287ee9e8c"),
    ("synth-000127", "93cf6a080ca30edc"),
    ("synth-000128", "e316ad6927885467"),
    ("synth-000129", "e7192e7d7909d673"),
    ("synth-000130", "ffc4eaebbcf342bf"),
    ("synth-000131", "f7b8a04ff56315b9"),
    ("synth-000132", "b35c1fb90751edc1"),
    ("synth-000133", "8700fb5f801acf2e"),
    ("synth-000134", "981354d93955a783"),
    ("synth-000135", "9f5d0e35b62d91b8"),
    ("synth-000136", "7e0267ae8216bddc"),
    ("synth-000137", "00ca4858b9a57dc2"),
    ("synth-000138", "2587f00271fc28ad"),
    ("synth-000139", "cb8b0033141175be"),
    ("synth-000140", "bff59d345e828668"),
    ("synth-000141", "bf5c9b42f2e62898"),
    ("synth-000142", "d60c2a4f0f2ad9ac"),
    ("synth-000143", "1b99a0bc295c0c79"),
    ("synth-000144", "80eb7a6bfd014dd4"),
    ("synth-000145", "b1cfb2be84d7208c"),
    ("synth-000146", "11ba7bc994e1c7f9"),
    ("synth-000147", "527e5e442cc80922"),
    ("synth-000148", "5ba05c46969fa2aa"),
    ("synth-000149", "5321514d9c6d6602"),
];
const DELFT_SHA256: &str = "7f2e0fffcb675d363ab77ea670088ccd6a0e649f19507a788619dc3c95e16471";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "af5306064c290b25"),
    ("503100000017303", "9f4bead3e6b4374b"),
    ("503100000022860", "9714c9fc0626e890"),
    ("503100000028000", "555ff33ad7ff85a9"),
    ("503100000026158", "68c655182320b5bd"),
    ("503100000026151", "80150026b3fd7644"),
    ("503100000022861", "b9ba20120f29d7a9"),
    ("503100000004645", "b9c7014ac5385381"),
    ("503100000017310", "266c8a486090cf51"),
    ("503100000004637", "fa716bf6ceb7076e"),
    ("503100000026308", "37aa7aa03070eb64"),
    ("503100000026230", "5c5c0b5eb3617676"),
    ("503100000026153", "e77000de9017f63b"),
    ("503100000004643", "f93c2970e68c00cf"),
    ("503100000004636", "20eca1f762090044"),
    ("503100000026237", "3126bff01f0681e9"),
    ("503100000026235", "ece52e4674af6dc5"),
    ("503100000026219", "6b0bd3f7d6cbedf8"),
    ("503100000029881", "c12f5aa55b26c53b"),
    ("503100000018519", "5214c0c931415390"),
    ("503100000026302", "6dac933a5b005e46"),
    ("503100000027996", "825cc99eba9c27d8"),
    ("503100000026299", "a6f66794282a718e"),
    ("503100000018596", "d6ec5c473d24d13c"),
    ("503100000026312", "9abad7e7ced4ca02"),
    ("503100000032235", "ac11711c78bd2683"),
    ("503100000027889", "32278bb0eae8a9cc"),
    ("503100000017311", "25cf5067a4a66987"),
    ("503100000027998", "2729ecd8db14ba76"),
    ("503100000018601", "145ebe4df9e65269"),
    ("503100000017409", "07d995257d0a83ff"),
    ("503100000017313", "5803335801a0f4f7"),
    ("503100000029882", "a6cc2f6b9d9d6798"),
    ("503100000017405", "9189ecf167c4d475"),
    ("503100000027887", "b4b2a40d99b5f2c3"),
    ("503100000017219", "c450b37c858370ad"),
    ("503100000017415", "555a92f3cfaba8c7"),
    ("503100000032720", "47737def89059ba9"),
    ("503100000018593", "19986d21348fa18a"),
    ("503100000018591", "fd07ad6d24af1108"),
    ("503100000017414", "9552fc77d93467fc"),
    ("503100000026227", "600a1a952ac58e83"),
    ("503100000027891", "6efecc38efb31ba6"),
    ("503100000032723", "93931f9a58701d76"),
    ("503100000018588", "397f3734a0081eea"),
    ("503100000027890", "9e76722ecf3d136a"),
    ("503100000017309", "1731072dfb160c02"),
    ("503100000026231", "e18ddb8d70e45925"),
    ("503100000017420", "65e65db1e0ad49c6"),
    ("503100000026313", "bbdcd2955c13d599"),
    ("503100000022862", "b79a47ecbf871de6"),
    ("503100000017215", "5f3bb3d015feea82"),
    ("503100000026218", "aa19e993f89494af"),
    ("503100000018606", "3f63b9de6d32f8c5"),
    ("503100000026304", "7d35f391e354f586"),
    ("503100000018594", "4f2c0da56e964d4b"),
    ("503100000026306", "f9ce0009609bedc1"),
    ("503100000022859", "a4850a0cd2d76cae"),
    ("503100000022786", "6ef5f89b7f7f4038"),
    ("503100000022788", "c482f2c67185217f"),
    ("503100000029914", "b63e712a654b6d43"),
    ("503100000004640", "796d4bcdc50cbbf8"),
    ("503100000004048", "1383a79797c23fce"),
    ("503100000018598", "e85aad62e57719da"),
    ("503100000018600", "511202c2d11aa068"),
    ("503100000017408", "434de05c7169105e"),
    ("503100000018590", "48246bb779996973"),
    ("503100000005344", "e1d9cc1b62170c85"),
    ("503100000018610", "ae03c23294fac82d"),
    ("503100000017220", "c4f9521de7406198"),
    ("503100000017412", "585ba10b3971e1da"),
    ("503100000017315", "4f80523b19336c94"),
    ("503100000032718", "de11057c03136ff0"),
    ("503100000004647", "fe90d3db14f1d5cf"),
    ("503100000004642", "8f2b29be2978d443"),
    ("503100000026236", "c1142930ce225725"),
    ("503100000026226", "2d97d7be169a03f5"),
    ("503100000026220", "4b976493a1cd5e0d"),
    ("503100000026154", "b9ce21fb10b670a5"),
    ("503100000026229", "b51145c00c216f29"),
    ("503100000017410", "1ff2ee035504e3bb"),
    ("503100000017422", "2618964fca3547cb"),
    ("503100000026233", "9a6f0ef53329affb"),
    ("503100000017218", "44320e1d96fd87fe"),
    ("503100000022858", "cb019aacb8d11a4d"),
    ("503100000026300", "d6ea16f3041c1e8d"),
    ("503100000026232", "19ba1c417e197bdd"),
    ("503100000022857", "338edc5f104ce4e0"),
    ("503100000017424", "8c96a2b464295135"),
    ("503100000029913", "68d86c954f8a0e80"),
    ("503100000004646", "123ad23633d2aa1e"),
    ("503100000018589", "8611968b7e8ea156"),
    ("503100000027892", "007bf60af47eaed6"),
    ("503100000017418", "cc4537c9b3be1574"),
    ("503100000000035", "2bfd72cc1294432c"),
    ("503100000017416", "f9b1a723ea59d2f7"),
    ("503100000026298", "ad8ed74f61ab5c66"),
    ("503100000018599", "0d816b5879fd38c7"),
    ("503100000017502", "dada404f26f1be10"),
    ("503100000018609", "09812617fcfa312f"),
    ("503100000027999", "ad86de26d5b1ee4d"),
    ("503100000018605", "6ff4a0fbf704ceb1"),
    ("503100000004630", "8a54ecef47fe7a04"),
    ("503100000018611", "a19d50454d5da653"),
    ("503100000026225", "8e6fe593b43fbe55"),
    ("503100000018602", "7de7673624249afe"),
    ("503100000022856", "31fc72475f5c854b"),
    ("503100000017308", "a6667d32ab4f05d4"),
    ("503100000026307", "a41282b73322a999"),
    ("503100000017407", "6f4d8af212a82fc4"),
    ("503100000004571", "df53c93e87437a2b"),
    ("503100000018608", "3c74a2657cf26656"),
    ("503100000018517", "a9959d9543d6ab27"),
    ("503100000026152", "206e2c4adc4f0ce8"),
    ("503100000026305", "f753d328f5019997"),
    ("503100000017403", "a16004f0f625467c"),
    ("503100000018607", "a8d267d93b78bfe0"),
    ("503100000027997", "4958e8de84ac8120"),
    ("503100000026310", "eb005554c03f5f71"),
    ("503100000026228", "fc4d188720c54e90"),
    ("503100000017045", "86cc0213001c617a"),
    ("503100000017304", "025fede364380e8a"),
    ("503100000032234", "b6189db231c0ac4e"),
    ("503100000026222", "58bee61a132123cc"),
    ("503100000017318", "d3624f02e931d721"),
    ("503100000022863", "55379bd0c5e5a560"),
    ("503100000026309", "f8782dab18ae353a"),
    ("503100000017317", "eae5d270fa462731"),
    ("503100000032719", "d28627de67ee9a4e"),
    ("503100000026315", "052cd80eb4bbbcaa"),
    ("503100000026234", "9a5617462389d1f2"),
    ("503100000026157", "5e1981aa1e821e45"),
    ("503100000022784", "5ae884d34d4d180c"),
    ("503100000017417", "1f6164a7e379428d"),
    ("503100000017501", "6d4e837ebfd0c03b"),
    ("503100000018604", "5548b8499fc16898"),
    ("503100000025336", "d27f1b1510249513"),
    ("503100000004644", "188e7f0aa60b58cf"),
    ("503100000026303", "62177cc5976ef8f7"),
    ("503100000017316", "49047c28ac3b94dd"),
    ("503100000032721", "2087bef0ad1fa3b1"),
    ("503100000018587", "eeee0c72282c55e2"),
    ("503100000018595", "b0d914f4b576ade1"),
    ("503100000026224", "f2d3183901e22e8f"),
    ("503100000017307", "b6a86137316c3fcc"),
    ("503100000026221", "ea8c1289d8b0157a"),
    ("503100000018597", "6d341f5d6447d215"),
    ("503100000017221", "d729dc61436c0cdb"),
    ("503100000026156", "1bdf23a13d43bdb5"),
    ("503100000032725", "babe15b8ed7531e0"),
    ("503100000022785", "1e34aff93f71809f"),
    ("503100000017319", "799d9beb22fa7980"),
    ("503100000026155", "3fb34c8e4215b913"),
    ("503100000017320", "06eb3ee5b4178ae9"),
    ("503100000033625", "143888cf9825d55f"),
    ("503100000026301", "9e7ddd10cc852f6f"),
    ("503100000026311", "d644059dabbca029"),
    ("503100000022787", "5fb3d3fca5e2ce2b"),
    ("503100000017314", "b48243e817a38faf"),
    ("503100000028346", "198e8f29699777fb"),
];
