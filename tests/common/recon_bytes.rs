//! A reconstruction as bytes: every solid's coordinates as f64 bits, the LoD, the
//! reason and every attribute except the elapsed times, for the tests that compare
//! outputs byte for byte (`recon_determinism`, `recon_golden`).

use tetto::geom::Solid;
use tetto::recon::{ReconError, Reconstruction};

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

/// Every output byte that must not depend on scheduling: the elapsed times are left
/// out, everything else is in.
pub fn serialize(res: &Result<Reconstruction, ReconError>) -> Vec<u8> {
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
        a.density_params.density,
        a.density_params.line_spacing_m,
        a.density_params.boundary_cost_per_m,
        a.density_params.plane_epsilon_m,
    ] {
        put_f64(&mut out, v);
    }
    put_usize(&mut out, a.density_params.plane_min_points);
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
