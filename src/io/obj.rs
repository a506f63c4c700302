//! Wavefront OBJ writer for reconstructed buildings.
//!
//! One `o <reference>` per building, then `g <reference>_RoofSurface` /
//! `_WallSurface` / `_GroundSurface` groups in that order, each with its faces. A
//! face without holes is one `f` line, a polygon with the face's own winding
//! (outward normal). OBJ has no holes, so a face with holes is triangulated
//! (earcut in the face's dominant projection plane, triangles wound like the face)
//! and written as one `f` line per triangle; [`ObjStats`] counts both.
//!
//! One LoD per file: [`ObjOptions::lod`] names it, and buildings without it are
//! skipped (counted in [`ObjStats::skipped`]); `None` takes each building's last
//! LoD. Vertices are deduplicated per building and written relative to
//! [`ObjOptions::origin`] (a `# origin` comment records it), because many OBJ
//! viewers read coordinates as 32-bit floats and lose centimetres at 447,000 m.

use std::collections::HashMap;
use std::io::Write;

use nalgebra::Point3;

use crate::geom::model::ExportBuilding;
use crate::geom::triangulate::{face_triangles, face_vertices};
use crate::geom::{Face, SurfaceKind};

/// How to write an OBJ file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjOptions {
    /// The LoD to write (`"2.2"`); `None` takes each building's last one.
    pub lod: Option<String>,
    /// Subtracted from every vertex.
    pub origin: [f64; 3],
}

/// What an [`ObjWriter`] wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ObjStats {
    pub buildings: usize,
    /// Buildings without the requested LoD.
    pub skipped: usize,
    pub vertices: usize,
    /// Stored faces written (each as one polygon or as its triangles).
    pub faces: usize,
    /// `f` lines written.
    pub f_lines: usize,
    /// Faces with holes that were triangulated.
    pub triangulated: usize,
}

/// What went wrong writing OBJ.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    #[error("obj: write failed")]
    Io(#[from] std::io::Error),
    #[error("obj: building '{reference}': face {face} with holes could not be triangulated")]
    Triangulation { reference: String, face: usize },
}

/// Streaming OBJ writer.
pub struct ObjWriter<W: Write> {
    out: W,
    opts: ObjOptions,
    stats: ObjStats,
}

impl<W: Write> ObjWriter<W> {
    pub fn new(mut out: W, opts: ObjOptions) -> Result<Self, ObjError> {
        writeln!(out, "# tetto OBJ export")?;
        writeln!(
            out,
            "# origin {} {} {}",
            opts.origin[0], opts.origin[1], opts.origin[2]
        )?;
        Ok(ObjWriter {
            out,
            opts,
            stats: ObjStats::default(),
        })
    }

    /// Writes one building's solid for the chosen LoD.
    pub fn add(&mut self, b: &ExportBuilding) -> Result<(), ObjError> {
        let solid = match &self.opts.lod {
            Some(lod) => b.lods.iter().find(|(l, _)| l == lod).map(|(_, s)| s),
            None => b.lods.last().map(|(_, s)| s),
        };
        let Some(solid) = solid else {
            self.stats.skipped += 1;
            return Ok(());
        };

        // Per face: polygons as lists of building-local vertex indices.
        let mut index: HashMap<[u64; 3], usize> = HashMap::new();
        let mut verts: Vec<Point3<f64>> = Vec::new();
        let mut id = |p: &Point3<f64>| {
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            *index.entry(key).or_insert_with(|| {
                verts.push(*p);
                verts.len() - 1
            })
        };
        let mut faces: Vec<(SurfaceKind, Vec<Vec<usize>>)> = Vec::with_capacity(solid.faces.len());
        let mut triangulated = 0;
        for (fi, face) in solid.faces.iter().enumerate() {
            let polys: Vec<Vec<usize>> = if face.interiors.is_empty() {
                vec![face.exterior.iter().map(&mut id).collect()]
            } else {
                triangulated += 1;
                let tris = triangulate(face).ok_or_else(|| ObjError::Triangulation {
                    reference: b.reference.clone(),
                    face: fi,
                })?;
                tris.into_iter()
                    .map(|t| t.iter().map(&mut id).collect())
                    .collect()
            };
            faces.push((face.kind, polys));
        }

        let base = self.stats.vertices + 1;
        writeln!(self.out, "o {}", obj_name(&b.reference))?;
        let o = self.opts.origin;
        for v in &verts {
            writeln!(self.out, "v {} {} {}", v.x - o[0], v.y - o[1], v.z - o[2])?;
        }
        for kind in [SurfaceKind::Roof, SurfaceKind::Wall, SurfaceKind::Ground] {
            let mut group_started = false;
            for (k, polys) in &faces {
                if *k != kind {
                    continue;
                }
                if !group_started {
                    writeln!(self.out, "g {}_{}", obj_name(&b.reference), kind.as_str())?;
                    group_started = true;
                }
                for poly in polys {
                    self.out.write_all(b"f")?;
                    for i in poly {
                        write!(self.out, " {}", base + i)?;
                    }
                    self.out.write_all(b"\n")?;
                    self.stats.f_lines += 1;
                }
                self.stats.faces += 1;
            }
        }
        self.stats.vertices += verts.len();
        self.stats.buildings += 1;
        self.stats.triangulated += triangulated;
        Ok(())
    }

