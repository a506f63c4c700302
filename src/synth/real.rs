//! The real building stock ([`super::Stock::Real`]): buildings drawn as Dutch and
//! French towns have them, not as the reconstruction likes them. Most have two or
//! more parts whose roof types and heights differ: flat and shed annexes, rear
//! extensions and garages below the main eave, sheds leaning against a taller wall,
//! pitched wings meeting at L, T and X junctions, flat blocks at several levels;
//! dormers, chimneys and roof boxes on a share of them.
//!
//! # Shares
//!
//! The mix is set by the share of buildings of each form (terrace units count one
//! each), not by what the reconstruction passes. The roof classes follow the 3D BAG
//! Delft tile (`b3_dak_type`, as quoted in issue 20): 52 % slanted, 30 % horizontal,
//! 18 % multiple horizontal. Most Dutch and French town buildings have two or more
//! parts (same source); here 62 % of the buildings have several wings.
//!
//! | form | share | class | wings |
//! |---|---|---|---|
//! | flat box, roof box or chimney on half | 20 % | horizontal | 1 |
//! | flat L or T at one height | 10 % | horizontal | 2 |
//! | flat block with a lower flat annex | 10 % | multiple horizontal | 2 |
//! | flat block with a tower and an annex, or two annexes | 8 % | multiple horizontal | 3 |
//! | one pitched wing (gable 50 %, hip 28 %, shed 14 %, pyramid 8 %) | 10 % | slanted | 1 |
//! | terrace unit (gable; two in three with a rear extension) | 12 % | slanted | 1-2 |
//! | gable or hip with flat extensions or garages | 6 % | slanted | 2-3 |
//! | gable or hip with sheds leaning on it | 4 % | slanted | 2-3 |
//! | pitched wings at an L or T junction | 4 % | slanted | 2 |
//! | an X junction, or an L/T junction with a flat or shed annex, or a flat and a shed annex | 6 % | slanted | 3 |
//! | flat block with sheds leaning on it | 3 % | slanted | 2-3 |
//! | gable or hip with a lower pitched wing of its own (a gabled or hipped garage or side wing, its own eave, pitch and ridge direction), a third with a flat annex too | 5 % | slanted | 2-3 |
//! | flat block with a lower gabled or hipped wing | 2 % | slanted | 2 |
//!
//! Multi-wing: 10 + 10 + 8 + 8 (two thirds of the terrace) + 6 + 4 + 4 + 6 + 3 + 5 + 2
//! = 66 %.
//! Each group takes the form furthest behind its share (with a jitter of up to two
//! buildings, so the order is not periodic), so any town of a few dozen buildings
//! already has the shares within a few buildings.
//!
//! # Heights
//!
//! The step from a main eave down to an annex's roof is 0.3-1 m for 15 % of the
//! steps, 1-2 m for 20 %, 2-4 m for 45 % (the usual rear extension or garage) and
//! 4-6 m for 20 %, clamped so no annex is lower than 2.4 m (2.2 m at a shed's low
//! eave). Annexes stand beside the wing they lean on and share only an edge with it:
//! each owns its own rectangle, and a wall stands at the step. Pitched cross wings
//! start on the main ridge line and meet the main roof in valleys; their eave is the
//! main eave or up to 2.5 m lower and their slope the main wing's, so their ridge is
//! lower.
//!
//! # Sizes
//!
//! Pitched main wings are 7-13 m wide and 2-10 m longer than wide; flat blocks up
//! to 30 x 18 m. Annexes against a long side are 2.5-5 m deep (rear extensions),
//! against an end 3-4.5 m (garages, sheds); one in three is a larger low wing (a
//! shop, workshop or hall) 4.5-10 m deep. Terrace units are 5-7.5 m wide and
//! 8.5-11 m deep, with 2.5-4.5 m deep rear extensions.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::model::{BuildingKind, DetailKind, RoofType, WingRoof};
use super::plan::{
    add_details, centred, detached, dim, draw_gap, draw_rotation, pitch_rise, uniform, Group,
    LBuilding, LDetail, LRect, LWing,
};

