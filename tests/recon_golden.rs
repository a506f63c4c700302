//! Reconstruction output is pinned: the same inputs give the bytes recorded before the
//! stage refactoring of issue 13 (no database).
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
//! [`DELFT`]. The shared data must be present: without it the test fails, it never
//! skips.

mod common;

use std::path::Path;

use geo::{BoundingRect, Contains, Coord, Distance, Euclidean, LineString, MultiPolygon};
use geo::{Point, Polygon};
use rstar::Envelope;
use rstar::{primitives::GeomWithData, RTree, AABB};
use sha2::{Digest, Sha256};
use tetto::geom::{class, FlatGround, Ground, LidarPoint, Solid};
use tetto::recon::{reconstruct, BuildingInput, Params, ReconError, Reconstruction};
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

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_bits().to_le_bytes());
}

fn put_usize(out: &mut Vec<u8>, v: usize) {
    out.extend_from_slice(&(v as u64).to_le_bytes());
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    put_usize(out, s.len());
    out.extend_from_slice(s.as_bytes());
}

fn put_solid(out: &mut Vec<u8>, s: &Solid) {
    put_usize(out, s.faces.len());
    for f in &s.faces {
        put_str(out, f.kind.as_str());
        for ring in std::iter::once(&f.exterior).chain(f.interiors.iter()) {
            put_usize(out, ring.len());
            for p in ring {
                put_f64(out, p.x);
                put_f64(out, p.y);
                put_f64(out, p.z);
            }
        }
        put_usize(out, f.interiors.len());
    }
}

/// Every output byte but the elapsed times (the serialization of
/// `tests/recon_determinism.rs`).
fn serialize(res: &Result<Reconstruction, ReconError>) -> Vec<u8> {
    let mut out = Vec::new();
    let rec = match res {
        Err(e) => {
            put_str(&mut out, &format!("error {e}"));
            return out;
        }
        Ok(r) => r,
    };
    put_str(&mut out, rec.best.as_str());
    put_str(&mut out, rec.lod_reason.as_deref().unwrap_or("-"));
    put_solid(&mut out, &rec.lod12);
    for s in [&rec.lod13, &rec.lod22] {
        match s {
            Some(s) => put_solid(&mut out, s),
            None => put_str(&mut out, "none"),
        }
    }
    let a = &rec.attributes;
    put_str(&mut out, a.roof_type.as_str());
    put_str(&mut out, a.solver);
    for v in [
        a.roof_planes,
        a.point_count,
        a.planes_detected,
        a.roof_lines,
        a.cells,
    ] {
        put_usize(&mut out, v);
    }
    for v in [
        a.ground_height_min,
        a.ground_height_mean,
        a.h_min,
        a.h_50p,
        a.h_70p,
        a.h_max,
        a.volume,
        a.roof_area,
        a.rmse,
        a.density,
        a.inlier_fraction,
        a.open_area,
    ] {
        put_f64(&mut out, v);
    }
    put_str(&mut out, a.open_roofed_reason.as_deref().unwrap_or("-"));
    out.push(u8::from(a.valid));
    put_usize(&mut out, a.error_codes.len());
    for c in &a.error_codes {
        out.extend_from_slice(&c.to_le_bytes());
    }
    put_usize(&mut out, a.faces.len());
    for f in &a.faces {
        put_str(&mut out, f.kind.as_str());
        put_f64(&mut out, f.area);
        put_f64(&mut out, f.slope_deg);
        put_f64(&mut out, f.azimuth_deg.unwrap_or(f64::NAN));
    }
    out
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
    let outputs = delft_outputs();
    assert_same("delft", &outputs, DELFT_SHA256, &DELFT);
}

