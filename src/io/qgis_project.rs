//! The QGIS 3 project writer: a `.qgs` XML document that opens tetto's result layers
//! (`tetto.building`, `tetto.surface`, `tetto.roof_solar`, `tetto.footprint`,
//! `tetto.footprint_change`) from
//! PostGIS, styled, with 3D renderers and refresh on `NOTIFY qgis`.
//!
//! Pure: [`project_xml`] turns a [`QgisProject`] (where the database is, the CRS as
//! PostGIS knows it, the extent to open on) into the document; `cli/qgis.rs` reads those
//! from the database and writes the file. The connection never carries a password:
//! QGIS asks for it, or takes it from `PGPASSWORD`, `~/.pgpass` or a pg_service entry.
//!
//! The XML is the subset QGIS 3.22 reads (it fills everything else with defaults);
//! symbol properties are written both as `<Option>` maps (3.20+) and as `<prop>`
//! elements (older releases). Layer ids are fixed (`tetto_building`, ...), so the same
//! database gives the same bytes.

use std::fmt::Write as _;

use super::markup_escape as esc;

/// Where QGIS should connect: the libpq keywords of a PostGIS data source, without the
/// password.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PgSource {
    /// Host name, address, or Unix socket directory (starting with `/`); `None` lets
    /// libpq pick its default.
    pub host: Option<String>,
    /// TCP port.
    pub port: u16,
    /// Database name.
    pub dbname: String,
    /// Role name; `None` lets libpq use the OS user.
    pub user: Option<String>,
    /// libpq `sslmode` (`disable`, `prefer`, `require`, ...), when not the default.
    pub sslmode: Option<String>,
}

/// A coordinate reference system as stored in PostGIS `spatial_ref_sys`.
#[derive(Debug, Clone, PartialEq)]
pub struct Crs {
    /// The SRID of the geometry columns (`tetto.settings.srid`).
    pub srid: i32,
    /// Authority name and code, e.g. `EPSG` and 28992.
    pub auth_name: String,
    pub auth_srid: i32,
    /// PROJ string (`proj4text`), possibly empty.
    pub proj4: String,
    /// WKT (`srtext`), possibly empty.
    pub wkt: String,
    /// A human name for the CRS (the WKT's name, else the authority id).
    pub description: String,
}

/// A rectangle in the CRS's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    pub xmin: f64,
    pub ymin: f64,
    pub xmax: f64,
    pub ymax: f64,
}

/// Everything the project needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct QgisProject {
    /// Project title shown in QGIS.
    pub title: String,
    pub source: PgSource,
    pub crs: Crs,
    /// The map opens on this extent; `None` when there is nothing to show yet.
    pub extent: Option<Extent>,
}

/// One layer of the project.
struct Layer {
    id: &'static str,
    name: &'static str,
    table: &'static str,
    key: &'static str,
    wkb_type: &'static str,
    /// Not a table: QGIS should not check the key's uniqueness on open.
    view: bool,
    visible: bool,
    renderer: String,
    renderer_3d: Option<String>,
}