/// What a group of the real stock is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    FlatBox,
    FlatJoined,
    FlatStep,
    FlatLevels,
    Pitched,
    Terrace,
    PitchedAnnex,
    LeanTo,
    Junction,
    JunctionAnnex,
    FlatSheds,
    PitchedPair,
    FlatPitched,
}

/// Share of the buildings of each form, percent (sums to 100; see the module doc).
const SHARES: [(Form, f64); 13] = [
    (Form::FlatBox, 20.0),
    (Form::FlatJoined, 10.0),
    (Form::FlatStep, 10.0),
    (Form::FlatLevels, 8.0),
    (Form::Pitched, 10.0),
    (Form::Terrace, 12.0),
    (Form::PitchedAnnex, 6.0),
    (Form::LeanTo, 4.0),
    (Form::Junction, 4.0),
    (Form::JunctionAnnex, 6.0),
    (Form::FlatSheds, 3.0),
    (Form::PitchedPair, 5.0),
    (Form::FlatPitched, 2.0),
];

/// Largest jitter added to a form's deficit when picking the next group, buildings.
const PICK_JITTER: f64 = 2.0;

/// Buildings drawn so far, per form (in the order of [`SHARES`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Mix {
    drawn: [usize; SHARES.len()],
    total: usize,
}

/// The next group of the real stock.
pub(super) fn draw_group(
    rng: &mut ChaCha8Rng,
    mix: &mut Mix,
    remaining: usize,
    gaps: bool,
) -> Group {
    let i = pick(rng, mix, remaining);
    let form = SHARES[i].0;
    let mut buildings = match form {
        Form::FlatBox => vec![flat_box(rng)],
        Form::FlatJoined => vec![flat_joined(rng)],
        Form::FlatStep => vec![flat_step(rng)],
        Form::FlatLevels => vec![flat_levels(rng)],
        Form::Pitched => vec![pitched(rng)],
        Form::Terrace => {
            let n = rng.random_range(3..=5).min(remaining);
            terrace(rng, n)
        }
        Form::PitchedAnnex => vec![pitched_annexed(rng)],
        Form::LeanTo => vec![lean_to(rng)],
        Form::Junction => vec![junction(rng)],
        Form::JunctionAnnex => vec![junction_annexed(rng)],
        Form::FlatSheds => vec![flat_sheds(rng)],
        Form::PitchedPair => vec![pitched_pair(rng)],
        Form::FlatPitched => vec![flat_pitched(rng)],
    };
    mix.drawn[i] += buildings.len();
    mix.total += buildings.len();
    if gaps {
        for b in &mut buildings {
            if rng.random_bool(0.15) {
                b.gap = draw_gap(rng, b);
            }
        }
    }
    let rotation = draw_rotation(rng, form == Form::Terrace);
    Group {
        buildings,
        rotation,
    }
}

/// The form furthest behind its share (a terrace needs room for three units).
fn pick(rng: &mut ChaCha8Rng, mix: &Mix, remaining: usize) -> usize {
    let n = mix.total as f64 + 1.0;
    let mut best = (0, f64::NEG_INFINITY);
    for (i, (form, share)) in SHARES.iter().enumerate() {
        let jitter = rng.random::<f64>() * PICK_JITTER;
        if *form == Form::Terrace && remaining < 3 {
            continue;
        }
        let deficit = share / 100.0 * n - mix.drawn[i] as f64 + jitter;
        if deficit > best.1 {
            best = (i, deficit);
        }
    }
    best.0
}

/// A step from a main eave down to an annex roof, 0.3 to 6 m (see the module doc).
fn step(rng: &mut ChaCha8Rng) -> f64 {
    let r: f64 = rng.random();
    match r {
        r if r < 0.15 => dim(rng, 0.3, 1.0),
        r if r < 0.35 => dim(rng, 1.0, 2.0),
        r if r < 0.80 => dim(rng, 2.0, 4.0),
        _ => dim(rng, 4.0, 6.0),
    }
}

/// The lowest flat annex roof above the ground, m.
const ANNEX_MIN_M: f64 = 2.4;
/// The lowest eave of a shed annex above the ground, m.
const SHED_EAVE_MIN_M: f64 = 2.2;