// Recorded from commit 7b7caf3 (before the stage refactoring), release profile.
const TOWN_SHA256: &str = "64c91db2298f822ba31410687ba54f0952888bf15a7e75c6a4b7458ec0876705";
const TOWN: [(&str, &str); 150] = [
    ("synth-000000", "1b3d132a2c4e37b0"),
    ("synth-000001", "a025602166c15ae8"),
    ("synth-000002", "9cb15eddf02f0eb0"),
    ("synth-000003", "6855c6bb0c20aa48"),
    ("synth-000004", "3d6021e1364d699a"),
    ("synth-000005", "b4160af322941c38"),
    ("synth-000006", "351dc7ebfe1b75b5"),
    ("synth-000007", "15625319ceaa648b"),
    ("synth-000008", "881b996ef54f5424"),
    ("synth-000009", "b3a5a41e35654986"),
    ("synth-000010", "7fdb95759b95b6be"),
    ("synth-000011", "39787e09fea19035"),
    ("synth-000012", "38b3c14bca4e5244"),
    ("synth-000013", "ce939abd5b9e2adb"),
    ("synth-000014", "dd957f94404d1d17"),
    ("synth-000015", "ef5e075fa3de3500"),
    ("synth-000016", "abf85a761831af84"),
    ("synth-000017", "36ece8b91357cb1b"),
    ("synth-000018", "01c02f02ce676e0d"),
    ("synth-000019", "a286324221afd439"),
    ("synth-000020", "05b6bf50e246cf8c"),
    ("synth-000021", "6241be4ac63b1503"),
    ("synth-000022", "5ffa3b56b83655ee"),
    ("synth-000023", "358332b852c07eb4"),
    ("synth-000024", "89614fe89abc4270"),
    ("synth-000025", "dd5f9ad40a445ec7"),
    ("synth-000026", "c9a8e9b682e41855"),
    ("synth-000027", "2222eac1dabc276f"),
    ("synth-000028", "d08fe2b4316803b4"),
    ("synth-000029", "e189b1f1541fb917"),
    ("synth-000030", "608a3432bd2c8d9a"),
    ("synth-000031", "55130bd06f27ca1a"),
    ("synth-000032", "35c78a37dd0886a4"),
    ("synth-000033", "06dc3b9588fa9444"),
    ("synth-000034", "169a7cc05ccd9d3c"),
    ("synth-000035", "38ed13680d28a288"),
    ("synth-000036", "97252001027be8e7"),
    ("synth-000037", "6272c118dbde2772"),
    ("synth-000038", "b1ab146ad83e16a7"),
    ("synth-000039", "717d0cf4758f437c"),
    ("synth-000040", "55629fb1dbac5c9b"),
    ("synth-000041", "05555aced0ca8d0b"),
    ("synth-000042", "135bcf088fc15637"),
    ("synth-000043", "8dd70a76342817fd"),
    ("synth-000044", "f1cfbdf2423913de"),
    ("synth-000045", "6994809cda4ae868"),
    ("synth-000046", "709ac7a25da490c1"),
    ("synth-000047", "89f7b274657102e0"),
    ("synth-000048", "1b5794cb0317ce9c"),
    ("synth-000049", "ca5fa924e6775296"),
    ("synth-000050", "c6a45609cb877d3d"),
    ("synth-000051", "7c699d2401bead70"),
    ("synth-000052", "1ff9d95d3e949d97"),
    ("synth-000053", "c93d992d18783ddb"),
    ("synth-000054", "969c02c280ca5062"),
    ("synth-000055", "a09e83bafff76089"),
    ("synth-000056", "4c05b28ba3c97c8a"),
    ("synth-000057", "d623317af7e42606"),
    ("synth-000058", "96246cceaf199f66"),
    ("synth-000059", "9a374ad2081cf0be"),
    ("synth-000060", "517b0898a51ae3de"),
    ("synth-000061", "d5f1b47a9012a518"),
    ("synth-000062", "23d1f55c781e1b42"),
    ("synth-000063", "4dc9ad3ce74290db"),
    ("synth-000064", "c2fed4636006d539"),
    ("synth-000065", "00b4af9051586539"),
    ("synth-000066", "2e63fd865ade483e"),
    ("synth-000067", "d65ec0101ffb5139"),
    ("synth-000068", "d699788b283e3eb0"),
    ("synth-000069", "7c43e6f649d4a6b8"),
    ("synth-000070", "559d62a9fecc3418"),
    ("synth-000071", "c6fb6d1d5b4f9896"),
    ("synth-000072", "986ab794c7705f55"),
    ("synth-000073", "651327206bc1430c"),
    ("synth-000074", "9796145adbbe8579"),
    ("synth-000075", "5a3b94fbb8f8473e"),
    ("synth-000076", "4e70286a150555e9"),
    ("synth-000077", "ff31ae5ebd3eb28f"),
    ("synth-000078", "c22dea594035ffc4"),
    ("synth-000079", "f9d23a492ab0a552"),
    ("synth-000080", "3973ef16ebb50da8"),
    ("synth-000081", "e8d219a87298dcb1"),
    ("synth-000082", "5114a448ced90e18"),
    ("synth-000083", "81d605c8443e7089"),
    ("synth-000084", "e4b1cf9d9d27de2d"),
    ("synth-000085", "4686d67436d5cb76"),
    ("synth-000086", "9a7f6908f4440d8e"),
    ("synth-000087", "4fc4f82e35a28fb0"),
    ("synth-000088", "2c4d7d86a7a09845"),
    ("synth-000089", "9c9ba750095723c0"),
    ("synth-000090", "21c310c1c0c39dec"),
    ("synth-000091", "519122a067766e07"),
    ("synth-000092", "6eab99d5e78193ba"),
    ("synth-000093", "2aee74edde3df606"),
    ("synth-000094", "936c70ead4ce6775"),
    ("synth-000095", "0356611218366ac7"),
    ("synth-000096", "bd1c34f5b0dd65c4"),
    ("synth-000097", "a39854c2c8d9932a"),
    ("synth-000098", "de2bb8dae03cc9f6"),
    ("synth-000099", "dff9fe45018322c6"),
    ("synth-000100", "b8df89747ee2c979"),
    ("synth-000101", "02ec6ac74957cab0"),
    ("synth-000102", "8b8a51fefb675489"),
    ("synth-000103", "478ce670875acc07"),
    ("synth-000104", "9a0bf0e5e495a5d8"),
    ("synth-000105", "aca3309d3a84a05c"),
    ("synth-000106", "a5cfd8cb89269529"),
    ("synth-000107", "863e1d2fb97aece6"),
    ("synth-000108", "fbc38e77181eaa73"),
    ("synth-000109", "1b01f3cc34c27899"),
    ("synth-000110", "a361f396100de2cc"),
    ("synth-000111", "fb9ebdfd4e4fd500"),
    ("synth-000112", "001d1dc317699ca7"),
    ("synth-000113", "8ed96555178c7ab3"),
    ("synth-000114", "7eaa966609d993d6"),
    ("synth-000115", "b8f5df39619786d7"),
    ("synth-000116", "545200171ae98d30"),
    ("synth-000117", "8dcc47aa8949d881"),
    ("synth-000118", "160043380369a9ab"),
    ("synth-000119", "050861309604592e"),
    ("synth-000120", "93465bac4f2b92b3"),
    ("synth-000121", "80c8f6c662e1d26f"),
    ("synth-000122", "35a6350ef6bcf7e8"),
    ("synth-000123", "7af7bcf1ef8857ee"),
    ("synth-000124", "3b23d09c948586bd"),
    ("synth-000125", "82f03a462e9a99ff"),
    ("synth-000126", "305e8a13598eeefd"),
    ("synth-000127", "9cd9c6411b94b790"),
    ("synth-000128", "4b1490a62710fe7e"),
    ("synth-000129", "d2925ddf5fba3a02"),
    ("synth-000130", "dd06e522f3594c60"),
    ("synth-000131", "bcd81d63b87684ef"),
    ("synth-000132", "05e4c72e4518759d"),
    ("synth-000133", "ff4ad105d88e3a5d"),
    ("synth-000134", "e20876491aef8ecc"),
    ("synth-000135", "a71f116e814212e2"),
    ("synth-000136", "7062a7b4b3c85a9d"),
    ("synth-000137", "879bf67b5fc62e77"),
    ("synth-000138", "ad7f10277053719e"),
    ("synth-000139", "12becb9676f3bf5d"),
    ("synth-000140", "a60269c6605018bc"),
    ("synth-000141", "623c319470e8edc7"),
    ("synth-000142", "e0cc148c5e80421a"),
    ("synth-000143", "6ad5723e872a2a14"),
    ("synth-000144", "e26f63b5bf0b32b6"),
    ("synth-000145", "0912cb2d6e166cfd"),
    ("synth-000146", "918e629049b82edc"),
    ("synth-000147", "642f35bfe8744d21"),
    ("synth-000148", "8fd0c8cce087f507"),
    ("synth-000149", "7c0f145f430303a1"),
];

