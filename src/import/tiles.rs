//! Point files named in bulk: directory trees and tile indexes, and the file facts a
//! resumed import compares. Nothing here touches the database or opens a point file.
//!
//! - A **directory** is walked recursively for `*.las` / `*.laz` (any case), the list
//!   sorted by path so that runs are reproducible. Symbolic links are followed, each
//!   directory visited once.
//! - A **tile index** is a GeoJSON or GeoPackage of tile extents (read with
//!   [`crate::io::footprints`]) whose path field (`location` by default, the name
//!   `gdaltindex` and `pdal tindex` write) names each tile's file; relative paths are
//!   relative to the index's directory. Only the tiles' bounding boxes are used.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use geo::BoundingRect;

use super::ImportError;
use crate::io::footprints::{self, FootprintError, ReadOptions};

/// The LAS/LAZ files under `dir` (recursively), sorted by path; an error when there
/// is none, or a directory cannot be listed.
pub(super) fn walk(dir: &Path) -> Result<Vec<PathBuf>, ImportError> {
    let mut files = Vec::new();
    let mut seen = HashSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        // A link back up the tree would otherwise be walked forever.
        if !seen.insert(std::fs::canonicalize(&d).unwrap_or_else(|_| d.clone())) {
            continue;
        }
        let listing = |source| ImportError::ListDir {
            dir: d.display().to_string(),
            source,
        };
        for entry in std::fs::read_dir(&d).map_err(listing)? {
            let path = entry.map_err(listing)?.path();
            // metadata() follows links: a linked file or directory counts as one.
            let Ok(meta) = std::fs::metadata(&path) else {
                continue; // a dangling link names no file
            };
            if meta.is_dir() {
                stack.push(path);
            } else if meta.is_file() && is_point_file(&path) {
                files.push(path);
            }
        }
    }
    if files.is_empty() {
        return Err(ImportError::NoPointFiles {
            dir: dir.display().to_string(),
        });
    }
    files.sort();
    Ok(files)
}

fn is_point_file(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("las") || e.eq_ignore_ascii_case("laz"))
}

/// One tile of a tile index.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct IndexTile {
    /// Feature position in the index, from 0, for messages.
    pub feature: usize,
    /// The path field's value as written.
    pub location: String,
    /// `location` resolved against the index's directory.
    pub path: PathBuf,
    /// Bounding box of the tile's extent, `[xmin, ymin, xmax, ymax]` in `epsg`.
    pub bbox: [f64; 4],
}

/// A tile index, read.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TileIndex {
    /// EPSG code of the extents, when the file says.
    pub epsg: Option<u32>,
    pub tiles: Vec<IndexTile>,
}

/// Reads the tile index at `path`, the tiles' files named by the property or column
/// `field` (matched exactly, else case-insensitively when that is unambiguous:
/// `ogrtindex` writes `LOCATION`).
pub(super) fn read_index(path: &Path, field: &str) -> Result<TileIndex, ImportError> {
    let fail = |reason: String| ImportError::TileIndex {
        index: path.display().to_string(),
        reason,
    };
    let read = |field: &str| {
        footprints::read(
            path,
            &ReadOptions {
                ref_field: Some(field.to_string()),
                ..ReadOptions::default()
            },
        )
    };
    let file = match read(field) {
        Err(FootprintError::UnknownRefField { available, .. }) => {
            let same: Vec<&String> = available
                .iter()
                .filter(|a| a.eq_ignore_ascii_case(field))
                .collect();
            match same[..] {
                [one] => read(one),
                _ => {
                    return Err(fail(format!(
                        "no tile has the path field '{field}' (fields: {}); name it with --tile-path-field",
                        if available.is_empty() {
                            "none".to_string()
                        } else {
                            available.join(", ")
                        }
                    )))
                }
            }
        }
        other => other,
    }
    .map_err(|e| fail(index_reason(path, &e)))?;
    if file.features.is_empty() {
        return Err(fail("no tiles in the index".into()));
    }
    let base = path.parent().unwrap_or(Path::new(""));
    let mut tiles = Vec::with_capacity(file.features.len());
    for f in file.features {
        let r = f
            .geom
            .bounding_rect()
            .ok_or_else(|| fail(format!("feature {}: the tile has an empty extent", f.index)))?;
        let (min, max) = (r.min(), r.max());
        if file.epsg == Some(4326)
            && (min.x < -180.0 || max.x > 180.0 || min.y < -90.0 || max.y > 90.0)
        {
            return Err(fail(format!(
                "feature {}: coordinates like ({}, {}) are not degrees, yet the index is EPSG:4326 (a GeoJSON without a 'crs' member is); give it a 'crs' member naming its CRS",
                f.index, min.x, min.y
            )));
        }
        let location = f.reference;
        let p = Path::new(&location);
        let path = if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
        tiles.push(IndexTile {
            feature: f.index,
            location,
            path,
            bbox: [min.x, min.y, max.x, max.y],
        });
    }
    Ok(TileIndex {
        epsg: file.epsg,
        tiles,
    })
}