/// A roof `step` below `top`, but not below `floor` (and at least 0.3 m below `top`).
fn below(top: f64, step: f64, floor: f64) -> f64 {
    let z = top - step;
    if z >= floor {
        z
    } else {
        (((top - 0.3).min(floor)) * 10.0).round() / 10.0
    }
}

/// A side of an axis-aligned main wing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// The long side at low y.
    Rear,
    /// The long side at high y.
    Front,
    /// The end at high x.
    East,
    /// The end at low x.
    West,
}

const SIDES: [Side; 4] = [Side::Rear, Side::Front, Side::East, Side::West];

/// Where along a wall an annex stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// Flush with one end of the wall (an L).
    Corner,
    /// Clear of both ends (a T).
    Middle,
    /// Along the whole wall.
    Full,
}

/// A rectangle against `side` of `m`: `depth` out from the wall, `span` along it at
/// `place`. A span within 0.6 m of the wall's length takes the whole wall, so no
/// sliver is left between an annex and a corner.
fn against(
    rng: &mut ChaCha8Rng,
    m: &LRect,
    side: Side,
    depth: f64,
    span: f64,
    place: Place,
) -> LRect {
    let (lo, hi) = match side {
        Side::Rear | Side::Front => (m.x0, m.x1),
        Side::East | Side::West => (m.y0, m.y1),
    };
    let wall = hi - lo;
    let (a, b) = if place == Place::Full || span > wall - 0.6 {
        (lo, hi)
    } else if place == Place::Middle {
        let a = lo + dim(rng, 0.3, wall - span - 0.3);
        (a, a + span)
    } else if rng.random_bool(0.5) {
        (lo, lo + span)
    } else {
        (hi - span, hi)
    };
    match side {
        Side::Rear => LRect {
            x0: a,
            y0: m.y0 - depth,
            x1: b,
            y1: m.y0,
        },
        Side::Front => LRect {
            x0: a,
            y0: m.y1,
            x1: b,
            y1: m.y1 + depth,
        },
        Side::East => LRect {
            x0: m.x1,
            y0: a,
            x1: m.x1 + depth,
            y1: b,
        },
        Side::West => LRect {
            x0: m.x0 - depth,
            y0: a,
            x1: m.x0,
            y1: b,
        },
    }
}

fn flat(r: LRect, h: f64) -> LWing {
    LWing::new(r, r.x1 - r.x0 >= r.y1 - r.y0, WingRoof::Flat, h, h)
}

/// A shed on `r`, against the wall on `side` of the wing it leans on: its high edge
/// (at `top`) on that wall, falling 10 to 25 degrees away from it.
fn shed(rng: &mut ChaCha8Rng, r: LRect, side: Side, top: f64) -> LWing {
    let depth = match side {
        Side::Rear | Side::Front => r.y1 - r.y0,
        Side::East | Side::West => r.x1 - r.x0,
    };
    let rise = pitch_rise(rng, depth, 10.0, 25.0);
    let eave = ((top - rise).max(SHED_EAVE_MIN_M).min(top - 0.3) * 10.0).round() / 10.0;
    // The high edge is left of the length axis: +y of an axis along +x, -x of one
    // along +y; the other two sides turn the axis round.
    let (along_x, flip) = match side {
        Side::Rear => (true, false),
        Side::Front => (true, true),
        Side::East => (false, false),
        Side::West => (false, true),
    };
    let mut w = LWing::new(r, along_x, WingRoof::Shed, eave, top);
    w.flip = flip;
    w
}

/// A gable or hip main wing along x at the origin with its eave at `eave`.
fn pitched_main(rng: &mut ChaCha8Rng, roof: WingRoof, eave: f64) -> LWing {
    let w = dim(rng, 7.0, 13.0);
    let l = w + dim(rng, 2.0, 10.0);
    let (lo, hi) = if roof == WingRoof::Hip {
        (25.0, 40.0)
    } else {
        (30.0, 50.0)
    };
    let rise = pitch_rise(rng, 0.5 * w, lo, hi);
    LWing::new(centred(l, w), true, roof, eave, eave + rise)
}

fn gable_or_hip(rng: &mut ChaCha8Rng, p_hip: f64) -> WingRoof {
    if rng.random_bool(p_hip) {
        WingRoof::Hip
    } else {
        WingRoof::Gable
    }
}

