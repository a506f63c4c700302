//! Which footprints a LiDAR point belongs to: an R-tree over buffered footprint
//! envelopes, then an exact test against the polygon grown by the buffer.
//!
//! A point belongs to a footprint when it lies inside it or within `buffer_m` of its
//! boundary, so wall and eave points stay with their building; near a party wall a
//! point can belong to both neighbours.

use geo::{BoundingRect, MultiPolygon};
use rstar::{RTree, RTreeObject, AABB};

/// One footprint, flattened for fast point tests.
#[derive(Debug)]
struct Entry {
    id: i64,
    envelope: AABB<[f64; 2]>,
    /// Every ring of every polygon, closed (first vertex repeated at the end).
    rings: Vec<Vec<[f64; 2]>>,
}

impl RTreeObject for Entry {
    type Envelope = AABB<[f64; 2]>;
    fn envelope(&self) -> Self::Envelope {
        self.envelope
    }
}

/// A spatial index of footprints for assigning points.
#[derive(Debug)]
pub struct FootprintIndex {
    tree: RTree<Entry>,
    buffer_m: f64,
}

impl FootprintIndex {
    /// Indexes `(id, geometry)` pairs; empty geometries are left out.
    pub fn new(footprints: Vec<(i64, MultiPolygon<f64>)>, buffer_m: f64) -> FootprintIndex {
        let buffer_m = buffer_m.max(0.0);
        let entries = footprints
            .into_iter()
            .filter_map(|(id, mp)| {
                let rect = mp.bounding_rect()?;
                let rings =
                    mp.0.iter()
                        .flat_map(|p| std::iter::once(p.exterior()).chain(p.interiors()))
                        .map(|ls| {
                            let mut r: Vec<[f64; 2]> = ls.0.iter().map(|c| [c.x, c.y]).collect();
                            if r.first() != r.last() {
                                if let Some(&f) = r.first() {
                                    r.push(f);
                                }
                            }
                            r
                        })
                        .collect();
                Some(Entry {
                    id,
                    envelope: AABB::from_corners(
                        [rect.min().x - buffer_m, rect.min().y - buffer_m],
                        [rect.max().x + buffer_m, rect.max().y + buffer_m],
                    ),
                    rings,
                })
            })
            .collect();
        FootprintIndex {
            tree: RTree::bulk_load(entries),
            buffer_m,
        }
    }

    /// Number of footprints indexed.
    pub fn len(&self) -> usize {
        self.tree.size()
    }

    pub fn is_empty(&self) -> bool {
        self.tree.size() == 0
    }

    /// Calls `f(id)` for every footprint the point `(x, y)` belongs to.
    /// The box holding every footprint grown by the buffer, `[xmin, ymin, xmax, ymax]`;
    /// `None` when there is no footprint. A point outside it has no owner.
    pub fn envelope(&self) -> Option<[f64; 4]> {
        if self.tree.size() == 0 {
            return None;
        }
        let e = self.tree.root().envelope();
        let ([x0, y0], [x1, y1]) = (e.lower(), e.upper());
        Some([x0, y0, x1, y1])
    }

    pub fn for_each_owner(&self, x: f64, y: f64, mut f: impl FnMut(i64)) {
        let q = AABB::from_point([x, y]);
        for e in self.tree.locate_in_envelope_intersecting(&q) {
            if inside_or_near(&e.rings, x, y, self.buffer_m) {
                f(e.id);
            }
        }
    }
}

/// Even-odd point-in-polygon over all rings, or within `buffer` of any edge.
fn inside_or_near(rings: &[Vec<[f64; 2]>], x: f64, y: f64, buffer: f64) -> bool {
    let mut inside = false;
    let mut min_d2 = f64::INFINITY;
    let b2 = buffer * buffer;
    for ring in rings {
        for w in ring.windows(2) {
            let ([x0, y0], [x1, y1]) = (w[0], w[1]);
            if (y0 > y) != (y1 > y) {
                let xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0);
                if x < xc {
                    inside = !inside;
                }
            }
            if buffer > 0.0 && min_d2 > b2 {
                min_d2 = min_d2.min(segment_distance2(x, y, x0, y0, x1, y1));
            }
        }
    }
    inside || min_d2 <= b2
}

fn segment_distance2(px: f64, py: f64, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let (dx, dy) = (x1 - x0, y1 - y0);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((px - x0) * dx + (py - y0) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (cx, cy) = (x0 + t * dx - px, y0 + t * dy - py);
    cx * cx + cy * cy
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{polygon, MultiPolygon};

    fn owners(idx: &FootprintIndex, x: f64, y: f64) -> Vec<i64> {
        let mut v = Vec::new();
        idx.for_each_owner(x, y, |id| v.push(id));
        v.sort();
        v
    }

    #[test]
    fn the_envelope_is_every_footprint_grown_by_the_buffer() {
        let a = polygon![(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 5.0)];
        let b = polygon![(x: 20.0, y: -3.0), (x: 25.0, y: -3.0), (x: 25.0, y: 1.0)];
        let idx = FootprintIndex::new(
            vec![(1, MultiPolygon(vec![a])), (2, MultiPolygon(vec![b]))],
            0.5,
        );
        assert_eq!(idx.envelope(), Some([-0.5, -3.5, 25.5, 5.5]));
        assert_eq!(FootprintIndex::new(vec![], 0.5).envelope(), None);
    }

    #[test]
    fn points_inside_near_and_in_holes() {
        let courtyard = polygon!(
            exterior: [(x: 0.0, y: 0.0), (x: 10.0, y: 0.0), (x: 10.0, y: 10.0), (x: 0.0, y: 10.0)],
            interiors: [[(x: 4.0, y: 4.0), (x: 6.0, y: 4.0), (x: 6.0, y: 6.0), (x: 4.0, y: 6.0)]],
        );
        let neighbour =
            polygon![(x: 10.0, y: 0.0), (x: 20.0, y: 0.0), (x: 20.0, y: 10.0), (x: 10.0, y: 10.0)];
        let idx = FootprintIndex::new(
            vec![
                (1, MultiPolygon(vec![courtyard])),
                (2, MultiPolygon(vec![neighbour])),
            ],
            0.5,
        );
        assert_eq!(owners(&idx, 2.0, 2.0), vec![1]);
        assert_eq!(
            owners(&idx, 5.0, 5.0),
            Vec::<i64>::new(),
            "the courtyard centre is outside"
        );
        assert_eq!(
            owners(&idx, 4.2, 5.0),
            vec![1],
            "within the buffer of the hole"
        );
        assert_eq!(
            owners(&idx, 10.1, 5.0),
            vec![1, 2],
            "near a party wall: both"
        );
        assert_eq!(owners(&idx, -0.4, 5.0), vec![1]);
        assert_eq!(owners(&idx, -0.6, 5.0), Vec::<i64>::new());
        assert_eq!(owners(&idx, 25.0, 5.0), Vec::<i64>::new());
    }
}