/// The project XML for `p`.
///
/// Layers, top to bottom: `roof_solar` (hidden; roofs by azimuth), `surface` (roofs by
/// slope, walls and ground grey; 3D), `building` (solids; 3D, hidden in 2D where the
/// surfaces cover it), `footprint` (outlines), `footprint_change` (hidden; what
/// `tetto detect footprints` found the register lacks or holds in vain).
pub fn project_xml(p: &QgisProject) -> String {
    let layers = [
        Layer {
            id: "tetto_roof_solar",
            name: "roofs by azimuth (roof_solar)",
            table: "roof_solar",
            key: "id",
            wkb_type: "PolygonZ",
            view: true,
            visible: false,
            renderer: azimuth_renderer(),
            renderer_3d: None,
        },
        Layer {
            id: "tetto_surface",
            name: "surfaces (roofs by slope)",
            table: "surface",
            key: "id",
            wkb_type: "PolygonZ",
            view: false,
            visible: true,
            renderer: surface_renderer(),
            renderer_3d: Some(renderer_3d("tetto_surface", (214, 96, 77), true)),
        },
        Layer {
            id: "tetto_building",
            name: "buildings (solids)",
            table: "building",
            key: "footprint_id",
            wkb_type: "MultiPolygonZ",
            view: false,
            visible: false,
            renderer: single_fill((224, 214, 200, 255), (90, 90, 90, 255), 0.26),
            renderer_3d: Some(renderer_3d("tetto_building", (225, 220, 210), true)),
        },
        Layer {
            id: "tetto_footprint",
            name: "footprints",
            table: "footprint",
            key: "id",
            wkb_type: "MultiPolygon",
            view: false,
            visible: true,
            renderer: single_fill((0, 0, 0, 0), (50, 50, 50, 255), 0.4),
            renderer_3d: None,
        },
        Layer {
            id: "tetto_footprint_change",
            name: "footprint changes (detect)",
            table: "footprint_change",
            key: "id",
            wkb_type: "MultiPolygon",
            view: false,
            visible: false,
            renderer: change_renderer(),
            renderer_3d: None,
        },
    ];
    let crs = spatialrefsys(&p.crs);
    let mut x = String::new();
    x.push_str("<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n");
    let _ = writeln!(
        x,
        "<qgis version=\"3.22.0\" projectname=\"{}\">",
        esc(&p.title)
    );
    let _ = writeln!(x, "  <title>{}</title>", esc(&p.title));
    let _ = writeln!(x, "  <projectCrs>\n{crs}  </projectCrs>");
    x.push_str("  <layer-tree-group>\n");
    for l in &layers {
        let _ = writeln!(
            x,
            "    <layer-tree-layer id=\"{}\" name=\"{}\" providerKey=\"postgres\" source=\"{}\" checked=\"{}\" expanded=\"{}\"/>",
            l.id,
            esc(l.name),
            esc(&datasource(&p.source, &p.crs, l)),
            if l.visible { "Qt::Checked" } else { "Qt::Unchecked" },
            u8::from(l.visible),
        );
    }
    x.push_str("  </layer-tree-group>\n");
    if let Some(e) = &p.extent {
        let _ = writeln!(
            x,
            "  <mapcanvas name=\"theMapCanvas\" annotationsVisible=\"1\">\n    <units>{}</units>\n    {}\n    <rotation>0</rotation>\n    <destinationsrs>\n{}    </destinationsrs>\n  </mapcanvas>",
            if p.crs.wkt.starts_with("GEOGCS") || p.crs.wkt.starts_with("GEOGCRS") {
                "degrees"
            } else {
                "meters"
            },
            extent_xml("extent", e),
            crs
        );
    }
    x.push_str("  <projectlayers>\n");
    for l in &layers {
        layer_xml(&mut x, p, l, &crs);
    }
    x.push_str("  </projectlayers>\n  <layerorder>\n");
    for l in &layers {
        let _ = writeln!(x, "    <layer id=\"{}\"/>", l.id);
    }
    x.push_str("  </layerorder>\n");
    x.push_str("  <properties>\n    <SpatialRefSys>\n      <ProjectionsEnabled type=\"int\">1</ProjectionsEnabled>\n    </SpatialRefSys>\n  </properties>\n");
    match &p.extent {
        Some(e) => {
            let _ = writeln!(
                x,
                "  <ProjectViewSettings UseProjectScales=\"0\" rotation=\"0\">\n    <Scales/>\n    <DefaultViewExtent xmin=\"{}\" ymin=\"{}\" xmax=\"{}\" ymax=\"{}\">\n{}    </DefaultViewExtent>\n  </ProjectViewSettings>",
                num(e.xmin),
                num(e.ymin),
                num(e.xmax),
                num(e.ymax),
                crs
            );
        }
        None => x.push_str("  <ProjectViewSettings UseProjectScales=\"0\" rotation=\"0\">\n    <Scales/>\n  </ProjectViewSettings>\n"),
    }
    x.push_str("</qgis>\n");
    x
}