/// A flat-topped box of 1 to 2 m a side on a flat wing (with probability `p`).
fn roof_box(rng: &mut ChaCha8Rng, wing: &LWing, p: f64, out: &mut Vec<LDetail>) {
    let r = wing.r;
    if r.x1 - r.x0 < 5.0 || r.y1 - r.y0 < 5.0 || !rng.random_bool(p) {
        return;
    }
    let (a, b) = (dim(rng, 1.0, 2.0), dim(rng, 1.0, 2.0));
    let x0 = uniform(rng, r.x0 + 1.0, r.x1 - 1.0 - a);
    let y0 = uniform(rng, r.y0 + 1.0, r.y1 - 1.0 - b);
    out.push(LDetail {
        kind: DetailKind::RoofBox,
        r: LRect {
            x0,
            y0,
            x1: x0 + a,
            y1: y0 + b,
        },
        top: wing.eave + dim(rng, 0.8, 1.5),
    });
}

fn building(kind: BuildingKind, wings: Vec<LWing>, details: Vec<LDetail>) -> LBuilding {
    let roof_type = match wings.as_slice() {
        [w] => super::plan::roof_type_of(w.roof),
        ws if ws.iter().all(|w| w.roof == WingRoof::Flat) => RoofType::Flat,
        _ => RoofType::Complex,
    };
    LBuilding {
        kind,
        roof_type,
        wings,
        details,
        gap: None,
        open: None,
    }
}

/// `n` distinct sides, in random order.
fn sides(rng: &mut ChaCha8Rng, n: usize, from: &[Side]) -> Vec<Side> {
    let mut pool = from.to_vec();
    let mut out = Vec::with_capacity(n);
    while out.len() < n && !pool.is_empty() {
        out.push(pool.remove(rng.random_range(0..pool.len())));
    }
    out
}

fn flat_box(rng: &mut ChaCha8Rng) -> LBuilding {
    let (a, b) = (dim(rng, 8.0, 20.0), dim(rng, 7.0, 14.0));
    let h = if rng.random_bool(0.4) {
        dim(rng, 3.0, 6.5)
    } else {
        dim(rng, 6.5, 15.0)
    };
    let wing = flat(centred(a.max(b), a.min(b)), h);
    let mut details = Vec::new();
    roof_box(rng, &wing, 0.5, &mut details);
    add_details(rng, &wing, 0.25, 0.0, 1.0, &mut details);
    building(BuildingKind::Detached, vec![wing], details)
}

/// A flat L or T at one height.
fn flat_joined(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 10.0, 20.0), dim(rng, 7.0, 12.0));
    let h = dim(rng, 3.0, 12.0);
    let main = flat(centred(l, w), h);
    let side = sides(rng, 1, &SIDES)[0];
    let l_shape = rng.random_bool(0.6);
    let place = if l_shape {
        Place::Corner
    } else {
        Place::Middle
    };
    let wall = match side {
        Side::Rear | Side::Front => l,
        Side::East | Side::West => w,
    };
    let span = dim(rng, 5.0, (wall - 1.0).max(5.0));
    let depth = dim(rng, 4.0, 8.0);
    let r = against(rng, &main.r, side, depth, span, place);
    let mut details = Vec::new();
    roof_box(rng, &main, 0.4, &mut details);
    let kind = if l_shape {
        BuildingKind::LShape
    } else {
        BuildingKind::TShape
    };
    building(kind, vec![main, flat(r, h)], details)
}

fn any_place(rng: &mut ChaCha8Rng) -> Place {
    match rng.random_range(0..3) {
        0 => Place::Corner,
        1 => Place::Middle,
        _ => Place::Full,
    }
}

/// A flat block with a lower flat annex.
fn flat_step(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 12.0, 28.0), dim(rng, 9.0, 16.0));
    let h = dim(rng, 6.0, 15.0);
    let main = flat(centred(l, w), h);
    let side = sides(rng, 1, &SIDES)[0];
    let span = dim(rng, 4.0, l.max(w));
    let place = any_place(rng);
    let depth = dim(rng, 3.0, 10.0);
    let r = against(rng, &main.r, side, depth, span, place);
    let annex = flat(r, below(h, step(rng), ANNEX_MIN_M));
    let mut details = Vec::new();
    roof_box(rng, &main, 0.5, &mut details);
    building(BuildingKind::Block, vec![main, annex], details)
}

