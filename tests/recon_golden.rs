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
const TOWN_SHA256: &str = "7d6bce1fa3c31a178ec1d48decabd7d9e926c42a43839b38d84e177f75a576d6";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "092699c79abeddf9"),
    ("synth-000001", "92c2689e04612a20"),
    ("synth-000002", "d05a3d969ce04b69"),
    ("synth-000003", "033d67193e2a432e"),
    ("synth-000004", "18f60296edf63e2f"),
    ("synth-000005", "e8865acdbebc449c"),
    ("synth-000006", "bbdf59774a0a46aa"),
    ("synth-000007", "dd4f53a2403c3d42"),
    ("synth-000008", "d2db44d2bb353c69"),
    ("synth-000009", "039f51c76cc6b6ec"),
    ("synth-000010", "b35ca142ce163230"),
    ("synth-000011", "34a08b9892c2cdf5"),
    ("synth-000012", "f246f28885be7132"),
    ("synth-000013", "356d9e6ad6b7a93a"),
    ("synth-000014", "1e2265c2cc5ea5ec"),
    ("synth-000015", "8de7dcacdab0cd81"),
    ("synth-000016", "737495c87353de35"),
    ("synth-000017", "4533078da89d4a69"),
    ("synth-000018", "b40b77a44233645e"),
    ("synth-000019", "cd07572e7c9c2e21"),
    ("synth-000020", "c72f6e0397ed6e00"),
    ("synth-000021", "030eee72dc2466ea"),
    ("synth-000022", "96e6e39d6841966f"),
    ("synth-000023", "49b7c8776de4571a"),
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
    ("synth-000035", "469eb5a5f8ef5855"),
    ("synth-000036", "f4235e4e59ad2821"),
    ("synth-000037", "479e97bc2dd80182"),
    ("synth-000038", "1a318559259bd318"),
    ("synth-000039", "047713b3381a1448"),
    ("synth-000040", "ffa646054d2a54f2"),
    ("synth-000041", "b300cffa0e2bf957"),
    ("synth-000042", "d7a2a8ea1c32fbb7"),
    ("synth-000043", "594eb316982b3fef"),
    ("synth-000044", "b01ef341378e8b18"),
    ("synth-000045", "45b6b9c8531cff67"),
    ("synth-000046", "c126e474c476756e"),
    ("synth-000047", "2ddfb08dfee632e7"),
    ("synth-000048", "bcbcbfb208c5981f"),
    ("synth-000049", "18638f72950f9b88"),
    ("synth-000050", "6244049040e92441"),
    ("synth-000051", "ea368cdb6f89c3da"),
    ("synth-000052", "9338bda7a2efd350"),
    ("synth-000053", "f58b3b7e3b910b5e"),
    ("synth-000054", "0d4d8248beddf37d"),
    ("synth-000055", "c45573b660b6d4b0"),
    ("synth-000056", "ee3a46de261e0ab0"),
    ("synth-000057", "87331658266c543f"),
    ("synth-000058", "9d62262ec4986251"),
    ("synth-000059", "e11adab760d1b899"),
    ("synth-000060", "b0ac21b13919cb95"),
    ("synth-000061", "0a36e31c6c6bcaa6"),
    ("synth-000062", "296098b18465e03e"),
    ("synth-000063", "1f665bf6b274c555"),
    ("synth-000064", "5385a0fdaf15adcc"),
    ("synth-000065", "d074768548981f2f"),
    ("synth-000066", "1b5ffcd755a7308f"),
    ("synth-000067", "1aee7d3f76714386"),
    ("synth-000068", "0639a3405a99890f"),
    ("synth-000069", "41cf1bd75b393f06"),
    ("synth-000070", "115e725c3857c449"),
    ("synth-000071", "b48bce53d627839c"),
    ("synth-000072", "fe9b96d929505872"),
    ("synth-000073", "ca2a3bc9af8734db"),
    ("synth-000074", "f540ce9baf4e3457"),
    ("synth-000075", "d4f926feca162b07"),
    ("synth-000076", "f3abd6f6fe66599d"),
    ("synth-000077", "05022f29434eaddd"),
    ("synth-000078", "eccbaa75a84bef97"),
    ("synth-000079", "d10aca8f54a6ad03"),
    ("synth-000080", "46c35848d31f8f3c"),
    ("synth-000081", "8347b7ddf7567d86"),
    ("synth-000082", "2ac29ddf71995f1d"),
    ("synth-000083", "4b8ce3593f3041db"),
    ("synth-000084", "e090bb0f03c99bd0"),
    ("synth-000085", "091a82f575f04753"),
    ("synth-000086", "9f8c664a512b0ffb"),
    ("synth-000087", "0fefa77ad065e2b0"),
    ("synth-000088", "ca4279dd78c38067"),
    ("synth-000089", "73fa43ae16c46436"),
    ("synth-000090", "a49be3addcfd6de4"),
    ("synth-000091", "f2f614bb3fe1b495"),
    ("synth-000092", "f488a44dd26c9336"),
    ("synth-000093", "d4e9e203868d3814"),
    ("synth-000094", "11f0d9be82b89556"),
    ("synth-000095", "74a6f8027ead7acf"),
    ("synth-000096", "b6c26517bdc56f0f"),
    ("synth-000097", "c0b93f03417558d3"),
    ("synth-000098", "e84a0419b8e38634"),
    ("synth-000099", "48359f30feed6e0e"),
    ("synth-000100", "5a4001cbddb9e192"),
    ("synth-000101", "a5cd841e4f4103e2"),
    ("synth-000102", "2c4283926cd4f4a7"),
    ("synth-000103", "5aa52391861c1db7"),
    ("synth-000104", "87c3cfde96df9fef"),
    ("synth-000105", "cd6eb0463419cacc"),
    ("synth-000106", "c5f033fd46400b30"),
    ("synth-000107", "93cfc1cdd5a57cb6"),
    ("synth-000108", "26ecd8b90e6ac7fa"),
    ("synth-000109", "f630094a94897ce0"),
    ("synth-000110", "d9789fd10fd69030"),
    ("synth-000111", "1047ea6f886087d1"),
    ("synth-000112", "a6e029f6e8418cda"),
    ("synth-000113", "198aa0ff4966f5c6"),
    ("synth-000114", "40cc0c74ce7b2c6a"),
    ("synth-000115", "54e6b3e34f30d69f"),
    ("synth-000116", "1be10b766c5583bf"),
    ("synth-000117", "7b9bbc7e9b5a369d"),
    ("synth-000118", "a54c8f7b13e8cb01"),
    ("synth-000119", "24adf712491a758d"),
    ("synth-000120", "1300337f29e26117"),
    ("synth-000121", "34570a9ed76386a3"),
    ("synth-000122", "da825d3817236933"),
    ("synth-000123", "421ffaa1587a6204"),
    ("synth-000124", "0ff58eb23ff58f2c"),
    ("synth-000125", "2e8f358b233d6821"),
    ("synth-000126", "79547f30279c95b1"),
    ("synth-000127", "3c8c6ebcf5196544"),
    ("synth-000128", "205c49aa8a4fc01e"),
    ("synth-000129", "de9d7ae66aedefc2"),
    ("synth-000130", "7584060e770b906d"),
    ("synth-000131", "9b50801a464d0c11"),
    ("synth-000132", "6211da5b10e55b40"),
    ("synth-000133", "84a16c2d1f603fd4"),
    ("synth-000134", "b86b56e9e99e2aa0"),
    ("synth-000135", "c9093c391db09dac"),
    ("synth-000136", "244d33a7c5d677f0"),
    ("synth-000137", "9a4d6a782b9a02cd"),
    ("synth-000138", "857c0f80f13cc3b7"),
    ("synth-000139", "6ad336233fd251ad"),
    ("synth-000140", "81cbcfcd158d9c49"),
    ("synth-000141", "1824c972f321fb2b"),
    ("synth-000142", "1632cf31e0e1a198"),
    ("synth-000143", "3fade61d3417e37b"),
    ("synth-000144", "03a40cd8ffe9cacd"),
    ("synth-000145", "9bb53256734bc48e"),
    ("synth-000146", "60d500f488779081"),
    ("synth-000147", "c315e6aa03fe1c66"),
    ("synth-000148", "bef2166258ee1f07"),
    ("synth-000149", "e7007217eb88ee4b"),
];
const DELFT_SHA256: &str = "181ce36ba5e0d6a62e76ad6d05a5d60eaa25c4cab603e4e2af2d290f8ef7d329";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "474a058fda9bbae2"),
    ("503100000017303", "78a2ba33872d64b9"),
    ("503100000022860", "77113d0bb6ef28c6"),
    ("503100000028000", "f4724fcc184d5850"),
    ("503100000026158", "77e380bcc14da5c4"),
    ("503100000026151", "9c7b7d4ebd6200f0"),
    ("503100000022861", "a33dcecead3d6558"),
    ("503100000004645", "88e07ccfd0cb2bfa"),
    ("503100000017310", "79b2d66bcfbda595"),
    ("503100000004637", "3671a5e531534009"),
    ("503100000026308", "e244bee9cbb8cb78"),
    ("503100000026230", "d688d74d10861d79"),
    ("503100000026153", "36112cdd5c2038e8"),
    ("503100000004643", "3c3362f68c428e72"),
    ("503100000004636", "e2a9d2e041f87c6c"),
    ("503100000026237", "ea474d880588dfa6"),
    ("503100000026235", "2c70b2162d264b53"),
    ("503100000026219", "16d997339f65d814"),
    ("503100000029881", "3144a8afdf0c9f72"),
    ("503100000018519", "461fba26fe145fb7"),
    ("503100000026302", "084da53ed189a6b4"),
    ("503100000027996", "a0182d479827753d"),
    ("503100000026299", "305116539fb5c9ac"),
    ("503100000018596", "01bc6adef21c35b0"),
    ("503100000026312", "e64c496a69d995b1"),
    ("503100000032235", "94210e755c3eb8de"),
    ("503100000027889", "586e89a0aebfa8df"),
    ("503100000017311", "73418dbf2fa78863"),
    ("503100000027998", "31609d5547242714"),
    ("503100000018601", "cfad1673bf6c90c7"),
    ("503100000017409", "4378df4fbff4bd25"),
    ("503100000017313", "cd2bbcb9f4a3930f"),
    ("503100000029882", "6f3d9c6255d934ea"),
    ("503100000017405", "2e2e9bb18c5b8bf4"),
    ("503100000027887", "0764d50a30548403"),
    ("503100000017219", "a8c6643f60c81937"),
    ("503100000017415", "870e40894689ae55"),
    ("503100000032720", "15d4bd6a81f26e54"),
    ("503100000018593", "dda70fc2545b101f"),
    ("503100000018591", "19e74b47e460f461"),
    ("503100000017414", "0a46c6cb8887d2c8"),
    ("503100000026227", "3336591ea0aeb838"),
    ("503100000027891", "6632d22ae4649a01"),
    ("503100000032723", "15c7076b0a23073f"),
    ("503100000018588", "d6c41e289b21af57"),
    ("503100000027890", "c733f3a68176fd58"),
    ("503100000017309", "f837026d5c7d3e10"),
    ("503100000026231", "a050808bc3efae81"),
    ("503100000017420", "43c74b8fb321ab88"),
    ("503100000026313", "b94b651c4da259d2"),
    ("503100000022862", "8d677269b8f51f15"),
    ("503100000017215", "3a85130a54127012"),
    ("503100000026218", "2d2a7091c5ef308a"),
    ("503100000018606", "87fd379a0aa23ff7"),
    ("503100000026304", "d50f611dec67af81"),
    ("503100000018594", "e796a60c1c80cf6e"),
    ("503100000026306", "461e0b8ae440bb1d"),
    ("503100000022859", "a5cce67d07d4c27c"),
    ("503100000022786", "44d85bd465cbed48"),
    ("503100000022788", "0380834c7d95533f"),
    ("503100000029914", "b28eced7392a42bf"),
    ("503100000004640", "2e0da9a8ac75ebb1"),
    ("503100000004048", "b42388b0bfe1723a"),
    ("503100000018598", "3404b1e4d5070bb0"),
    ("503100000018600", "3d53fd03601d6daa"),
    ("503100000017408", "11249f95efce75c8"),
    ("503100000018590", "adb050157e8f6d16"),
    ("503100000005344", "92d9a3957ab358d8"),
    ("503100000018610", "79551bc7c327183e"),
    ("503100000017220", "7eba53f42a817859"),
    ("503100000017412", "ff0729989f0148b4"),
    ("503100000017315", "0ae7892a5348ad57"),
    ("503100000032718", "bc68bbf0bbbc22f9"),
    ("503100000004647", "ddfee9a3bb82f547"),
    ("503100000004642", "879d94a0a47efb0d"),
    ("503100000026236", "6c33cf0210e810db"),
    ("503100000026226", "5289d7d534b81780"),
    ("503100000026220", "d3fe4129564ef587"),
    ("503100000026154", "78c3ee6db50dce69"),
    ("503100000026229", "7161d2e0de27a40c"),
    ("503100000017410", "68e62adeef47d638"),
    ("503100000017422", "6b9fd5e6e589ce5f"),
    ("503100000026233", "0c9ef2974c9248d7"),
    ("503100000017218", "ab38c6e539275569"),
    ("503100000022858", "7a02ed5b0577a72c"),
    ("503100000026300", "e53ce7f3b74abaf9"),
    ("503100000026232", "3a827427f856a45c"),
    ("503100000022857", "a100314d77e2b4a8"),
    ("503100000017424", "4356868f64490672"),
    ("503100000029913", "5c9fa96c9fca24d3"),
    ("503100000004646", "b8a0003761b3b0ff"),
    ("503100000018589", "ec8574507a16bfdc"),
    ("503100000027892", "c98a38980311a1f4"),
    ("503100000017418", "932d01bd9345b5e8"),
    ("503100000000035", "98b8fd90c45340f3"),
    ("503100000017416", "9678aa4f16e60174"),
    ("503100000026298", "0158c862b25c3f34"),
    ("503100000018599", "6927453fe7cf52f6"),
    ("503100000017502", "cb1282b7b9908a64"),
    ("503100000018609", "d7a9051bc9807766"),
    ("503100000027999", "9b8df006d8dd105c"),
    ("503100000018605", "35b3f55b10d14885"),
    ("503100000004630", "1671e0f1c451e26b"),
    ("503100000018611", "21fa71511c160ca9"),
    ("503100000026225", "0f00bcbd224341bd"),
    ("503100000018602", "12d99e57d8f0ab7a"),
    ("503100000022856", "5d440ce6a0d509c3"),
    ("503100000017308", "ab017cd85bdd17b9"),
    ("503100000026307", "3a99723bf3348e7e"),
    ("503100000017407", "b6c0058158b42885"),
    ("503100000004571", "b8938de5b40a2c0e"),
    ("503100000018608", "866e7ad2f41bbd7e"),
    ("503100000018517", "110dd66f8eadff8a"),
    ("503100000026152", "5862dd1144dfaa6d"),
    ("503100000026305", "7210915055574fa4"),
    ("503100000017403", "e5c57884f4560b44"),
    ("503100000018607", "0d635052d46172a2"),
    ("503100000027997", "9fe56f1c91c481ed"),
    ("503100000026310", "ca9059affc603334"),
    ("503100000026228", "306b0c3d197f693b"),
    ("503100000017045", "48d5bad8fed5586b"),
    ("503100000017304", "f541aab12ef54075"),
    ("503100000032234", "840fffc20f8bac6d"),
    ("503100000026222", "7afd4c962e7a7659"),
    ("503100000017318", "30c3abac5f4b1113"),
    ("503100000022863", "bb35fd1c2b712418"),
    ("503100000026309", "104bbe192f8bee5c"),
    ("503100000017317", "87a8c613f192d12d"),
    ("503100000032719", "022313a3c1425383"),
    ("503100000026315", "edae337d6ce8dc83"),
    ("503100000026234", "8aa801a498c7a3b8"),
    ("503100000026157", "28c3273a3550e415"),
    ("503100000022784", "5a1684a6b319e586"),
    ("503100000017417", "68cc641475044dde"),
    ("503100000017501", "1e6a7fbddc782d43"),
    ("503100000018604", "792df55ec332f573"),
    ("503100000025336", "a4a9ff1ba5c4d116"),
    ("503100000004644", "27a8374225f96172"),
    ("503100000026303", "fae354ba94f4840b"),
    ("503100000017316", "9a8b3a03bf05dffa"),
    ("503100000032721", "ac3c1fb1cda6e18d"),
    ("503100000018587", "6e22fe6df72e73bd"),
    ("503100000018595", "aaffeadc59d27f35"),
    ("503100000026224", "dfbcf4d3917ff7c0"),
    ("503100000017307", "3c5fa38d03e0af19"),
    ("503100000026221", "b77ccdf825d0d20c"),
    ("503100000018597", "5106348c899c44f2"),
    ("503100000017221", "fa1824c54982bbd9"),
    ("503100000026156", "63a225c0a12879ae"),
    ("503100000032725", "5e3de9b21251141c"),
    ("503100000022785", "3863711c968858bb"),
    ("503100000017319", "e28bd01d6cb57f35"),
    ("503100000026155", "769ceb8b0d9e3b2e"),
    ("503100000017320", "4b29ccbb9f88a2e6"),
    ("503100000033625", "ab241d96565b0492"),
    ("503100000026301", "5b96779112e8d020"),
    ("503100000026311", "1389bd199a9cd9bd"),
    ("503100000022787", "59ee3145c5d2dfba"),
    ("503100000017314", "7107a883c927e6d5"),
    ("503100000028346", "18c64922591431be"),
];
