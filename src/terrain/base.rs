//! [`drape_ring`]: a footprint ring densified where the ground needs it and lifted onto
//! the ground, the outline of a base on the terrain (DESIGN.md, section 5).

use crate::geom::Ground;

/// The open ring `ring` (first vertex not repeated) with a vertex added wherever an edge
/// needs one to follow the ground ([`Ground::crossings`]), every vertex at the ground
/// height.
///
/// Vertices come in ring order: each original vertex followed by its edge's crossings.
/// On [`FlatGround`](crate::geom::FlatGround) this is the ring at one height.
pub fn drape_ring<G: Ground + ?Sized>(ground: &G, ring: &[[f64; 2]]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(ring.len() * 2);
    for (i, &a) in ring.iter().enumerate() {
        let b = ring[(i + 1) % ring.len()];
        out.push([a[0], a[1], ground.height(a[0], a[1])]);
        for t in ground.crossings(a, b) {
            let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            out.push([x, y, ground.height(x, y)]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{FlatGround, Raster};
    use crate::terrain::DtmMosaic;

    #[test]
    fn drape_ring_adds_grid_crossings_and_lifts_every_vertex() {
        // 1 m cells, centres at x.5 / y.5; heights 10 + col + 2 * row.
        let values: Vec<f64> = (0..100)
            .map(|i| 10.0 + (i % 10) as f64 + 2.0 * (i / 10) as f64)
            .collect();
        let grid = Raster {
            origin_x: 0.0,
            origin_y: 10.0,
            cell_x: 1.0,
            cell_y: 1.0,
            width: 10,
            height: 10,
            nodata: None,
            values,
        };
        let m = DtmMosaic::new(vec![grid])
            .unwrap()
            .with_chord_tolerance(None);
        let ring = [[2.2, 2.2], [5.8, 2.2], [5.8, 4.9], [2.2, 4.9]];
        let base = drape_ring(&m, &ring);
        // Bottom and top edges cross x = 2.5, 3.5, 4.5, 5.5; the sides cross y = 2.5, 3.5, 4.5.
        assert_eq!(base.len(), 4 + 4 + 3 + 4 + 3);
        assert_eq!(base[0], [2.2, 2.2, m.height(2.2, 2.2)]);
        for v in &base {
            assert_eq!(v[2], m.height(v[0], v[1]));
        }
        assert!((base[1][0] - 2.5).abs() < 1e-9 && base[1][1] == 2.2);
        let flat = drape_ring(&FlatGround(3.0), &ring);
        assert_eq!(
            flat,
            vec![
                [2.2, 2.2, 3.0],
                [5.8, 2.2, 3.0],
                [5.8, 4.9, 3.0],
                [2.2, 4.9, 3.0]
            ]
        );
    }
}
