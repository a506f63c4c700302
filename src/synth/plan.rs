//! The town plan: building groups drawn in their own frame, laid out in lots along a
//! street grid, and turned into world-coordinate [`SynthBuilding`]s and trees.
//!
//! A group is what stands on one lot: one building, or a terrace of 3 to 5 units.
//! Groups are drawn from one seeded stream in order, so the plan is the same for a
//! seed whatever else happens; the legacy stock's here, the real stock's in `real`. Wing rectangles are axis-aligned in the group frame
//! with sides on a 0.1 m grid; the group is rotated as a whole. Lots sit in rows
//! along east-west streets, with a cross street about every 100 m.

use std::ops::Range;

use geo::{Coord, LineString, MultiPolygon, Orient, Polygon};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::{
    BuildingKind, Detail, DetailKind, Gap, OrientedRect, RoofType, SynthBuilding, Tree, Wing,
    WingRoof,
};
use super::real;
use super::terrain::Terrain;
use super::{Stock, TownParams};

/// Ground is sampled this far around the buildings of a lot, metres.
pub(crate) const GROUND_MARGIN_M: f64 = 3.0;
/// Street width between rows of lots (beyond the ground margins), metres.
const STREET_M: f64 = 8.0;
/// A cross street after about this much row length, metres.
const BLOCK_LENGTH_M: f64 = 100.0;
/// No group is deeper than this once rotated (it is laid axis-aligned instead).
const MAX_GROUP_DEPTH_M: f64 = 36.0;
/// Share of the drawn courtyard blocks whose yard the footprint does not cut out
/// ([`BuildingKind::OpenYard`]): about 2.5% of the groups after the schedule.
const OPEN_YARD_SHARE: f64 = 0.5;
/// Random stream (of the town seed) that decides which courtyards are open yards,
/// apart from the plan's stream so the rest of the town does not change with it.
const OPEN_YARD_STREAM: u64 = 1 << 48;

/// What stands on one lot, with its sampling region.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Lot {
    /// Position in the plan; also the random stream the lot's points come from.
    pub index: usize,
    /// `[xmin, ymin, xmax, ymax]` sampled for points: the buildings' bounding box
    /// plus [`GROUND_MARGIN_M`]. Regions of different lots do not overlap.
    pub region: [f64; 4],
    /// Indices into [`TownPlan::buildings`].
    pub buildings: Range<usize>,
    pub trees: Vec<Tree>,
}

/// Everything about a town except its points.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TownPlan {
    pub params: TownParams,
    pub terrain: Terrain,
    pub buildings: Vec<SynthBuilding>,
    pub lots: Vec<Lot>,
    /// Union of the lot regions (the whole town when empty: a small square at the origin).
    pub extent: [f64; 4],
}