fn layer_xml(x: &mut String, p: &QgisProject, l: &Layer, crs: &str) {
    let _ = writeln!(
        x,
        "    <maplayer type=\"vector\" geometry=\"Polygon\" wkbType=\"{}\" refreshOnNotifyEnabled=\"1\" refreshOnNotifyMessage=\"\" autoRefreshEnabled=\"0\" autoRefreshTime=\"0\" readOnly=\"0\" styleCategories=\"AllStyleCategories\">",
        l.wkb_type
    );
    if let Some(e) = &p.extent {
        let _ = writeln!(x, "      {}", extent_xml("extent", e));
    }
    let _ = writeln!(x, "      <id>{}</id>", l.id);
    let _ = writeln!(
        x,
        "      <datasource>{}</datasource>",
        esc(&datasource(&p.source, &p.crs, l))
    );
    let _ = writeln!(x, "      <layername>{}</layername>", esc(l.name));
    let _ = writeln!(x, "      <srs>\n{crs}      </srs>");
    x.push_str("      <provider encoding=\"\">postgres</provider>\n");
    if let Some(r3d) = &l.renderer_3d {
        x.push_str(r3d);
    }
    x.push_str(&l.renderer);
    x.push_str("      <blendMode>0</blendMode>\n      <featureBlendMode>0</featureBlendMode>\n      <layerOpacity>1</layerOpacity>\n");
    x.push_str("    </maplayer>\n");
}

/// The QGIS PostGIS data source URI of a layer (libpq keywords, then QGIS's own).
fn datasource(s: &PgSource, crs: &Crs, l: &Layer) -> String {
    let mut parts = vec![format!("dbname={}", uri_quote(&s.dbname))];
    if let Some(h) = &s.host {
        parts.push(format!("host={}", uri_quote(h)));
    }
    parts.push(format!("port={}", s.port));
    if let Some(u) = &s.user {
        parts.push(format!("user={}", uri_quote(u)));
    }
    if let Some(m) = &s.sslmode {
        parts.push(format!("sslmode={}", uri_quote(m)));
    }
    parts.push(format!("key={}", uri_quote(l.key)));
    parts.push("estimatedmetadata=true".to_string());
    parts.push(format!("srid={}", crs.srid));
    parts.push(format!("type={}", l.wkb_type));
    parts.push(format!(
        "checkPrimaryKeyUnicity='{}'",
        if l.view { 0 } else { 1 }
    ));
    parts.push(format!("table=\"tetto\".\"{}\" (geom)", l.table));
    parts.join(" ")
}

/// A QgsDataSourceUri value: single-quoted, with `\` and `'` escaped by a backslash.
fn uri_quote(v: &str) -> String {
    let mut out = String::with_capacity(v.len() + 2);
    out.push('\'');
    for c in v.chars() {
        if c == '\\' || c == '\'' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('\'');
    out
}

fn spatialrefsys(c: &Crs) -> String {
    // No <srsid>: that is QGIS's private database id. Without it QGIS builds the CRS
    // from <wkt> if present, else from <proj4>. A PROJ string it matches against its
    // own database and so finds the authority code (EPSG:28992 with its full
    // definition); PostGIS's WKT1 with TOWGS84 it keeps as a nameless custom CRS. So
    // the WKT goes in only when there is no PROJ string.
    let proj4 = c.proj4.trim();
    let wkt = if proj4.is_empty() { c.wkt.as_str() } else { "" };
    format!(
        "      <spatialrefsys>\n        <wkt>{}</wkt>\n        <proj4>{}</proj4>\n        <srid>{}</srid>\n        <authid>{}:{}</authid>\n        <description>{}</description>\n      </spatialrefsys>\n",
        esc(wkt),
        esc(proj4),
        c.auth_srid,
        esc(&c.auth_name),
        c.auth_srid,
        esc(&c.description)
    )
}

fn extent_xml(tag: &str, e: &Extent) -> String {
    format!(
        "<{tag}><xmin>{}</xmin><ymin>{}</ymin><xmax>{}</xmax><ymax>{}</ymax></{tag}>",
        num(e.xmin),
        num(e.ymin),
        num(e.xmax),
        num(e.ymax)
    )
}

/// A finite number as QGIS reads it; non-finite values become 0 (an empty extent
/// rather than an unreadable project).
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "0".to_string()
    }
}

type Rgba = (u8, u8, u8, u8);

fn rgba(c: Rgba) -> String {
    format!("{},{},{},{}", c.0, c.1, c.2, c.3)
}