/// The footprint reader's message for `e`, in a tile index's words: without its
/// `footprint file '...': ` opening (the caller names the index), and with the
/// reader's causes.
fn index_reason(path: &Path, e: &FootprintError) -> String {
    match e {
        FootprintError::NotFound { .. } => "file not found".into(),
        FootprintError::DuplicateReference {
            reference,
            first,
            second,
            ..
        } => format!("features {first} and {second} both name '{reference}'"),
        FootprintError::NoReference { feature, .. } => {
            format!("{feature}: the path field is empty")
        }
        _ => {
            let text = crate::error::chain(e);
            let opening = format!("footprint file '{}': ", path.display());
            text.strip_prefix(&opening).unwrap_or(&text).to_string()
        }
    }
}

/// What a resumed import compares of a file besides its path: size in bytes and
/// modification time in microseconds since 1970 (`None` when the filesystem does not
/// keep one). `Ok(None)`: there is no such file.
pub(super) fn stamp(path: &Path) -> Result<Option<(i64, Option<i64>)>, ImportError> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(ImportError::Stat {
                file: path.display().to_string(),
                source,
            })
        }
    };
    Ok(Some((meta.len() as i64, crate::io::mtime_us(&meta))))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(p: &Path) {
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).unwrap();
        }
        std::fs::write(p, b"x").unwrap();
    }

    #[test]
    fn walk_finds_las_and_laz_in_any_case_below_the_directory_sorted() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for name in [
            "b/2.LAZ",
            "a.las",
            "b/c/1.laz",
            "b/notes.txt",
            "z.Las",
            "laz",
        ] {
            touch(&d.join(name));
        }
        std::fs::create_dir_all(d.join("empty")).unwrap();
        let got = walk(d).unwrap();
        let want: Vec<PathBuf> = ["a.las", "b/2.LAZ", "b/c/1.laz", "z.Las"]
            .iter()
            .map(|n| d.join(n))
            .collect();
        assert_eq!(got, want);
    }

    #[cfg(unix)]
    #[test]
    fn walk_follows_links_once_and_survives_a_loop() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        touch(&d.join("t/a.laz"));
        std::os::unix::fs::symlink(d.join("t"), d.join("t/again")).unwrap();
        std::os::unix::fs::symlink(d.join("nowhere.laz"), d.join("t/dangling.laz")).unwrap();
        assert_eq!(walk(d).unwrap(), vec![d.join("t/a.laz")]);
    }

    #[test]
    fn walk_of_a_directory_without_point_files_names_it() {
        let dir = tempfile::tempdir().unwrap();
        touch(&dir.path().join("sub/readme.txt"));
        let e = walk(dir.path()).unwrap_err().to_string();
        assert!(e.contains(&dir.path().display().to_string()), "{e}");
        assert!(e.contains(".las"), "{e}");
    }

    const RD: &str = r#""crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::28992"}}"#;

    fn square(x: f64, y: f64, props: &str) -> String {
        format!(
            r#"{{"type":"Feature","properties":{{{props}}},"geometry":{{"type":"Polygon","coordinates":[[[{x},{y}],[{},{y}],[{},{}],[{x},{}],[{x},{y}]]]}}}}"#,
            x + 1000.0,
            x + 1000.0,
            y + 1250.0,
            y + 1250.0
        )
    }

    fn index(dir: &Path, crs: &str, features: &[String]) -> PathBuf {
        let p = dir.join("index.geojson");
        std::fs::write(
            &p,
            format!(
                r#"{{"type":"FeatureCollection",{crs}"features":[{}]}}"#,
                features.join(",")
            ),
        )
        .unwrap();
        p
    }

    #[test]
    fn index_paths_resolve_against_the_index_directory_and_boxes_are_the_extents() {
        let dir = tempfile::tempdir().unwrap();
        let p = index(
            dir.path(),
            &format!("{RD},"),
            &[
                square(84000.0, 446250.0, r#""location":"tiles/C_37EN1.LAZ""#),
                square(85000.0, 446250.0, r#""location":"/data/C_37EN2.LAZ""#),
            ],
        );
        let idx = read_index(&p, "location").unwrap();
        assert_eq!(idx.epsg, Some(28992));
        assert_eq!(idx.tiles.len(), 2);
        assert_eq!(idx.tiles[0].path, dir.path().join("tiles/C_37EN1.LAZ"));
        assert_eq!(idx.tiles[0].location, "tiles/C_37EN1.LAZ");
        assert_eq!(idx.tiles[0].bbox, [84000.0, 446250.0, 85000.0, 447500.0]);
        assert_eq!(idx.tiles[1].path, PathBuf::from("/data/C_37EN2.LAZ"));
        assert_eq!(idx.tiles[1].feature, 1);
    }

    #[test]
    fn index_field_matches_case_insensitively_when_unambiguous() {
        let dir = tempfile::tempdir().unwrap();
        let p = index(
            dir.path(),
            &format!("{RD},"),
            &[square(0.0, 0.0, r#""LOCATION":"a.laz""#)],
        );
        assert_eq!(
            read_index(&p, "location").unwrap().tiles[0].location,
            "a.laz"
        );
        let p = index(
            dir.path(),
            &format!("{RD},"),
            &[square(0.0, 0.0, r#""LOCATION":"a.laz","Location":"b.laz""#)],
        );
        let e = read_index(&p, "location").unwrap_err().to_string();
        assert!(e.contains("no tile has the path field 'location'"), "{e}");
    }

    #[test]
    fn index_without_the_field_names_the_field_and_the_fields_there_are() {
        let dir = tempfile::tempdir().unwrap();
        let p = index(
            dir.path(),
            &format!("{RD},"),
            &[square(0.0, 0.0, r#""unit":"37en1","url":"x""#)],
        );
        let e = read_index(&p, "location").unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("tile index '{}'", p.display())),
            "{e}"
        );
        assert!(e.contains("'location'") && e.contains("unit, url"), "{e}");
        assert!(e.contains("--tile-path-field"), "{e}");
        assert!(!e.contains("footprint"), "{e}");
    }

    #[test]
    fn index_refusals_name_the_index_and_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let p = index(dir.path(), &format!("{RD},"), &[]);
        let e = read_index(&p, "location").unwrap_err().to_string();
        assert!(e.contains("no tiles"), "{e}");
        // RFC 7946: no crs member means degrees; RD metres are refused, not misread.
        let p = index(
            dir.path(),
            "",
            &[square(84000.0, 446250.0, r#""location":"a.laz""#)],
        );
        let e = read_index(&p, "location").unwrap_err().to_string();
        assert!(e.contains("not degrees") && e.contains("'crs'"), "{e}");
        let p = index(
            dir.path(),
            &format!("{RD},"),
            &[
                square(0.0, 0.0, r#""location":"a.laz""#),
                square(9.0, 0.0, r#""location":"a.laz""#),
            ],
        );
        let e = read_index(&p, "location").unwrap_err().to_string();
        assert!(e.contains("features 0 and 1 both name 'a.laz'"), "{e}");
        let missing = dir.path().join("nowhere.geojson");
        let e = read_index(&missing, "location").unwrap_err().to_string();
        assert_eq!(
            e,
            format!("tile index '{}': file not found", missing.display())
        );
    }

    #[test]
    fn gpkg_index_reads_like_geojson() {
        use geo::polygon;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("index.gpkg");
        let conn = rusqlite::Connection::open(&p).unwrap();
        conn.execute_batch(
            "CREATE TABLE gpkg_spatial_ref_sys (srs_id INTEGER PRIMARY KEY, organization TEXT, organization_coordsys_id INTEGER);
             INSERT INTO gpkg_spatial_ref_sys VALUES (28992, 'EPSG', 28992);
             CREATE TABLE gpkg_contents (table_name TEXT, data_type TEXT);
             INSERT INTO gpkg_contents VALUES ('tiles', 'features');
             CREATE TABLE gpkg_geometry_columns (table_name TEXT, column_name TEXT, srs_id INTEGER);
             INSERT INTO gpkg_geometry_columns VALUES ('tiles', 'geom', 28992);
             CREATE TABLE tiles (fid INTEGER PRIMARY KEY, geom BLOB, location TEXT);",
        )
        .unwrap();
        let square = polygon![(x: 10.0, y: 20.0), (x: 30.0, y: 20.0), (x: 30.0, y: 50.0), (x: 10.0, y: 50.0)];
        // GeoPackage binary: magic, version 0, flags (little endian, no envelope), srs id.
        let mut blob = b"GP\0\x01".to_vec();
        blob.extend(28992i32.to_le_bytes());
        blob.extend(crate::geom::wkb::polygon_to_ewkb(&square, None));
        conn.execute(
            "INSERT INTO tiles (geom, location) VALUES (?1, 'sub/a.laz')",
            [&blob],
        )
        .unwrap();
        drop(conn);
        let idx = read_index(&p, "location").unwrap();
        assert_eq!(idx.epsg, Some(28992));
        assert_eq!(idx.tiles.len(), 1);
        assert_eq!(idx.tiles[0].path, dir.path().join("sub/a.laz"));
        assert_eq!(idx.tiles[0].bbox, [10.0, 20.0, 30.0, 50.0]);
        let e = read_index(&p, "path").unwrap_err().to_string();
        assert!(e.contains("'path'") && e.contains("fid, location"), "{e}");
    }

    #[test]
    fn stamp_is_size_and_mtime_and_none_for_a_missing_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.laz");
        std::fs::write(&p, b"12345").unwrap();
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_micros(1_700_000_000_123_456);
        std::fs::File::options()
            .write(true)
            .open(&p)
            .unwrap()
            .set_modified(t)
            .unwrap();
        assert_eq!(stamp(&p).unwrap(), Some((5, Some(1_700_000_000_123_456))));
        assert_eq!(stamp(&dir.path().join("b.laz")).unwrap(), None);
    }
}