/// Draws and lays out the town for already sanitized parameters.
pub(crate) fn plan_town(p: &TownParams) -> TownPlan {
    let terrain = Terrain {
        kind: p.terrain,
        origin: p.origin,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let mut groups = Vec::new();
    let mut count = 0;
    let mut mix = real::Mix::default();
    while count < p.buildings {
        let g = match p.stock {
            Stock::Legacy => {
                let yard = open_yard_form(p.seed, groups.len());
                draw_group(&mut rng, groups.len(), p.buildings - count, p.gaps, yard)
            }
            Stock::Real => real::draw_group(&mut rng, &mut mix, p.buildings - count, p.gaps),
        };
        count += g.buildings.len();
        groups.push(g);
    }

    let row_target = (p.buildings as f64 * 450.0).sqrt().max(60.0);
    let mut placed: Vec<(Group, [f64; 2])> = Vec::with_capacity(groups.len());
    let mut row: Vec<(Group, f64, [f64; 4])> = Vec::new();
    let (mut x, mut block_start, mut y) = (0.0, 0.0, 0.0);
    let flush = |row: &mut Vec<(Group, f64, [f64; 4])>, y: &mut f64, out: &mut Vec<_>| {
        let depth = row.iter().map(|r| r.2[3] - r.2[1]).fold(0.0, f64::max);
        let mid = *y + GROUND_MARGIN_M + 0.5 * depth;
        for (g, x0, b) in row.drain(..) {
            // anchor so that the group's box starts at x0 and is centred on the row
            let anchor = [x0 - b[0], mid - 0.5 * (b[1] + b[3])];
            out.push((g, anchor));
        }
        *y += depth + 2.0 * GROUND_MARGIN_M + STREET_M;
    };
    for mut g in groups {
        let mut b = g.rotated_bbox();
        if b[3] - b[1] > MAX_GROUP_DEPTH_M {
            g.rotation = 0.0;
            b = g.rotated_bbox();
        }
        let w = b[2] - b[0];
        if !row.is_empty() && x + w + 2.0 * GROUND_MARGIN_M > row_target {
            flush(&mut row, &mut y, &mut placed);
            x = 0.0;
            block_start = 0.0;
        }
        row.push((g, x + GROUND_MARGIN_M, b));
        x += w + 2.0 * GROUND_MARGIN_M;
        if x - block_start > BLOCK_LENGTH_M {
            x += STREET_M;
            block_start = x;
        }
    }
    if !row.is_empty() {
        flush(&mut row, &mut y, &mut placed);
    }

    let mut buildings = Vec::with_capacity(p.buildings);
    let mut lots = Vec::with_capacity(placed.len());
    for (index, (g, anchor)) in placed.into_iter().enumerate() {
        let world = [p.origin.0 + anchor[0], p.origin.1 + anchor[1]];
        let first = buildings.len();
        for lb in &g.buildings {
            let reference = format!("synth-{:06}", buildings.len());
            buildings.push(realize(lb, reference, world, g.rotation, &terrain));
        }
        let range = first..buildings.len();
        let bbox = crate::geom::union_bbox(buildings[range.clone()].iter().map(|b| b.bbox()));
        let region = [
            bbox[0] - GROUND_MARGIN_M,
            bbox[1] - GROUND_MARGIN_M,
            bbox[2] + GROUND_MARGIN_M,
            bbox[3] + GROUND_MARGIN_M,
        ];
        let trees = if p.trees {
            draw_trees(&mut rng, &buildings[range.clone()], &terrain)
        } else {
            Vec::new()
        };
        lots.push(Lot {
            index,
            region,
            buildings: range,
            trees,
        });
    }
    let extent = if lots.is_empty() {
        [p.origin.0, p.origin.1, p.origin.0 + 10.0, p.origin.1 + 10.0]
    } else {
        crate::geom::union_bbox(lots.iter().map(|l| l.region))
    };
    TownPlan {
        params: p.clone(),
        terrain,
        buildings,
        lots,
        extent,
    }
}

/// An axis-aligned rectangle in the group frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LRect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl LRect {
    fn centre(&self) -> [f64; 2] {
        [0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1)]
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LWing {
    pub r: LRect,
    /// Ridge (length axis) along the group's x axis, else along y.
    pub along_x: bool,
    /// The length axis points down the group's x (or y) axis instead of up it: a
    /// shed's high edge (left of the axis) then lies on the other long side.
    pub flip: bool,
    pub roof: WingRoof,
    /// Heights above the building's ground.
    pub eave: f64,
    pub ridge: f64,
}

impl LWing {
    pub(super) fn new(r: LRect, along_x: bool, roof: WingRoof, eave: f64, ridge: f64) -> Self {
        LWing {
            r,
            along_x,
            flip: false,
            roof,
            eave,
            ridge,
        }
    }

    /// Half extents along and across the ridge.
    pub(super) fn halves(&self) -> (f64, f64) {
        let (hx, hy) = (0.5 * (self.r.x1 - self.r.x0), 0.5 * (self.r.y1 - self.r.y0));
        if self.along_x {
            (hx, hy)
        } else {
            (hy, hx)
        }
    }

    /// The group-frame rectangle covering `s0..s1` along and `t0..t1` across the
    /// ridge (`t` positive to the left of the ridge direction).
    fn sub_rect(&self, s0: f64, s1: f64, t0: f64, t1: f64) -> LRect {
        let [cx, cy] = self.r.centre();
        if self.along_x {
            LRect {
                x0: cx + s0,
                y0: cy + t0,
                x1: cx + s1,
                y1: cy + t1,
            }
        } else {
            LRect {
                x0: cx - t1,
                y0: cy + s0,
                x1: cx - t0,
                y1: cy + s1,
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct LDetail {
    pub kind: DetailKind,
    pub r: LRect,
    pub top: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct LBuilding {
    pub kind: BuildingKind,
    pub roof_type: RoofType,
    pub wings: Vec<LWing>,
    pub details: Vec<LDetail>,
    pub gap: Option<([f64; 2], f64)>,
    /// The open part of the footprint (the footprint is then the wings' bounding box).
    pub open: Option<LRect>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Group {
    pub buildings: Vec<LBuilding>,
    /// Counter-clockwise, radians.
    pub rotation: f64,
}

impl Group {
    /// Bounding box of the rotated group around its own origin.
    fn rotated_bbox(&self) -> [f64; 4] {
        let (s, c) = self.rotation.sin_cos();
        crate::geom::union_bbox(self.buildings.iter().flat_map(|b| &b.wings).map(|w| {
            let r = w.r;
            crate::geom::union_bbox(
                [[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]].map(|[x, y]| {
                    let p = [c * x - s * y, s * x + c * y];
                    [p[0], p[1], p[0], p[1]]
                }),
            )
        }))
    }
}

/// A dimension in `lo..hi` on the 0.1 m grid.
pub(super) fn dim(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let v = if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    };
    (v * 10.0).round() / 10.0
}

pub(super) fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

pub(super) fn pitch_rise(rng: &mut ChaCha8Rng, half_width: f64, lo_deg: f64, hi_deg: f64) -> f64 {
    half_width * uniform(rng, lo_deg, hi_deg).to_radians().tan()
}

pub(super) fn centred(l: f64, w: f64) -> LRect {
    LRect {
        x0: -0.5 * l,
        y0: -0.5 * w,
        x1: 0.5 * l,
        y1: 0.5 * w,
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum GroupKind {
    Detached(WingRoof),
    Cross(BuildingKind),
    Block,
    Courtyard,
    Terrace,
}

/// The first groups of every town run through all kinds, so a dozen buildings
/// already show each roof type and shape.
const SCHEDULE: [GroupKind; 12] = [
    GroupKind::Detached(WingRoof::Gable),
    GroupKind::Terrace,
    GroupKind::Cross(BuildingKind::LShape),
    GroupKind::Detached(WingRoof::Hip),
    GroupKind::Block,
    GroupKind::Detached(WingRoof::Pyramid),
    GroupKind::Courtyard,
    GroupKind::Detached(WingRoof::Shed),
    GroupKind::Cross(BuildingKind::TShape),
    GroupKind::Detached(WingRoof::Flat),
    GroupKind::Cross(BuildingKind::UShape),
    GroupKind::Terrace,
];

/// How a courtyard block drawn as group `index` leaves its yard open, if it does.
#[derive(Debug, Clone, Copy, PartialEq)]
enum YardForm {
    /// A yard enclosed by four wings.
    Closed,
    /// Three wings: the yard opens to one side, a passage to the street.
    Passage,
}

/// Whether group `index` (were it a courtyard block) is an open yard, from its own
/// stream; the scheduled courtyard keeps its hole.
fn open_yard_form(seed: u64, index: usize) -> Option<YardForm> {
    if index < SCHEDULE.len() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(OPEN_YARD_STREAM + index as u64);
    if !rng.random_bool(OPEN_YARD_SHARE) {
        return None;
    }
    Some(if rng.random_bool(0.5) {
        YardForm::Closed
    } else {
        YardForm::Passage
    })
}

fn draw_group(
    rng: &mut ChaCha8Rng,
    index: usize,
    remaining: usize,
    gaps: bool,
    yard: Option<YardForm>,
) -> Group {
    let kind = match SCHEDULE.get(index) {
        Some(k) => *k,
        None => {
            let r: f64 = rng.random();
            match r {
                r if r < 0.12 => GroupKind::Detached(WingRoof::Flat),
                r if r < 0.17 => GroupKind::Detached(WingRoof::Shed),
                r if r < 0.32 => GroupKind::Detached(WingRoof::Gable),
                r if r < 0.40 => GroupKind::Detached(WingRoof::Hip),
                r if r < 0.45 => GroupKind::Detached(WingRoof::Pyramid),
                r if r < 0.54 => GroupKind::Cross(BuildingKind::LShape),
                r if r < 0.60 => GroupKind::Cross(BuildingKind::TShape),
                r if r < 0.65 => GroupKind::Cross(BuildingKind::UShape),
                r if r < 0.77 => GroupKind::Block,
                r if r < 0.82 => GroupKind::Courtyard,
                _ => GroupKind::Terrace,
            }
        }
    };
    let kind = match kind {
        GroupKind::Terrace if remaining < 3 => GroupKind::Detached(WingRoof::Gable),
        k => k,
    };
    let mut buildings = match kind {
        GroupKind::Detached(roof) => vec![detached(rng, roof)],
        GroupKind::Cross(k) => vec![cross_gabled(rng, k)],
        GroupKind::Block => vec![block(rng)],
        GroupKind::Courtyard => vec![courtyard(rng, yard)],
        GroupKind::Terrace => {
            let n = rng.random_range(3..=5).min(remaining);
            terrace(rng, n)
        }
    };
    if gaps {
        for b in &mut buildings {
            if rng.random_bool(0.15) {
                b.gap = draw_gap(rng, b);
            }
        }
    }
    let rotation = draw_rotation(rng, matches!(kind, GroupKind::Terrace));
    Group {
        buildings,
        rotation,
    }
}

/// A group's rotation: a terrace lies straight or up to 20 degrees off; anything
/// else on the grid (either way) or up to 35 degrees off.
pub(super) fn draw_rotation(rng: &mut ChaCha8Rng, terrace: bool) -> f64 {
    if terrace {
        if rng.random_bool(0.5) {
            0.0
        } else {
            uniform(rng, -20.0, 20.0).to_radians()
        }
    } else if rng.random_bool(0.5) {
        if rng.random_bool(0.5) {
            0.0
        } else {
            std::f64::consts::FRAC_PI_2
        }
    } else {
        uniform(rng, -35.0, 35.0).to_radians()
    }
}

pub(super) fn roof_type_of(roof: WingRoof) -> RoofType {
    match roof {
        WingRoof::Flat => RoofType::Flat,
        WingRoof::Shed => RoofType::Shed,
        WingRoof::Gable => RoofType::Gable,
        WingRoof::Hip => RoofType::Hip,
        WingRoof::Pyramid => RoofType::Pyramid,
    }
}

pub(super) fn detached(rng: &mut ChaCha8Rng, roof: WingRoof) -> LBuilding {
    let wing = match roof {
        WingRoof::Flat => {
            let (l, w) = (dim(rng, 8.0, 16.0), dim(rng, 7.0, 12.0));
            let h = dim(rng, 3.0, 9.0);
            LWing::new(centred(l.max(w), l.min(w)), true, roof, h, h)
        }
        WingRoof::Shed => {
            let (l, w) = (dim(rng, 7.0, 13.0), dim(rng, 5.0, 7.0));
            let eave = dim(rng, 2.8, 4.5);
            LWing::new(centred(l, w), true, roof, eave, eave + dim(rng, 0.8, 2.5))
        }
        WingRoof::Gable => {
            let w = dim(rng, 6.5, 10.0);
            let l = w + dim(rng, 1.0, 7.0);
            let eave = dim(rng, 2.8, 6.0);
            let rise = pitch_rise(rng, 0.5 * w, 30.0, 50.0);
            LWing::new(centred(l, w), true, roof, eave, eave + rise)
        }
        WingRoof::Hip => {
            let w = dim(rng, 7.0, 10.0);
            let l = w + dim(rng, 2.0, 7.0);
            let eave = dim(rng, 2.8, 6.0);
            let rise = pitch_rise(rng, 0.5 * w, 25.0, 40.0);
            LWing::new(centred(l, w), true, roof, eave, eave + rise)
        }
        WingRoof::Pyramid => {
            let s = dim(rng, 7.0, 11.0);
            let eave = dim(rng, 2.8, 6.0);
            let rise = pitch_rise(rng, 0.5 * s, 25.0, 40.0);
            LWing::new(centred(s, s), true, roof, eave, eave + rise)
        }
    };
    let mut details = Vec::new();
    add_details(rng, &wing, 0.5, 0.35, 1.0, &mut details);
    LBuilding {
        kind: BuildingKind::Detached,
        roof_type: roof_type_of(roof),
        wings: vec![wing],
        details,
        gap: None,
        open: None,
    }
}

/// L, T and U shapes: a main wing along x with cross-gabled wings along y.
fn cross_gabled(rng: &mut ChaCha8Rng, kind: BuildingKind) -> LBuilding {
    let w1 = dim(rng, 7.0, 9.5);
    let l1 = match kind {
        BuildingKind::UShape => dim(rng, 15.0, 21.0),
        _ => dim(rng, 11.0, 18.0),
    };
    let eave = dim(rng, 2.8, 5.5);
    let pitch = uniform(rng, 30.0, 48.0).to_radians().tan();
    let main_roof = if rng.random_bool(0.3) {
        WingRoof::Hip
    } else {
        WingRoof::Gable
    };
    let main = LWing::new(
        centred(l1, w1),
        true,
        main_roof,
        eave,
        eave + 0.5 * w1 * pitch,
    );
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let w2 = dim(rng, 5.5, w1 - 0.5);
    let reach = 0.5 * w1 + dim(rng, 4.0, 8.0);
    // Cross wings start on the main ridge line, where the main roof hides their ends.
    let (y0, y1) = if side > 0.0 {
        (0.0, reach)
    } else {
        (-reach, 0.0)
    };
    let cross = |x0: f64| {
        LWing::new(
            LRect {
                x0,
                y0,
                x1: x0 + w2,
                y1,
            },
            false,
            WingRoof::Gable,
            eave,
            eave + 0.5 * w2 * pitch,
        )
    };
    let mut wings = vec![main];
    match kind {
        BuildingKind::TShape => {
            let room = 0.5 * l1 - 0.5 * w2 - 1.0;
            let offset = dim(rng, -room, room);
            wings.push(cross(offset - 0.5 * w2));
        }
        BuildingKind::UShape => {
            wings.push(cross(-0.5 * l1));
            wings.push(cross(0.5 * l1 - w2));
        }
        _ => {
            if rng.random_bool(0.5) {
                wings.push(cross(0.5 * l1 - w2));
            } else {
                wings.push(cross(-0.5 * l1));
            }
        }
    }
    let mut details = Vec::new();
    // dormers go on the slope away from the cross wings, clear of the valleys
    add_details(rng, &main, 0.5, 0.3, -side, &mut details);
    LBuilding {
        kind,
        roof_type: RoofType::Complex,
        wings,
        details,
        gap: None,
        open: None,
    }
}

/// A flat block with a higher tower and/or a lower annex.
fn block(rng: &mut ChaCha8Rng) -> LBuilding {
    let (l, w) = (dim(rng, 18.0, 34.0), dim(rng, 12.0, 20.0));
    let h = dim(rng, 8.0, 16.0);
    let base = centred(l, w);
    let mut wings = vec![LWing::new(base, true, WingRoof::Flat, h, h)];
    let tower = rng.random_bool(0.5);
    let annex = !tower || rng.random_bool(0.5);
    if tower {
        let (tl, tw) = (dim(rng, 5.0, l / 3.0), dim(rng, 5.0, w - 4.0));
        let x0 = dim(rng, -0.5 * l + 1.5, 0.5 * l - 1.5 - tl);
        let y0 = dim(rng, -0.5 * w + 1.5, 0.5 * w - 1.5 - tw);
        let th = h + dim(rng, 3.0, 8.0);
        let r = LRect {
            x0,
            y0,
            x1: x0 + tl,
            y1: y0 + tw,
        };
        wings.push(LWing::new(r, true, WingRoof::Flat, th, th));
    }
    if annex {
        let al = dim(rng, 6.0, 0.7 * l);
        let depth = dim(rng, 4.0, 8.0);
        let x0 = dim(rng, -0.5 * l, 0.5 * l - al);
        let ah = dim(rng, 3.5, h - 2.5);
        // the annex reaches 1 m under the main block, whose higher roof hides it there
        let (y0, y1) = if rng.random_bool(0.5) {
            (0.5 * w - 1.0, 0.5 * w + depth)
        } else {
            (-0.5 * w - depth, -0.5 * w + 1.0)
        };
        let r = LRect {
            x0,
            y0,
            x1: x0 + al,
            y1,
        };
        wings.push(LWing::new(r, true, WingRoof::Flat, ah, ah));
    }
    let mut details = Vec::new();
    add_details(rng, &wings[0], 0.3, 0.0, 1.0, &mut details);
    LBuilding {
        kind: BuildingKind::Block,
        roof_type: RoofType::Flat,
        wings,
        details,
        gap: None,
        open: None,
    }
}

/// Four flat wings around a courtyard, at one height or at several; with a `yard`
/// form, the footprint is the whole rectangle and the yard (with the passage, three
/// wings only) is open ground.
fn courtyard(rng: &mut ChaCha8Rng, yard: Option<YardForm>) -> LBuilding {
    let (sx, sy) = (dim(rng, 22.0, 32.0), dim(rng, 22.0, 30.0));
    let d = dim(rng, 7.0, 9.5);
    let h = dim(rng, 9.0, 15.0);
    let varied = rng.random_bool(0.5);
    let (hx, hy) = (0.5 * sx, 0.5 * sy);
    let rects = [
        LRect {
            x0: -hx,
            y0: -hy,
            x1: hx,
            y1: -hy + d,
        },
        LRect {
            x0: -hx,
            y0: hy - d,
            x1: hx,
            y1: hy,
        },
        LRect {
            x0: -hx,
            y0: -hy + d,
            x1: -hx + d,
            y1: hy - d,
        },
        LRect {
            x0: hx - d,
            y0: -hy + d,
            x1: hx,
            y1: hy - d,
        },
    ];
    // Every wing height is drawn whatever the form, so the stream stays the same.
    let mut wings: Vec<LWing> = rects
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let wh = if varied { h + dim(rng, -2.0, 3.0) } else { h };
            LWing::new(*r, i < 2, WingRoof::Flat, wh, wh)
        })
        .collect();
    let open = match yard {
        None => None,
        Some(YardForm::Closed) => Some(LRect {
            x0: -hx + d,
            y0: -hy + d,
            x1: hx - d,
            y1: hy - d,
        }),
        Some(YardForm::Passage) => {
            // The north wing goes; the side wings reach the north edge instead.
            wings.remove(1);
            for w in wings.iter_mut().skip(1) {
                w.r.y1 = hy;
            }
            Some(LRect {
                x0: -hx + d,
                y0: -hy + d,
                x1: hx - d,
                y1: hy,
            })
        }
    };
    LBuilding {
        kind: if open.is_some() {
            BuildingKind::OpenYard
        } else {
            BuildingKind::Courtyard
        },
        roof_type: RoofType::Flat,
        wings,
        details: Vec::new(),
        gap: None,
        open,
    }
}

/// `n` units in a row along x sharing party walls, each its own building and height.
fn terrace(rng: &mut ChaCha8Rng, n: usize) -> Vec<LBuilding> {
    let depth = dim(rng, 8.5, 11.0);
    let flat = rng.random_bool(0.25);
    let stagger = rng.random_bool(0.3);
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
        let wing = if flat {
            let h = dim(rng, 5.5, 9.0);
            LWing::new(r, true, WingRoof::Flat, h, h)
        } else {
            let eave = dim(rng, 5.0, 7.5);
            let rise = pitch_rise(rng, 0.5 * depth, 35.0, 50.0);
            LWing::new(r, true, WingRoof::Gable, eave, eave + rise)
        };
        let mut details = Vec::new();
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        add_details(rng, &wing, 0.5, 0.3, side, &mut details);
        units.push(LBuilding {
            kind: BuildingKind::Terrace,
            roof_type: roof_type_of(wing.roof),
            wings: vec![wing],
            details,
            gap: None,
            open: None,
        });
    }
    units
}

/// A chimney (with probability `p_chimney`) near the ridge and a box dormer (with
/// probability `p_dormer`, gable wings only) on the slope on side `side` (+1: left
/// of the ridge direction).
pub(super) fn add_details(
    rng: &mut ChaCha8Rng,
    wing: &LWing,
    p_chimney: f64,
    p_dormer: f64,
    side: f64,
    out: &mut Vec<LDetail>,
) {
    let (a, b) = wing.halves();
    if rng.random_bool(p_chimney) {
        let size = dim(rng, 0.5, 0.9);
        let s = uniform(rng, -0.6 * a, 0.6 * a - size);
        let t = match wing.roof {
            WingRoof::Flat => uniform(rng, -0.5 * b, 0.5 * b - size),
            _ => uniform(rng, -0.25 * b, 0.25 * b - size),
        };
        let top = wing.ridge + dim(rng, 0.8, 1.5);
        out.push(LDetail {
            kind: DetailKind::Chimney,
            r: wing.sub_rect(s, s + size, t, t + size),
            top,
        });
    }
    if wing.roof == WingRoof::Gable && a >= 2.5 && rng.random_bool(p_dormer) {
        let width = dim(rng, 1.6, (2.0 * (a - 0.8)).min(2.6));
        let room = a - 0.5 * width - 0.8;
        let s = uniform(rng, -room, room);
        let (t0, t1) = if side > 0.0 {
            (0.3 * b, 0.7 * b)
        } else {
            (-0.7 * b, -0.3 * b)
        };
        // the flat top meets the slope along the upslope edge
        let top = wing.ridge - 0.3 * (wing.ridge - wing.eave);
        out.push(LDetail {
            kind: DetailKind::Dormer,
            r: wing.sub_rect(s - 0.5 * width, s + 0.5 * width, t0, t1),
            top,
        });
    }
}

/// A gap disc inside the building's largest wing.
pub(super) fn draw_gap(rng: &mut ChaCha8Rng, b: &LBuilding) -> Option<([f64; 2], f64)> {
    let w = b.wings.iter().max_by(|p, q| {
        let area = |w: &LWing| (w.r.x1 - w.r.x0) * (w.r.y1 - w.r.y0);
        area(p).total_cmp(&area(q))
    })?;
    let (lx, ly) = (w.r.x1 - w.r.x0, w.r.y1 - w.r.y0);
    let radius = uniform(rng, 1.0, 2.5).min(0.3 * lx.min(ly));
    let inset = radius + 0.5;
    let cx = uniform(rng, w.r.x0 + inset, w.r.x1 - inset);
    let cy = uniform(rng, w.r.y0 + inset, w.r.y1 - inset);
    Some(([cx, cy], radius))
}

/// Places a group-frame building in the world: rotation about the group origin,
/// then translation to `anchor`.
fn realize(
    lb: &LBuilding,
    reference: String,
    anchor: [f64; 2],
    rotation: f64,
    terrain: &Terrain,
) -> SynthBuilding {
    let (sin, cos) = rotation.sin_cos();
    let to_world =
        |[x, y]: [f64; 2]| [anchor[0] + cos * x - sin * y, anchor[1] + sin * x + cos * y];
    let axis_x = [cos, sin];
    let axis_y = [-sin, cos];
    let rect = |r: &LRect, along_x: bool, flip: bool| {
        let (lx, ly) = (r.x1 - r.x0, r.y1 - r.y0);
        let [ax, ay] = if along_x { axis_x } else { axis_y };
        OrientedRect {
            center: to_world(r.centre()),
            axis: if flip { [-ax, -ay] } else { [ax, ay] },
            length_m: if along_x { lx } else { ly },
            width_m: if along_x { ly } else { lx },
        }
    };
    let ground_z = lb
        .wings
        .iter()
        .flat_map(|w| {
            let r = w.r;
            [[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]]
        })
        .map(|p| {
            let [x, y] = to_world(p);
            terrain.height(x, y)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let wings = lb
        .wings
        .iter()
        .map(|w| Wing {
            rect: rect(&w.r, w.along_x, w.flip),
            roof: w.roof,
            eave_z: ground_z + w.eave,
            ridge_z: ground_z + w.ridge,
        })
        .collect();
    let details = lb
        .details
        .iter()
        .map(|d| Detail {
            kind: d.kind,
            rect: rect(&d.r, true, false),
            top_z: ground_z + d.top,
        })
        .collect();
    let gap = lb.gap.map(|(c, r)| Gap {
        center: to_world(c),
        radius_m: r,
    });
    // An open yard's footprint is the whole block: one wing-sized rectangle.
    let outline: Vec<LWing> = match lb.open {
        None => lb.wings.clone(),
        Some(_) => {
            let b = lb.wings.iter().fold(
                LRect {
                    x0: f64::INFINITY,
                    y0: f64::INFINITY,
                    x1: f64::NEG_INFINITY,
                    y1: f64::NEG_INFINITY,
                },
                |a, w| LRect {
                    x0: a.x0.min(w.r.x0),
                    y0: a.y0.min(w.r.y0),
                    x1: a.x1.max(w.r.x1),
                    y1: a.y1.max(w.r.y1),
                },
            );
            vec![LWing::new(b, true, WingRoof::Flat, 0.0, 0.0)]
        }
    };
    SynthBuilding {
        reference,
        footprint: footprint(&outline, &to_world),
        kind: lb.kind,
        roof_type: lb.roof_type,
        wings,
        details,
        gap,
        open: lb.open.map(|r| rect(&r, true, false)),
        ground_z,
    }
}

/// The union of the wing rectangles in the group frame, mapped to the world.
///
/// Union vertices are snapped back onto the input coordinates: boolean operations
/// round through an integer grid, and shared party-wall corners must stay
/// bit-identical between neighbouring units (they are, as long as both units map the
/// same group-frame numbers).
fn footprint(wings: &[LWing], to_world: &dyn Fn([f64; 2]) -> [f64; 2]) -> MultiPolygon<f64> {
    let rect_ring = |r: &LRect| vec![[r.x0, r.y0], [r.x1, r.y0], [r.x1, r.y1], [r.x0, r.y1]];
    let local: Vec<Vec<Vec<[f64; 2]>>> = if wings.len() == 1 {
        vec![vec![rect_ring(&wings[0].r)]]
    } else {
        let polys: Vec<Polygon<f64>> = wings
            .iter()
            .map(|w| {
                let ring: Vec<Coord<f64>> = rect_ring(&w.r)
                    .into_iter()
                    .map(|[x, y]| Coord { x, y })
                    .collect();
                Polygon::new(LineString::new(ring), vec![])
            })
            .collect();
        let xs: Vec<f64> = wings.iter().flat_map(|w| [w.r.x0, w.r.x1]).collect();
        let ys: Vec<f64> = wings.iter().flat_map(|w| [w.r.y0, w.r.y1]).collect();
        let snap = |v: f64, set: &[f64]| {
            set.iter()
                .copied()
                .min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
                .unwrap_or(v)
        };
        geo::unary_union(&polys)
            .0
            .iter()
            .map(|p| {
                std::iter::once(p.exterior())
                    .chain(p.interiors())
                    .map(|ring| {
                        let pts: Vec<[f64; 2]> = ring
                            .0
                            .iter()
                            .map(|c| [snap(c.x, &xs), snap(c.y, &ys)])
                            .collect();
                        clean_ring(pts)
                    })
                    .collect()
            })
            .collect()
    };
    let polys = local
        .into_iter()
        .filter_map(|rings| {
            let mut rings = rings.into_iter().map(|ring| {
                LineString::new(
                    ring.into_iter()
                        .map(|p| {
                            let [x, y] = to_world(p);
                            Coord { x, y }
                        })
                        .collect(),
                )
            });
            let exterior = rings.next()?;
            Some(Polygon::new(exterior, rings.collect()))
        })
        .collect();
    MultiPolygon(polys).orient(geo::orient::Direction::Default)
}

/// Drops the closing duplicate, repeated vertices and vertices on a straight line
/// between their neighbours (axis-aligned input, so exact tests suffice).
fn clean_ring(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.dedup();
    if pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    loop {
        let n = pts.len();
        if n < 4 {
            return pts;
        }
        let drop = (0..n).find(|&i| {
            let (a, b, c) = (pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]);
            (a[0] == b[0] && b[0] == c[0]) || (a[1] == b[1] && b[1] == c[1])
        });
        match drop {
            Some(i) => {
                pts.remove(i);
            }
            None => return pts,
        }
    }
}

/// Trees for one lot (with probability 0.3): one crown next to an outside wall of a
/// random building, overhanging its roof edge.
fn draw_trees(rng: &mut ChaCha8Rng, buildings: &[SynthBuilding], terrain: &Terrain) -> Vec<Tree> {
    if buildings.is_empty() || !rng.random_bool(0.3) {
        return Vec::new();
    }
    let b = &buildings[rng.random_range(0..buildings.len())];
    let Some(poly) = b.footprint.0.first() else {
        return Vec::new();
    };
    let ring = &poly.exterior().0;
    let edges: Vec<(Coord<f64>, Coord<f64>)> = ring
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, c)| (c.x - a.x).hypot(c.y - a.y) >= 3.0)
        .collect();
    if edges.is_empty() {
        return Vec::new();
    }
    let (a, c) = edges[rng.random_range(0..edges.len())];
    let len = (c.x - a.x).hypot(c.y - a.y);
    let f = uniform(rng, 0.25, 0.75);
    let q = [a.x + (c.x - a.x) * f, a.y + (c.y - a.y) * f];
    // exterior rings are counter-clockwise: outside is to the right
    let n = [(c.y - a.y) / len, -(c.x - a.x) / len];
    let probe = |d: f64| [q[0] + n[0] * d, q[1] + n[1] * d];
    let out = probe(0.5);
    if buildings.iter().any(|o| o.contains(out[0], out[1])) {
        return Vec::new();
    }
    let inside = probe(-0.1);
    let Some(roof) = b.roof_height(inside[0], inside[1]) else {
        return Vec::new();
    };
    let center = probe(uniform(rng, 0.2, 0.6));
    let radius_m = uniform(rng, 1.8, 2.4);
    let top_z = roof + uniform(rng, 1.0, 3.0);
    let ground = terrain.height(center[0], center[1]);
    let crown_depth_m = uniform(rng, 2.0, 3.5).min(top_z - ground - 1.5).max(0.5);
    vec![Tree {
        center,
        radius_m,
        top_z,
        crown_depth_m,
    }]
}