/// A `<symbol>` with one simple fill layer, drawn in rendering pass `pass` when the
/// renderer uses symbol levels.
fn fill_symbol(name: &str, fill: Rgba, outline: Rgba, width_mm: f64, pass: u8) -> String {
    let style = if fill.3 == 0 { "no" } else { "solid" };
    let props = [
        ("color", rgba(fill)),
        ("joinstyle", "bevel".to_string()),
        ("outline_color", rgba(outline)),
        ("outline_style", "solid".to_string()),
        ("outline_width", format!("{width_mm}")),
        ("outline_width_unit", "MM".to_string()),
        ("style", style.to_string()),
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "          <symbol name=\"{}\" type=\"fill\" alpha=\"1\" clip_to_extent=\"1\" force_rhr=\"0\">\n            <layer class=\"SimpleFill\" enabled=\"1\" locked=\"0\" pass=\"{pass}\">\n              <Option type=\"Map\">",
        esc(name)
    );
    for (k, v) in &props {
        let _ = writeln!(
            s,
            "                <Option name=\"{k}\" value=\"{}\" type=\"QString\"/>",
            esc(v)
        );
    }
    s.push_str("              </Option>\n");
    for (k, v) in &props {
        let _ = writeln!(s, "              <prop k=\"{k}\" v=\"{}\"/>", esc(v));
    }
    s.push_str("            </layer>\n          </symbol>\n");
    s
}

fn single_fill(fill: Rgba, outline: Rgba, width_mm: f64) -> String {
    format!(
        "      <renderer-v2 type=\"singleSymbol\" symbollevels=\"0\" forceraster=\"0\" enableorderby=\"0\">\n        <symbols>\n{}        </symbols>\n      </renderer-v2>\n",
        fill_symbol("0", fill, outline, width_mm, 0)
    )
}

const EDGE: Rgba = (60, 60, 60, 255);

/// Roof slope classes in degrees: (lower, upper, label, colour), yellow to red.
const SLOPE_CLASSES: [(f64, f64, &str, Rgba); 5] = [
    (0.0, 5.0, "flat roof (< 5°)", (158, 202, 225, 255)),
    (5.0, 20.0, "roof 5–20°", (254, 217, 118, 255)),
    (20.0, 35.0, "roof 20–35°", (253, 141, 60, 255)),
    (35.0, 50.0, "roof 35–50°", (227, 26, 28, 255)),
    (50.0, 90.0, "roof ≥ 50°", (128, 0, 38, 255)),
];

/// Surfaces: roofs by slope class, walls and ground in greys, drawn ground first and
/// roofs last (symbol levels) so that the roofs are what one sees from above.
fn surface_renderer() -> String {
    let mut rules = Vec::new();
    let mut symbols = String::new();
    let mut n = 0;
    let mut rule = |filter: String, label: &str, fill: Rgba, pass: u8, rules: &mut Vec<String>| {
        rules.push(format!(
            "          <rule key=\"{{tetto-surface-{n}}}\" symbol=\"{n}\" filter=\"{}\" label=\"{}\"/>\n",
            esc(&filter),
            esc(label)
        ));
        symbols.push_str(&fill_symbol(&n.to_string(), fill, EDGE, 0.2, pass));
        n += 1;
    };
    for (i, (lo, hi, label, fill)) in SLOPE_CLASSES.iter().enumerate() {
        // The last class includes its upper bound (vertical).
        let upper = if i + 1 == SLOPE_CLASSES.len() {
            "<="
        } else {
            "<"
        };
        rule(
            format!("\"kind\" = 'RoofSurface' AND \"slope\" >= {lo} AND \"slope\" {upper} {hi}"),
            label,
            *fill,
            2,
            &mut rules,
        );
    }
    rule(
        "\"kind\" = 'RoofSurface' AND \"slope\" IS NULL".to_string(),
        "roof (no slope)",
        (189, 189, 189, 255),
        2,
        &mut rules,
    );
    rule(
        "\"kind\" = 'WallSurface'".to_string(),
        "wall",
        (217, 217, 217, 255),
        1,
        &mut rules,
    );
    rule(
        "\"kind\" = 'GroundSurface'".to_string(),
        "ground",
        (150, 150, 150, 255),
        0,
        &mut rules,
    );
    // Symbol levels (the `pass` of each symbol) rather than an order-by: the drawing
    // order then does not depend on the provider honouring an ORDER BY.
    format!(
        "      <renderer-v2 type=\"RuleRenderer\" symbollevels=\"1\" forceraster=\"0\" enableorderby=\"0\">\n        <rules key=\"{{tetto-surface-root}}\">\n{}        </rules>\n        <symbols>\n{symbols}        </symbols>\n      </renderer-v2>\n",
        rules.concat(),
    )
}

