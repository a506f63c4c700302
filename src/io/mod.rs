//! File formats: LAS/LAZ, footprint files (GeoJSON, GeoPackage), GeoTIFF, CityJSON, OBJ and
//! 3D Tiles writers, the HTML run report. Readers stream and report errors naming the file and the record.

pub mod cityjson;
pub mod footprints;
pub mod geotiff;
pub mod las;
pub mod obj;
pub mod pgraster;
pub mod qgis_project;
pub mod report;
pub mod tiles3d;

/// A file's modification time in microseconds since 1970, as `tetto.point_file.mtime`
/// keeps it; `None` when the filesystem does not say.
pub(crate) fn mtime_us(meta: &std::fs::Metadata) -> Option<i64> {
    let t = meta.modified().ok()?;
    Some(match t.duration_since(std::time::UNIX_EPOCH) {
        Ok(d) => d.as_micros() as i64,
        Err(before) => -(before.duration().as_micros() as i64),
    })
}

/// Escapes text for XML and HTML, in element content and attribute values alike.
pub(crate) fn markup_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters other than tab and newlines are not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}
