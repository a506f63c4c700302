//! Reconstruction output is pinned: the same inputs give the recorded bytes (no
//! database). The stage refactoring of issue 13 kept the bytes recorded before it; they
//! were re-recorded once after, for the meant changes that followed (val3dity's
//! straight-vertex cleaning, the face attributes of `geom::model`, issue 20's
//! mixed-wing stages).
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
const TOWN_SHA256: &str = "654796a6cc82a30f328335c7a624a682a523c932b6aff25df3fa786a3c46ac65";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "092699c79abeddf9"),
    ("synth-000001", "92c2689e04612a20"),
    ("synth-000002", "d05a3d969ce04b69"),
    ("synth-000003", "033d67193e2a432e"),
    ("synth-000004", "5fe8a1e1a21083ca"),
    ("synth-000005", "07e865486b8a3e9b"),
    ("synth-000006", "acaf665b82c98940"),
    ("synth-000007", "7162ff4edf202604"),
    ("synth-000008", "d2db44d2bb353c69"),
    ("synth-000009", "039f51c76cc6b6ec"),
    ("synth-000010", "24dd24c3d2305167"),
    ("synth-000011", "34a08b9892c2cdf5"),
    ("synth-000012", "bfca0a00e73ceb41"),
    ("synth-000013", "484de52ce318fedd"),
    ("synth-000014", "1e2265c2cc5ea5ec"),
    ("synth-000015", "8de7dcacdab0cd81"),
    ("synth-000016", "737495c87353de35"),
    ("synth-000017", "f5de9811ce3ed275"),
    ("synth-000018", "fb5e856cbd09a755"),
    ("synth-000019", "cd07572e7c9c2e21"),
    ("synth-000020", "b631bb72c982fc06"),
    ("synth-000021", "7d1d20eafd408289"),
    ("synth-000022", "98417191045e9900"),
    ("synth-000023", "fcf8455174f2151b"),
    ("synth-000024", "c507a8817e505c49"),
    ("synth-000025", "43dd30e26312dd59"),
    ("synth-000026", "ca659d358e60e815"),
    ("synth-000027", "636c3a7ed1215a7d"),
    ("synth-000028", "8005b961116ad143"),
    ("synth-000029", "f0be519a9c240e9d"),
    ("synth-000030", "95caf3cfb2fac551"),
    ("synth-000031", "6628f725d21c4fdc"),
    ("synth-000032", "586669f15410de3e"),
    ("synth-000033", "962dc0483dd1b96f"),
    ("synth-000034", "3eead9512f0aee2e"),
    ("synth-000035", "9dc33dd54b155d6d"),
    ("synth-000036", "f4235e4e59ad2821"),
    ("synth-000037", "8e5ed147c52e5da3"),
    ("synth-000038", "1a318559259bd318"),
    ("synth-000039", "89ea0bef8548bd1c"),
    ("synth-000040", "b817d0f0fb406c6f"),
    ("synth-000041", "b300cffa0e2bf957"),
    ("synth-000042", "952cd3235f7fb3d2"),
    ("synth-000043", "594eb316982b3fef"),
    ("synth-000044", "b01ef341378e8b18"),
    ("synth-000045", "45b6b9c8531cff67"),
    ("synth-000046", "dba01ee9f398d628"),
    ("synth-000047", "2ddfb08dfee632e7"),
    ("synth-000048", "bcbcbfb208c5981f"),
    ("synth-000049", "18638f72950f9b88"),
    ("synth-000050", "2762a3202cf1dae8"),
    ("synth-000051", "8de6133d31f4a6f6"),
    ("synth-000052", "a173490b24f50855"),
    ("synth-000053", "f58b3b7e3b910b5e"),
    ("synth-000054", "0d4d8248beddf37d"),
    ("synth-000055", "d097b67114b8633d"),
    ("synth-000056", "ee3a46de261e0ab0"),
    ("synth-000057", "87331658266c543f"),
    ("synth-000058", "9d62262ec4986251"),
    ("synth-000059", "e11adab760d1b899"),
    ("synth-000060", "bed1d913f1f3a79e"),
    ("synth-000061", "8b356d66fd3b7dc6"),
    ("synth-000062", "322c4f15078c4051"),
    ("synth-000063", "1f665bf6b274c555"),
    ("synth-000064", "225fe1879d366ec5"),
    ("synth-000065", "d074768548981f2f"),
    ("synth-000066", "5b426e6c5af4a1b5"),
    ("synth-000067", "1aee7d3f76714386"),
    ("synth-000068", "0639a3405a99890f"),
    ("synth-000069", "41cf1bd75b393f06"),
    ("synth-000070", "115e725c3857c449"),
    ("synth-000071", "b48bce53d627839c"),
    ("synth-000072", "fe9b96d929505872"),
    ("synth-000073", "ca2a3bc9af8734db"),
    ("synth-000074", "f540ce9baf4e3457"),
    ("synth-000075", "d4f926feca162b07"),
    ("synth-000076", "fc531d97a8b9e84b"),
    ("synth-000077", "dec429a2508caf0e"),
    ("synth-000078", "eccbaa75a84bef97"),
    ("synth-000079", "d10aca8f54a6ad03"),
    ("synth-000080", "46c35848d31f8f3c"),
    ("synth-000081", "8347b7ddf7567d86"),
    ("synth-000082", "3858ef62b43b4a32"),
    ("synth-000083", "4b8ce3593f3041db"),
    ("synth-000084", "5e9ab6c2f0f3ed8f"),
    ("synth-000085", "091a82f575f04753"),
    ("synth-000086", "9f8c664a512b0ffb"),
    ("synth-000087", "0fefa77ad065e2b0"),
    ("synth-000088", "81a0f1a3a573cadb"),
    ("synth-000089", "1ab5cbd8ac4e5088"),
    ("synth-000090", "a49be3addcfd6de4"),
    ("synth-000091", "52aa2299e89cb4c9"),
    ("synth-000092", "f488a44dd26c9336"),
    ("synth-000093", "d4e9e203868d3814"),
    ("synth-000094", "6b71401f6a9c23cb"),
    ("synth-000095", "74a6f8027ead7acf"),
    ("synth-000096", "85ead59a5346456d"),
    ("synth-000097", "d4632d668a90f479"),
    ("synth-000098", "3e5865c87f7567a9"),
    ("synth-000099", "d912637a4d37248f"),
    ("synth-000100", "5a4001cbddb9e192"),
    ("synth-000101", "a5cd841e4f4103e2"),
    ("synth-000102", "a09256c5d5a739c7"),
    ("synth-000103", "5aa52391861c1db7"),
    ("synth-000104", "1c724b833cc4eef0"),
    ("synth-000105", "cd6eb0463419cacc"),
    ("synth-000106", "c1e2733d52f96b35"),
    ("synth-000107", "93cfc1cdd5a57cb6"),
    ("synth-000108", "26ecd8b90e6ac7fa"),
    ("synth-000109", "f630094a94897ce0"),
    ("synth-000110", "d9789fd10fd69030"),
    ("synth-000111", "1047ea6f886087d1"),
    ("synth-000112", "5b72350cbc0266f3"),
    ("synth-000113", "198aa0ff4966f5c6"),
    ("synth-000114", "94ca9be4e2df2a15"),
    ("synth-000115", "54e6b3e34f30d69f"),
    ("synth-000116", "74aea89e7c8e3e1e"),
    ("synth-000117", "7b9bbc7e9b5a369d"),
    ("synth-000118", "a54c8f7b13e8cb01"),
    ("synth-000119", "ed9d7a7c3b7cfd43"),
    ("synth-000120", "1bac9303839ccaa8"),
    ("synth-000121", "34570a9ed76386a3"),
    ("synth-000122", "fee6b4c3289205c6"),
    ("synth-000123", "421ffaa1587a6204"),
    ("synth-000124", "28bdaf7dc7165e25"),
    ("synth-000125", "67ff5b1d11feea2c"),
    ("synth-000126", "1c49236f2e29dd6d"),
    ("synth-000127", "3c8c6ebcf5196544"),
    ("synth-000128", "205c49aa8a4fc01e"),
    ("synth-000129", "de9d7ae66aedefc2"),
    ("synth-000130", "7584060e770b906d"),
    ("synth-000131", "9b50801a464d0c11"),
    ("synth-000132", "6211da5b10e55b40"),
    ("synth-000133", "ca1d0d0060e5771d"),
    ("synth-000134", "b86b56e9e99e2aa0"),
    ("synth-000135", "152bdeb36c64bc37"),
    ("synth-000136", "244d33a7c5d677f0"),
    ("synth-000137", "9a4d6a782b9a02cd"),
    ("synth-000138", "429c1a333573b306"),
    ("synth-000139", "6ad336233fd251ad"),
    ("synth-000140", "efc215a85d52fb87"),
    ("synth-000141", "1824c972f321fb2b"),
    ("synth-000142", "1632cf31e0e1a198"),
    ("synth-000143", "3fade61d3417e37b"),
    ("synth-000144", "03a40cd8ffe9cacd"),
    ("synth-000145", "9bb53256734bc48e"),
    ("synth-000146", "60d500f488779081"),
    ("synth-000147", "640e2d9c90e184ef"),
    ("synth-000148", "bef2166258ee1f07"),
    ("synth-000149", "e7007217eb88ee4b"),
];
const DELFT_SHA256: &str = "7d3499f652e3d823606f8b3c6b58f90bb80058495983180bd533763d464598b2";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "474a058fda9bbae2"),
    ("503100000017303", "0ec7a828da87accf"),
    ("503100000022860", "673bd0027ff99abb"),
    ("503100000028000", "f4724fcc184d5850"),
    ("503100000026158", "77e380bcc14da5c4"),
    ("503100000026151", "151518b00b7ee20d"),
    ("503100000022861", "a33dcecead3d6558"),
    ("503100000004645", "fc59557854ef67df"),
    ("503100000017310", "6d482e71cb19c4ff"),
    ("503100000004637", "3671a5e531534009"),
    ("503100000026308", "f36f5cace1365cb8"),
    ("503100000026230", "e5e748dea61b4493"),
    ("503100000026153", "36112cdd5c2038e8"),
    ("503100000004643", "3c3362f68c428e72"),
    ("503100000004636", "f2b7a274fe81ea59"),
    ("503100000026237", "de05966e45a5ef16"),
    ("503100000026235", "1f5fead67a92ba42"),
    ("503100000026219", "3ac0bc0f26491b60"),
    ("503100000029881", "3144a8afdf0c9f72"),
    ("503100000018519", "461fba26fe145fb7"),
    ("503100000026302", "cea8d562c22ef196"),
    ("503100000027996", "a0182d479827753d"),
    ("503100000026299", "305116539fb5c9ac"),
    ("503100000018596", "919ec86f5bfa5e9a"),
    ("503100000026312", "e64c496a69d995b1"),
    ("503100000032235", "94210e755c3eb8de"),
    ("503100000027889", "586e89a0aebfa8df"),
    ("503100000017311", "01fdc51e54ef1230"),
    ("503100000027998", "31609d5547242714"),
    ("503100000018601", "cfad1673bf6c90c7"),
    ("503100000017409", "4378df4fbff4bd25"),
    ("503100000017313", "ee2c603f1358d54c"),
    ("503100000029882", "6f3d9c6255d934ea"),
    ("503100000017405", "2e2e9bb18c5b8bf4"),
    ("503100000027887", "012ebcf27fb0713f"),
    ("503100000017219", "ab53347bfcada26c"),
    ("503100000017415", "870e40894689ae55"),
    ("503100000032720", "f03966968c508b7a"),
    ("503100000018593", "dda70fc2545b101f"),
    ("503100000018591", "24f6a872dd60517f"),
    ("503100000017414", "0a46c6cb8887d2c8"),
    ("503100000026227", "3336591ea0aeb838"),
    ("503100000027891", "6632d22ae4649a01"),
    ("503100000032723", "4a784572645e4405"),
    ("503100000018588", "d6c41e289b21af57"),
    ("503100000027890", "c733f3a68176fd58"),
    ("503100000017309", "d75ab868246b64e5"),
    ("503100000026231", "a050808bc3efae81"),
    ("503100000017420", "43c74b8fb321ab88"),
    ("503100000026313", "b94b651c4da259d2"),
    ("503100000022862", "1a888a32399b075f"),
    ("503100000017215", "027361e2f300f14e"),
    ("503100000026218", "796d458fa179a827"),
    ("503100000018606", "87fd379a0aa23ff7"),
    ("503100000026304", "d50f611dec67af81"),
    ("503100000018594", "e796a60c1c80cf6e"),
    ("503100000026306", "461e0b8ae440bb1d"),
    ("503100000022859", "ee4b19f0a13b38d6"),
    ("503100000022786", "fcd609c89ba64278"),
    ("503100000022788", "99ff0b2c421fceaa"),
    ("503100000029914", "e83220e532b7b4e6"),
    ("503100000004640", "90ba7df1c91415fc"),
    ("503100000004048", "4b65702ab89f9afd"),
    ("503100000018598", "3404b1e4d5070bb0"),
    ("503100000018600", "cdd5df2edff758e4"),
    ("503100000017408", "11249f95efce75c8"),
    ("503100000018590", "adb050157e8f6d16"),
    ("503100000005344", "7bc2a0ab30d6aec0"),
    ("503100000018610", "79551bc7c327183e"),
    ("503100000017220", "7eba53f42a817859"),
    ("503100000017412", "ff0729989f0148b4"),
    ("503100000017315", "60b841fcdd7b4446"),
    ("503100000032718", "7e80c88d562c14d8"),
    ("503100000004647", "ddfee9a3bb82f547"),
    ("503100000004642", "f01e16bcc27428a7"),
    ("503100000026236", "6c33cf0210e810db"),
    ("503100000026226", "5289d7d534b81780"),
    ("503100000026220", "d3fe4129564ef587"),
    ("503100000026154", "78c3ee6db50dce69"),
    ("503100000026229", "7161d2e0de27a40c"),
    ("503100000017410", "68e62adeef47d638"),
    ("503100000017422", "6b9fd5e6e589ce5f"),
    ("503100000026233", "0c9ef2974c9248d7"),
    ("503100000017218", "e8d3080ebec0a5a4"),
    ("503100000022858", "60ea85dfcaf08a7c"),
    ("503100000026300", "62064ca795b6f4a4"),
    ("503100000026232", "3a827427f856a45c"),
    ("503100000022857", "ceaab3e5aae98ff1"),
    ("503100000017424", "4356868f64490672"),
    ("503100000029913", "cf2aac547771738f"),
    ("503100000004646", "003b1a7bda305983"),
    ("503100000018589", "ec8574507a16bfdc"),
    ("503100000027892", "c98a38980311a1f4"),
    ("503100000017418", "932d01bd9345b5e8"),
    ("503100000000035", "457e98f178fa91c2"),
    ("503100000017416", "9678aa4f16e60174"),
    ("503100000026298", "53874dff8fac70c7"),
    ("503100000018599", "6927453fe7cf52f6"),
    ("503100000017502", "cb1282b7b9908a64"),
    ("503100000018609", "d7a9051bc9807766"),
    ("503100000027999", "6484ef1e460ca89e"),
    ("503100000018605", "35b3f55b10d14885"),
    ("503100000004630", "00b12b3f0f68301e"),
    ("503100000018611", "21fa71511c160ca9"),
    ("503100000026225", "0f00bcbd224341bd"),
    ("503100000018602", "7c8c5e14738e435e"),
    ("503100000022856", "c62797c355472289"),
    ("503100000017308", "f553f675c71b4a5c"),
    ("503100000026307", "386afa976f929746"),
    ("503100000017407", "42d6415aa9fe91ba"),
    ("503100000004571", "3de38b901a8b9fb5"),
    ("503100000018608", "866e7ad2f41bbd7e"),
    ("503100000018517", "110dd66f8eadff8a"),
    ("503100000026152", "bd15e94ef443980d"),
    ("503100000026305", "f9791dee6d017bbe"),
    ("503100000017403", "a27552a73ebb7707"),
    ("503100000018607", "0d635052d46172a2"),
    ("503100000027997", "9fe56f1c91c481ed"),
    ("503100000026310", "d7c56d8379c93f3b"),
    ("503100000026228", "306b0c3d197f693b"),
    ("503100000017045", "db945a413b26bc30"),
    ("503100000017304", "c6ba7b29b887d285"),
    ("503100000032234", "0c0b735ff8228fd0"),
    ("503100000026222", "7afd4c962e7a7659"),
    ("503100000017318", "30c3abac5f4b1113"),
    ("503100000022863", "b3f147843fe2264e"),
    ("503100000026309", "45c69f69caf200ed"),
    ("503100000017317", "7e883df091ee4a36"),
    ("503100000032719", "0626940ffc86f12b"),
    ("503100000026315", "edae337d6ce8dc83"),
    ("503100000026234", "8aa801a498c7a3b8"),
    ("503100000026157", "3dd300a80e307b8b"),
    ("503100000022784", "5a1684a6b319e586"),
    ("503100000017417", "68cc641475044dde"),
    ("503100000017501", "1e6a7fbddc782d43"),
    ("503100000018604", "792df55ec332f573"),
    ("503100000025336", "35a5144d62367fbc"),
    ("503100000004644", "27a8374225f96172"),
    ("503100000026303", "fae354ba94f4840b"),
    ("503100000017316", "9a8b3a03bf05dffa"),
    ("503100000032721", "6ede85ce962e1bd6"),
    ("503100000018587", "0b9c6e55f2ef9a33"),
    ("503100000018595", "7882309966adfeb2"),
    ("503100000026224", "dfbcf4d3917ff7c0"),
    ("503100000017307", "ea4aed446bb1745f"),
    ("503100000026221", "d6411d22f9657268"),
    ("503100000018597", "5106348c899c44f2"),
    ("503100000017221", "fa1824c54982bbd9"),
    ("503100000026156", "63a225c0a12879ae"),
    ("503100000032725", "ca9bb0a1429e249e"),
    ("503100000022785", "3863711c968858bb"),
    ("503100000017319", "39b0890e2ff134a1"),
    ("503100000026155", "8b9934a33afdff39"),
    ("503100000017320", "4b29ccbb9f88a2e6"),
    ("503100000033625", "ab241d96565b0492"),
    ("503100000026301", "134e29c399b97d28"),
    ("503100000026311", "1389bd199a9cd9bd"),
    ("503100000022787", "f939c3ef938c6736"),
    ("503100000017314", "2698750432c3fe7d"),
    ("503100000028346", "b00e1b7d8a6e4291"),
];