/// Footprint changes by kind: new green, demolished red, rebuilt orange, translucent
/// over the footprints.
fn change_renderer() -> String {
    let kinds: [(&str, &str, Rgba, Rgba); 3] = [
        (
            "new",
            "new (no footprint)",
            (77, 175, 74, 110),
            (35, 120, 35, 255),
        ),
        (
            "demolished",
            "demolished (no building returns)",
            (228, 26, 28, 110),
            (160, 20, 20, 255),
        ),
        (
            "rebuilt",
            "rebuilt (outline over 1 m off)",
            (255, 127, 0, 110),
            (190, 90, 0, 255),
        ),
    ];
    let mut rules = String::new();
    let mut symbols = String::new();
    for (n, (kind, label, fill, outline)) in kinds.iter().enumerate() {
        let _ = writeln!(
            rules,
            "          <rule key=\"{{tetto-change-{n}}}\" symbol=\"{n}\" filter=\"{}\" label=\"{}\"/>",
            esc(&format!("\"kind\" = '{kind}'")),
            esc(label)
        );
        symbols.push_str(&fill_symbol(&n.to_string(), *fill, *outline, 0.5, 0));
    }
    format!(
        "      <renderer-v2 type=\"RuleRenderer\" symbollevels=\"0\" forceraster=\"0\" enableorderby=\"0\">\n        <rules key=\"{{tetto-change-root}}\">\n{rules}        </rules>\n        <symbols>\n{symbols}        </symbols>\n      </renderer-v2>\n"
    )
}

/// Roofs by azimuth (the downhill direction) in four quadrants; flat roofs (azimuth
/// null) get -1 and their own class.
fn azimuth_renderer() -> String {
    let classes: [(f64, f64, &str, Rgba); 6] = [
        (-1.0, -0.5, "flat", (189, 189, 189, 255)),
        (0.0, 45.0, "north", (44, 123, 182, 255)),
        (45.0, 135.0, "east", (171, 217, 233, 255)),
        (135.0, 225.0, "south", (215, 25, 28, 255)),
        (225.0, 315.0, "west", (253, 174, 97, 255)),
        (315.0, 360.0, "north", (44, 123, 182, 255)),
    ];
    let mut ranges = String::new();
    let mut symbols = String::new();
    for (i, (lo, hi, label, fill)) in classes.iter().enumerate() {
        let _ = writeln!(
            ranges,
            "          <range symbol=\"{i}\" lower=\"{lo}\" upper=\"{hi}\" label=\"{}\" render=\"true\"/>",
            esc(label)
        );
        symbols.push_str(&fill_symbol(&i.to_string(), *fill, EDGE, 0.2, 0));
    }
    format!(
        "      <renderer-v2 type=\"graduatedSymbol\" attr=\"{}\" graduatedMethod=\"GraduatedColor\" symbollevels=\"0\" forceraster=\"0\" enableorderby=\"0\">\n        <ranges>\n{ranges}        </ranges>\n        <symbols>\n{symbols}        </symbols>\n        <classificationMethod id=\"Custom\">\n          <labelFormat format=\"%1 - %2\" labelprecision=\"0\" trimtrailingzeroes=\"1\"/>\n        </classificationMethod>\n      </renderer-v2>\n",
        esc("coalesce(\"azimuth\", -1)")
    )
}