    /// Flushes and returns the output with the counts.
    pub fn finish(mut self) -> Result<(W, ObjStats), ObjError> {
        self.out.flush()?;
        Ok((self.out, self.stats))
    }
}

/// OBJ names end at whitespace.
fn obj_name(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect()
}

/// Triangles of a face with holes as points, wound like the face's exterior.
fn triangulate(face: &Face) -> Option<Vec<[Point3<f64>; 3]>> {
    let all: Vec<Point3<f64>> = face_vertices(face).copied().collect();
    face_triangles(face)?
        .into_iter()
        .map(|t| Some([*all.get(t[0])?, *all.get(t[1])?, *all.get(t[2])?]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::cityjson::tests::buildings;

    fn write(bs: &[ExportBuilding], opts: ObjOptions) -> (String, ObjStats) {
        let mut w = ObjWriter::new(Vec::new(), opts).unwrap();
        for b in bs {
            w.add(b).unwrap();
        }
        let (bytes, stats) = w.finish().unwrap();
        (String::from_utf8(bytes).unwrap(), stats)
    }

    #[test]
    fn one_object_per_building_one_f_per_face() {
        let (text, stats) = write(
            &buildings(),
            ObjOptions {
                lod: Some("2.2".into()),
                origin: [85000.0, 447000.0, 0.0],
            },
        );
        assert_eq!(text.matches("\no ").count(), 2);
        assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 6 + 7);
        assert_eq!(stats.faces, 13);
        assert_eq!(stats.f_lines, 13);
        assert_eq!(stats.vertices, 8 + 10);
        assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 18);
        assert!(text.contains("g gable_RoofSurface\n"));
        assert!(text.contains("g box_GroundSurface\n"));
        // Relative to the origin: the gable's ridge is at x 6, y 4, z 9 from it.
        assert!(text.contains("\nv 16 4 9\n"), "{text}");
        // Indices are global and 1-based: the second building starts at 9.
        let first_f_of_gable = text
            .split("o gable")
            .nth(1)
            .and_then(|s| s.lines().find(|l| l.starts_with("f ")))
            .unwrap();
        let min: usize = first_f_of_gable
            .split_whitespace()
            .skip(1)
            .map(|i| i.parse::<usize>().unwrap())
            .min()
            .unwrap();
        assert!(min >= 9, "{first_f_of_gable}");
    }

    #[test]
    fn missing_lod_is_skipped_and_counted() {
        let (_, stats) = write(
            &buildings(),
            ObjOptions {
                lod: Some("1.3".into()),
                ..Default::default()
            },
        );
        assert_eq!(stats.buildings, 0);
        assert_eq!(stats.skipped, 2);
    }

    #[test]
    fn face_with_hole_is_triangulated_with_its_winding() {
        let p = |x: f64, y: f64| Point3::new(x, y, 3.0);
        let face = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![p(0.0, 0.0), p(4.0, 0.0), p(4.0, 4.0), p(0.0, 4.0)],
            interiors: vec![vec![p(1.0, 1.0), p(1.0, 3.0), p(3.0, 3.0), p(3.0, 1.0)]],
        };
        let tris = triangulate(&face).unwrap();
        assert_eq!(tris.len(), 8);
        let area: f64 = tris
            .iter()
            .map(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).z / 2.0)
            .sum();
        assert!((area - 12.0).abs() < 1e-9, "{area}");
        for t in &tris {
            assert!((t[1] - t[0]).cross(&(t[2] - t[0])).z > 0.0);
        }
    }
}