/// A flat block with a tower on it and a lower annex, or with two lower annexes.
fn flat_levels(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 16.0, 30.0), dim(rng, 11.0, 18.0));
    let h = dim(rng, 8.0, 16.0);
    let main = flat(centred(l, w), h);
    let mut wings = vec![main];
    let annexes = if rng.random_bool(0.5) {
        // a stair or lift tower inside the block: the higher roof owns its rectangle
        let (tl, tw) = (dim(rng, 4.0, l / 3.0), dim(rng, 4.0, w - 4.0));
        let x0 = dim(rng, -0.5 * l + 1.5, 0.5 * l - 1.5 - tl);
        let y0 = dim(rng, -0.5 * w + 1.5, 0.5 * w - 1.5 - tw);
        let r = LRect {
            x0,
            y0,
            x1: x0 + tl,
            y1: y0 + tw,
        };
        wings.push(flat(r, h + step(rng)));
        1
    } else {
        2
    };
    for side in sides(rng, annexes, &SIDES) {
        let span = dim(rng, 4.0, 0.8 * l.max(w));
        let place = any_place(rng);
        let depth = dim(rng, 3.0, 9.0);
        let r = against(rng, &main.r, side, depth, span, place);
        wings.push(flat(r, below(h, step(rng), ANNEX_MIN_M)));
    }
    let mut details = Vec::new();
    roof_box(rng, &main, 0.5, &mut details);
    building(BuildingKind::Block, wings, details)
}

fn pitched(rng: &mut ChaCha8Rng) -> LBuilding {
    let r: f64 = rng.random();
    let roof = match r {
        r if r < 0.50 => WingRoof::Gable,
        r if r < 0.78 => WingRoof::Hip,
        r if r < 0.92 => WingRoof::Shed,
        _ => WingRoof::Pyramid,
    };
    detached(rng, roof)
}

/// `n` gabled units in a row along x sharing party walls; two in three have a flat
/// (or, one in seven of those, a shed) rear extension 2 to 4 m below the eave.
fn terrace(rng: &mut ChaCha8Rng, n: usize) -> Vec<LBuilding> {
    let depth = dim(rng, 8.5, 11.0);
    let stagger = rng.random_bool(0.3);
    let eave = if rng.random_bool(0.3) {
        dim(rng, 8.0, 9.5)
    } else {
        dim(rng, 5.2, 7.0)
    };
    let widths: Vec<f64> = (0..n).map(|_| dim(rng, 5.0, 7.5)).collect();
    let total: f64 = widths.iter().sum();
    let mut x = -((0.5 * total) * 10.0).round() / 10.0;
    let mut units = Vec::with_capacity(n);
    for w in widths {
        let off = if stagger { dim(rng, -0.8, 0.8) } else { 0.0 };
        let r = LRect {
            x0: x,
            y0: -0.5 * depth + off,
            x1: x + w,
            y1: 0.5 * depth + off,
        };
        x = ((x + w) * 10.0).round() / 10.0;
        let unit_eave = eave + dim(rng, -0.3, 0.3);
        let rise = pitch_rise(rng, 0.5 * depth, 35.0, 50.0);
        let main = LWing::new(r, true, WingRoof::Gable, unit_eave, unit_eave + rise);
        let mut wings = vec![main];
        if rng.random_bool(2.0 / 3.0) {
            let place = if rng.random_bool(0.5) {
                Place::Full
            } else {
                Place::Corner
            };
            let span = dim(rng, 2.4, w - 0.6);
            let depth = dim(rng, 2.5, 4.5);
            let ext = against(rng, &r, Side::Rear, depth, span, place);
            let top = below(unit_eave, dim(rng, 2.0, 4.0), ANNEX_MIN_M);
            wings.push(if rng.random_bool(1.0 / 7.0) {
                shed(rng, ext, Side::Rear, top)
            } else {
                flat(ext, top)
            });
        }
        let mut details = Vec::new();
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        add_details(rng, &main, 0.4, 0.45, side, &mut details);
        units.push(building(BuildingKind::Terrace, wings, details));
    }
    units
}