const DELFT_SHA256: &str = "5e5730f3f1cfbe123c5d716b277933c8b5623396dbcacfa896ae0f11137d497a";
const DELFT: [(&str, &str); 160] = [
    ("503100000018603", "023571123da28692"),
    ("503100000017303", "ffb813ecb2a6cef5"),
    ("503100000022860", "2c2c6d78beeeb98f"),
    ("503100000028000", "2413e991de9ba48b"),
    ("503100000026158", "c1efe73a64f6bc58"),
    ("503100000026151", "5680938250240c25"),
    ("503100000022861", "e3656cb9cabcf8be"),
    ("503100000004645", "9d8bc512cc79f507"),
    ("503100000017310", "6147d2cd638fafd9"),
    ("503100000004637", "275c4064f1d4330c"),
    ("503100000026308", "b65f1dfce04a88fb"),
    ("503100000026230", "a8c80a41e395fa13"),
    ("503100000026153", "e45c1a695775b101"),
    ("503100000004643", "c4bf24bde9afd006"),
    ("503100000004636", "6d90984d6812b9b1"),
    ("503100000026237", "34523ca866682d86"),
    ("503100000026235", "96fcc796c685267e"),
    ("503100000026219", "02b9e99b20abf47e"),
    ("503100000029881", "c5f7ef76fe874a29"),
    ("503100000018519", "f9e3e7188d608ea9"),
    ("503100000026302", "9e2c8f731ad5727b"),
    ("503100000027996", "fd92b1ab99013309"),
    ("503100000026299", "57e0c8af0b133f2f"),
    ("503100000018596", "6873c88af49a919c"),
    ("503100000026312", "965ab2287c4a1167"),
    ("503100000032235", "27d0dbc7371121c7"),
    ("503100000027889", "26a36f6026a5e5d8"),
    ("503100000017311", "93840186a36b5bc1"),
    ("503100000027998", "734ee776b78d73e3"),
    ("503100000018601", "a42090f56deb1bcd"),
    ("503100000017409", "1462319825f9feef"),
    ("503100000017313", "4bd03d9c88158ebb"),
    ("503100000029882", "e4b45f860ffa86b9"),
    ("503100000017405", "d81c02a8d36835cf"),
    ("503100000027887", "0a0fa92d884606a4"),
    ("503100000017219", "76f2c9849107b506"),
    ("503100000017415", "828e0e5c515cd2de"),
    ("503100000032720", "184e6cb41db1b81e"),
    ("503100000018593", "29f9a716cb2023b4"),
    ("503100000018591", "03f8cf8225cc3d61"),
    ("503100000017414", "f65260bd8c5e0b64"),
    ("503100000026227", "2e9b3b1bd848d6d1"),
    ("503100000027891", "310497fe65dcb2f6"),
    ("503100000032723", "b26ae26032366302"),
    ("503100000018588", "eb4944f07f7c0447"),
    ("503100000027890", "4cfbdd6839e4f502"),
    ("503100000017309", "1953b836f2bb16c6"),
    ("503100000026231", "8cd34cacf376ab1a"),
    ("503100000017420", "56cabcfe143becfe"),
    ("503100000026313", "d3762963f7454acd"),
    ("503100000022862", "9236b2ee284829ec"),
    ("503100000017215", "83060ba0917cfe27"),
    ("503100000026218", "36419eb3f2520171"),
    ("503100000018606", "66108a00235d2612"),
    ("503100000026304", "14fa5319a5f6f193"),
    ("503100000018594", "254ed06325ba2987"),
    ("503100000026306", "36b593a3c47722d9"),
    ("503100000022859", "114118fdb6c086fc"),
    ("503100000022786", "c2b82b224d6fa13d"),
    ("503100000022788", "3a7fb5187996f845"),
    ("503100000029914", "89a45b58a94f8382"),
    ("503100000004640", "a6b613adb3805eb7"),
    ("503100000004048", "61ff3a278770ed71"),
    ("503100000018598", "1c7d738023ecbeca"),
    ("503100000018600", "7ce5a2025429298c"),
    ("503100000017408", "a840adab637e7ae2"),
    ("503100000018590", "4b4fda882538df36"),
    ("503100000005344", "c48f54fa4a462b26"),
    ("503100000018610", "07a6cf53977a0703"),
    ("503100000017220", "ff17b0e8d8aa8802"),
    ("503100000017412", "1e493d96f79fed82"),
    ("503100000017315", "6c0a730dbe4b93c5"),
    ("503100000032718", "061e48186d7af964"),
    ("503100000004647", "c5449cf0606b5341"),
    ("503100000004642", "839ce457d8a5acd5"),
    ("503100000026236", "ac751e135deebfaf"),
    ("503100000026226", "617c3f2191dc870c"),
    ("503100000026220", "233f213986cb744a"),
    ("503100000026154", "b3f88581e91e54c4"),
    ("503100000026229", "e4cc422088e83e22"),
    ("503100000017410", "700c1417b4d22010"),
    ("503100000017422", "0dfbd864a2bd0a9c"),
    ("503100000026233", "02f55d73d7f684ce"),
    ("503100000017218", "e47f1da9a8a021cb"),
    ("503100000022858", "ebf150d1d5a8b349"),
    ("503100000026300", "1a8af87b224878f7"),
    ("503100000026232", "a5233719fc1b9490"),
    ("503100000022857", "23091d0f46e069ba"),
    ("503100000017424", "7f7d4a54b4e53461"),
    ("503100000029913", "9d7e64ed856abead"),
    ("503100000004646", "dff65f032565025e"),
    ("503100000018589", "36e715244dd6c30b"),
    ("503100000027892", "91bdd4f05841af11"),
    ("503100000017418", "0bd0335fea6605ce"),
    ("503100000000035", "dedac836bfa7e18c"),
    ("503100000017416", "4552a4d1ae0b1ef8"),
    ("503100000026298", "e380a464aacea54d"),
    ("503100000018599", "2b1878bb905b76e2"),
    ("503100000017502", "68ede58056d40589"),
    ("503100000018609", "6fc6021eedb6934e"),
    ("503100000027999", "293cca503be09117"),
    ("503100000018605", "d58d36e5f7d90591"),
    ("503100000004630", "5eb618bb732c58b8"),
    ("503100000018611", "cc09978993c71842"),
    ("503100000026225", "756ba37fd64ca57c"),
    ("503100000018602", "691491afe9dee4de"),
    ("503100000022856", "6b1be4e4bfeaf997"),
    ("503100000017308", "d40ecd188919e1e4"),
    ("503100000026307", "928fff4710f4a852"),
    ("503100000017407", "55240eec1027e2a4"),
    ("503100000004571", "144721cb3be83a59"),
    ("503100000018608", "466e060acf06a706"),
    ("503100000018517", "7352b320bccc02f5"),
    ("503100000026152", "144a534c3bd0b64e"),
    ("503100000026305", "af52b0ce1d56986d"),
    ("503100000017403", "58a2231e3d879d28"),
    ("503100000018607", "44f489d53c2150bf"),
    ("503100000027997", "720928ed3ba639fa"),
    ("503100000026310", "cbc4a9a7938dca5a"),
    ("503100000026228", "bddeb4baa909dda2"),
    ("503100000017045", "8a576ec406a2da7e"),
    ("503100000017304", "aee96b58beca14f0"),
    ("503100000032234", "34d7a0274b5d89d3"),
    ("503100000026222", "c95211475d502e9c"),
    ("503100000017318", "67952695acfe5890"),
    ("503100000022863", "6166aa6bb9162ca9"),
    ("503100000026309", "1c9350d5446192b9"),
    ("503100000017317", "8a1a74f87fabaca6"),
    ("503100000032719", "117775295cd0a3bf"),
    ("503100000026315", "9313ef0440694657"),
    ("503100000026234", "8e3a6eea8267f633"),
    ("503100000026157", "d4ba2a18ad2e2c50"),
    ("503100000022784", "2276436122175abf"),
    ("503100000017417", "a4c443e88de4e320"),
    ("503100000017501", "ec9ca11a65033a37"),
    ("503100000018604", "0cd4091febed1f60"),
    ("503100000025336", "232d516e01fe642e"),
    ("503100000004644", "dc823127cce39acf"),
    ("503100000026303", "45fb23a4e25ff9fa"),
    ("503100000017316", "a1ab038a862921a3"),
    ("503100000032721", "7a47577ab90239b3"),
    ("503100000018587", "d0725c1e10ecfc5a"),
    ("503100000018595", "e1d17226d443da6d"),
    ("503100000026224", "6a13e002e08d22ba"),
    ("503100000017307", "c6fc9c54c68568c3"),
    ("503100000026221", "489dd802ba20b3b7"),
    ("503100000018597", "72781ed846da1603"),
    ("503100000017221", "6c0894b9e7816bbf"),
    ("503100000026156", "6d1631f512fd64fc"),
    ("503100000032725", "dcdd350b43b553db"),
    ("503100000022785", "29e5510bb2c5648c"),
    ("503100000017319", "f3d6e11c2267ac0f"),
    ("503100000026155", "daa6a047a627719b"),
    ("503100000017320", "0622358122246356"),
    ("503100000033625", "76e7d91302dfaf6d"),
    ("503100000026301", "a5908a3061b4e9f0"),
    ("503100000026311", "62d5edd3824320e2"),
    ("503100000022787", "f8a28e902e341ee0"),
    ("503100000017314", "f793b1b3f1767d5a"),
    ("503100000028346", "c8ce36fb5f406bdb"),
];