/// A 3D vector renderer: polygons at their own z (altitude clamping absolute, no
/// extrusion), both sides lit, with dark edges.
fn renderer_3d(layer_id: &str, diffuse: (u8, u8, u8), edges: bool) -> String {
    let (r, g, b) = diffuse;
    format!(
        "      <renderer-3d layer=\"{layer_id}\" type=\"vector\">\n        <vector-layer-3d-tiling zoom-levels-count=\"3\" show-bounding-boxes=\"0\"/>\n        <symbol type=\"polygon\" material_type=\"phong\">\n          <data alt-clamping=\"absolute\" alt-binding=\"vertex\" height=\"0\" extrusion-height=\"0\" culling-mode=\"no-culling\" invert-normals=\"0\" add-back-faces=\"1\" rendered-facade=\"3\"/>\n          <material diffuse=\"{r},{g},{b},255\" ambient=\"{},{},{},255\" specular=\"40,40,40,255\" shininess=\"0\"/>\n          <edges enabled=\"{}\" width=\"1\" color=\"40,40,40,255\"/>\n        </symbol>\n      </renderer-3d>\n",
        r / 3,
        g / 3,
        b / 3,
        u8::from(edges)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> QgisProject {
        QgisProject {
            title: "tetto <demo> & co".to_string(),
            source: PgSource {
                host: Some("db.example".to_string()),
                port: 6543,
                dbname: "city's".to_string(),
                user: Some("alice".to_string()),
                sslmode: None,
            },
            crs: Crs {
                srid: 28992,
                auth_name: "EPSG".to_string(),
                auth_srid: 28992,
                proj4: "+proj=sterea +units=m".to_string(),
                wkt: "PROJCS[\"Amersfoort / RD New\"]".to_string(),
                description: "Amersfoort / RD New".to_string(),
            },
            extent: Some(Extent {
                xmin: 84900.0,
                ymin: 447500.0,
                xmax: 84930.5,
                ymax: 447524.0,
            }),
        }
    }

    #[test]
    fn datasource_quotes_values_and_names_key_type_and_table() {
        let x = project_xml(&sample());
        assert!(
            x.contains(
                "<datasource>dbname=&apos;city\\&apos;s&apos; host=&apos;db.example&apos; port=6543 user=&apos;alice&apos; \
                 key=&apos;footprint_id&apos; estimatedmetadata=true srid=28992 type=MultiPolygonZ \
                 checkPrimaryKeyUnicity=&apos;1&apos; table=&quot;tetto&quot;.&quot;building&quot; (geom)</datasource>"
            ),
            "{x}"
        );
        assert!(x.contains("type=PolygonZ checkPrimaryKeyUnicity=&apos;0&apos; table=&quot;tetto&quot;.&quot;roof_solar&quot;"));
        assert!(!x.contains("password"), "{x}");
    }

    #[test]
    fn every_layer_refreshes_on_notify_and_the_solids_have_3d_renderers() {
        let x = project_xml(&sample());
        assert_eq!(x.matches("<maplayer ").count(), 5);
        assert_eq!(
            x.matches("refreshOnNotifyEnabled=\"1\" refreshOnNotifyMessage=\"\"")
                .count(),
            5
        );
        assert!(x.contains("<renderer-3d layer=\"tetto_building\" type=\"vector\">"));
        assert!(x.contains("<renderer-3d layer=\"tetto_surface\" type=\"vector\">"));
        assert_eq!(x.matches("alt-clamping=\"absolute\"").count(), 2);
    }

    #[test]
    fn text_is_escaped_and_the_extent_is_written() {
        let x = project_xml(&sample());
        assert!(x.contains("<title>tetto &lt;demo&gt; &amp; co</title>"));
        assert!(x.contains("<xmax>84930.5</xmax>"));
        assert!(x.contains("<authid>EPSG:28992</authid>"));
        // Every rule filter is an attribute: no raw quote or angle bracket inside.
        assert!(x.contains("filter=\"&quot;kind&quot; = &apos;WallSurface&apos;\""));
    }

    #[test]
    fn same_input_same_bytes_and_no_extent_when_empty() {
        let a = project_xml(&sample());
        assert_eq!(a, project_xml(&sample()));
        let mut empty = sample();
        empty.extent = None;
        let x = project_xml(&empty);
        assert!(!x.contains("<mapcanvas"));
        assert!(!x.contains("<extent>"));
    }

    #[test]
    fn control_characters_are_dropped_from_text() {
        assert_eq!(esc("a\u{1}b\tc"), "ab\tc");
    }
}