/// Flat annexes (1 or 2) or sheds against the free sides of `main`, each its own
/// step below the main eave.
fn annexes(
    rng: &mut ChaCha8Rng,
    main: &LWing,
    roofs: &[WingRoof],
    free: &[Side],
    out: &mut Vec<LWing>,
) {
    let chosen = sides(rng, roofs.len(), free);
    for (roof, side) in roofs.iter().zip(chosen) {
        let (l, w) = (main.r.x1 - main.r.x0, main.r.y1 - main.r.y0);
        // a rear extension along a long side, a garage or shed against an end; one
        // in three is a larger low wing (a shop, workshop or hall) up to 10 m deep
        let large = rng.random_bool(1.0 / 3.0);
        let (depth, span) = match (side, large) {
            (Side::Rear | Side::Front, false) => (dim(rng, 2.5, 5.0), dim(rng, 3.0, l)),
            (Side::East | Side::West, false) => (dim(rng, 3.0, 4.5), dim(rng, 4.0, w)),
            (Side::Rear | Side::Front, true) => (dim(rng, 5.0, 10.0), dim(rng, 6.0, l)),
            (Side::East | Side::West, true) => (dim(rng, 4.5, 10.0), dim(rng, 6.0, w)),
        };
        let place = any_place(rng);
        let r = against(rng, &main.r, side, depth, span, place);
        let top = below(main.eave, step(rng), ANNEX_MIN_M);
        out.push(match roof {
            WingRoof::Shed => shed(rng, r, side, top),
            _ => flat(r, top),
        });
    }
}

/// A gable or hip with one or two flat extensions or garages.
fn pitched_annexed(rng: &mut ChaCha8Rng) -> LBuilding {
    let roof = gable_or_hip(rng, 0.4);
    let eave = dim(rng, 2.8, 9.0);
    let main = pitched_main(rng, roof, eave);
    let n = if rng.random_bool(0.75) { 1 } else { 2 };
    let mut wings = vec![main];
    annexes(rng, &main, &vec![WingRoof::Flat; n], &SIDES, &mut wings);
    let mut details = Vec::new();
    add_details(rng, &main, 0.45, 0.35, 1.0, &mut details);
    building(BuildingKind::Annexed, wings, details)
}

/// A gable or hip with one or two sheds leaning on its walls.
fn lean_to(rng: &mut ChaCha8Rng) -> LBuilding {
    let roof = gable_or_hip(rng, 0.45);
    let eave = dim(rng, 2.8, 9.0);
    let main = pitched_main(rng, roof, eave);
    let n = if rng.random_bool(0.7) { 1 } else { 2 };
    let mut wings = vec![main];
    annexes(rng, &main, &vec![WingRoof::Shed; n], &SIDES, &mut wings);
    let mut details = Vec::new();
    add_details(rng, &main, 0.45, 0.35, 1.0, &mut details);
    building(BuildingKind::Annexed, wings, details)
}

/// A pitched cross wing on `side` (front or rear) of `main`, over `x0..x1`: from the
/// main ridge line to `reach` beyond the wall (further for a hip, whose length must
/// be at least its width), with the main slope and an eave at the main eave or lower.
fn cross_wing(
    rng: &mut ChaCha8Rng,
    main: &LWing,
    side: Side,
    roof: WingRoof,
    (x0, x1): (f64, f64),
) -> LWing {
    let reach = dim(rng, 3.0, 8.0);
    let reach = if roof == WingRoof::Hip {
        reach.max(((x1 - x0 - 0.5 * (main.r.y1 - main.r.y0)) * 10.0).ceil() / 10.0)
    } else {
        reach
    };
    let (y0, y1) = match side {
        Side::Rear => (main.r.y0 - reach, 0.0),
        _ => (0.0, main.r.y1 + reach),
    };
    let slope = (main.ridge - main.eave) / main.halves().1;
    let eave = if rng.random_bool(0.4) {
        main.eave
    } else {
        below(main.eave, dim(rng, 0.3, 2.5), ANNEX_MIN_M + 0.4)
    };
    let r = LRect { x0, y0, x1, y1 };
    LWing::new(r, false, roof, eave, eave + slope * 0.5 * (x1 - x0))
}

/// A cross wing's width on `main`, 5 m to 0.5 m less than the main wing's.
fn cross_width(rng: &mut ChaCha8Rng, main: &LWing) -> f64 {
    dim(rng, 5.0, main.r.y1 - main.r.y0 - 0.5)
}

/// Where a cross wing `width` wide stands along the main wing: flush with an end
/// (an L) or at least 1 m clear of both (a T).
fn cross_span(rng: &mut ChaCha8Rng, main: &LWing, width: f64, l_shape: bool) -> (f64, f64) {
    let (x0, x1) = (main.r.x0, main.r.x1);
    if l_shape {
        if rng.random_bool(0.5) {
            (x0, x0 + width)
        } else {
            (x1 - width, x1)
        }
    } else {
        let a = x0 + 1.0 + dim(rng, 0.0, (x1 - x0 - width - 2.0).max(0.0));
        (a, a + width)
    }
}

/// The cross wing's roof: a gable main mostly takes a hip cross wing (the mixed
/// junctions of issue 20), a hip main a gable or a hip.
fn cross_roof(rng: &mut ChaCha8Rng, main: WingRoof) -> WingRoof {
    let p_hip = if main == WingRoof::Hip { 0.5 } else { 0.6 };
    gable_or_hip(rng, p_hip)
}

/// A main wing and one pitched cross wing on its front at an L or T, and the sides
/// the cross wing leaves free.
fn l_or_t(rng: &mut ChaCha8Rng) -> (LWing, LWing, bool, Vec<Side>) {
    let roof = gable_or_hip(rng, 0.5);
    let eave = dim(rng, 3.0, 7.5);
    let main = pitched_main(rng, roof, eave);
    let width = cross_width(rng, &main);
    let l_shape = rng.random_bool(0.5);
    let span = cross_span(rng, &main, width, l_shape);
    let cross_type = cross_roof(rng, roof);
    let cross = cross_wing(rng, &main, Side::Front, cross_type, span);
    let mut free = vec![Side::Rear];
    if span.0 > main.r.x0 {
        free.push(Side::West);
    }
    if span.1 < main.r.x1 {
        free.push(Side::East);
    }
    (main, cross, l_shape, free)
}

fn junction(rng: &mut ChaCha8Rng) -> LBuilding {
    let (main, cross, l_shape, _) = l_or_t(rng);
    let mut details = Vec::new();
    // dormers on the slope away from the cross wing, clear of the valleys
    add_details(rng, &main, 0.45, 0.3, -1.0, &mut details);
    let kind = if l_shape {
        BuildingKind::LShape
    } else {
        BuildingKind::TShape
    };
    building(kind, vec![main, cross], details)
}

/// Three wings: an X junction; an L or T junction with a flat or a shed annex; or a
/// main with a flat and a shed annex.
fn junction_annexed(rng: &mut ChaCha8Rng) -> LBuilding {
    let mut details = Vec::new();
    match rng.random_range(0..4) {
        0 => {
            let roof = gable_or_hip(rng, 0.5);
            let eave = dim(rng, 3.0, 7.5);
            let main = pitched_main(rng, roof, eave);
            let width = cross_width(rng, &main);
            let span = cross_span(rng, &main, width, false);
            let front_type = cross_roof(rng, roof);
            let front = cross_wing(rng, &main, Side::Front, front_type, span);
            // the rear wing in line with the front one (a cross) or along from it
            let span = if rng.random_bool(0.5) {
                span
            } else {
                let width = cross_width(rng, &main);
                cross_span(rng, &main, width, false)
            };
            let rear_type = cross_roof(rng, roof);
            let rear = cross_wing(rng, &main, Side::Rear, rear_type, span);
            add_details(rng, &main, 0.45, 0.0, 1.0, &mut details);
            building(BuildingKind::XShape, vec![main, front, rear], details)
        }
        k @ (1 | 2) => {
            let (main, cross, l_shape, free) = l_or_t(rng);
            let mut wings = vec![main, cross];
            let roof = if k == 1 {
                WingRoof::Flat
            } else {
                WingRoof::Shed
            };
            annexes(rng, &main, &[roof], &free, &mut wings);
            add_details(rng, &main, 0.45, 0.3, -1.0, &mut details);
            let kind = if l_shape {
                BuildingKind::LShape
            } else {
                BuildingKind::TShape
            };
            building(kind, wings, details)
        }
        _ => {
            let roof = gable_or_hip(rng, 0.5);
            let eave = dim(rng, 3.5, 9.0);
            let main = pitched_main(rng, roof, eave);
            let mut wings = vec![main];
            annexes(
                rng,
                &main,
                &[WingRoof::Flat, WingRoof::Shed],
                &SIDES,
                &mut wings,
            );
            add_details(rng, &main, 0.45, 0.35, 1.0, &mut details);
            building(BuildingKind::Annexed, wings, details)
        }
    }
}

/// A flat block with one or two sheds leaning on its walls.
fn flat_sheds(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 9.0, 18.0), dim(rng, 7.0, 12.0));
    let main = flat(centred(l, w), dim(rng, 3.5, 9.0));
    let n = if rng.random_bool(0.6) { 1 } else { 2 };
    let mut wings = vec![main];
    annexes(rng, &main, &vec![WingRoof::Shed; n], &SIDES, &mut wings);
    let mut details = Vec::new();
    roof_box(rng, &main, 0.4, &mut details);
    building(BuildingKind::Annexed, wings, details)
}

/// A gabled, hipped or (one in ten) pyramid wing on `side` of `main`, standing on its
/// own rectangle with its own eave a step below `main.eave`, its own pitch (25 to 45
/// degrees) and its ridge along or across the wall: a garage or side wing built
/// apart from the main roof, as most are.
fn pitched_annex(rng: &mut ChaCha8Rng, main: &LWing, side: Side) -> LWing {
    let (l, w) = (main.r.x1 - main.r.x0, main.r.y1 - main.r.y0);
    let wall = match side {
        Side::Rear | Side::Front => l,
        Side::East | Side::West => w,
    };
    let depth = dim(rng, 3.5, 8.0);
    let span = dim(rng, 3.5, wall.max(3.5));
    let place = any_place(rng);
    let r = against(rng, &main.r, side, depth, span, place);
    let (rx, ry) = (r.x1 - r.x0, r.y1 - r.y0);
    let roof = match rng.random_range(0..10) {
        0..=4 => WingRoof::Gable,
        5..=8 => WingRoof::Hip,
        _ => WingRoof::Pyramid,
    };
    // a hip's ridge runs along its longer side; a gable's either way (a gable end
    // against the wall, or eaves along it)
    let along_x = match roof {
        WingRoof::Gable => rng.random_bool(0.5),
        _ => rx >= ry,
    };
    let half = 0.5 * if along_x { ry } else { rx };
    let eave = below(main.eave, step(rng), ANNEX_MIN_M);
    let rise = pitch_rise(rng, half, 25.0, 45.0);
    LWing::new(r, along_x, roof, eave, eave + rise)
}

/// A gable or hip with a lower pitched wing of its own; a third also have a flat
/// annex on another side.
fn pitched_pair(rng: &mut ChaCha8Rng) -> LBuilding {
    let roof = gable_or_hip(rng, 0.45);
    let eave = dim(rng, 3.5, 9.0);
    let main = pitched_main(rng, roof, eave);
    let chosen = sides(rng, 2, &SIDES);
    let mut wings = vec![main, pitched_annex(rng, &main, chosen[0])];
    if rng.random_bool(1.0 / 3.0) {
        annexes(rng, &main, &[WingRoof::Flat], &chosen[1..], &mut wings);
    }
    let mut details = Vec::new();
    add_details(rng, &main, 0.4, 0.35, 1.0, &mut details);
    building(BuildingKind::Annexed, wings, details)
}

/// A flat block with a lower gabled or hipped wing against it.
fn flat_pitched(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 10.0, 22.0), dim(rng, 8.0, 14.0));
    let main = flat(centred(l, w), dim(rng, 6.0, 12.0));
    let side = sides(rng, 1, &SIDES)[0];
    let wings = vec![main, pitched_annex(rng, &main, side)];
    let mut details = Vec::new();
    roof_box(rng, &main, 0.4, &mut details);
    building(BuildingKind::Annexed, wings, details)
}
