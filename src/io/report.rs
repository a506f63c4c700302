//! The run report: one self-contained HTML file whose figures are SVG drawn by
//! plotters, for a GIS team deciding whether to trust a run.
//!
//! It holds the counts per LoD and per fallback reason, histograms of the roof RMSE and
//! of the per-building time, RMSE against point density, a map of the footprints
//! coloured by RMSE, and the twenty worst buildings (by RMSE) each with a plan view of
//! its model's roof over its points, both coloured by height on one scale, so a roof
//! that misses its points shows as dots of another colour than the face under them.
//! With a reference, the footprint-detection scores are added. Every figure is a
//! `<figure id=...>` ([`FIGURE_IDS`], and `worst-1` .. `worst-20`).

use std::fmt::Write as _;

use geo::{BoundingRect, MultiPolygon};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::markup_escape;
use crate::geom::{union_bbox, Solid, SurfaceKind};
use crate::recon::points::quantile;

/// How many of the worst buildings are pictured.
pub const WORST: usize = 20;

/// The ids of the figures every report has.
pub const FIGURE_IDS: [&str; 6] = [
    "lod-counts",
    "lod-reasons",
    "rmse-histogram",
    "time-histogram",
    "rmse-density",
    "rmse-map",
];

/// The RMSE at which the colour scale is fully red, metres (roofer's p90 on Delft is
/// 0.36; tetto's 0.28).
const RMSE_RED_M: f64 = 0.5;

/// One building as the report shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportBuilding {
    pub id: i64,
    pub reference: String,
    pub lod: String,
    pub lod_reason: Option<String>,
    pub roof_type: Option<String>,
    pub rmse: Option<f64>,
    pub elapsed_ms: Option<f64>,
    pub point_density: Option<f64>,
    pub valid: bool,
    pub footprint: MultiPolygon<f64>,
}

/// A worst building's picture: its stored solid and points.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstPicture {
    pub id: i64,
    pub solid: Solid,
    pub points: Vec<[f64; 3]>,
}

/// Everything a report shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportInput {
    /// Where the run is, for the heading (a database name).
    pub source: String,
    pub buildings: Vec<ReportBuilding>,
    /// The worst buildings, worst first ([`worst_ids`]).
    pub worst: Vec<WorstPicture>,
    /// The footprint-detection scores against a reference, as text.
    pub reference: Option<String>,
}

/// Why a report could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing the figure {figure}: {message}")]
pub struct ReportError {
    figure: String,
    message: String,
}

/// The ids of the [`WORST`] buildings with the highest RMSE, worst first (ties by id).
pub fn worst_ids(buildings: &[ReportBuilding]) -> Vec<i64> {
    let mut with: Vec<(f64, i64)> = buildings
        .iter()
        .filter_map(|b| Some((b.rmse?, b.id)))
        .collect();
    with.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    with.into_iter().take(WORST).map(|(_, id)| id).collect()
}

/// Green (0) through yellow to red (1 and above).
fn ramp(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let hue = (1.0 - t) * 120.0;
    let (r, g) = if hue >= 60.0 {
        ((120.0 - hue) / 60.0, 1.0)
    } else {
        (1.0, hue / 60.0)
    };
    RGBColor((r * 220.0) as u8, (g * 190.0) as u8, 40)
}

/// An SVG of `size` drawn by `draw`; the figure's id names a failure.
fn svg(
    figure: &str,
    size: (u32, u32),
    draw: impl for<'a, 'b> FnOnce(
        &'b DrawingArea<SVGBackend<'a>, Shift>,
    ) -> Result<(), Box<dyn std::error::Error>>,
) -> Result<String, ReportError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| ReportError {
            figure: figure.into(),
            message: e.to_string(),
        };
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        draw(&root).map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
    }
    Ok(out)
}

/// The frame of the report's x-y charts: a caption and room for both axes' labels.
fn plot_frame<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut frame = ChartBuilder::on(root);
    frame
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50);
    frame
}

/// A bar chart of `counts` under `labels`.
fn bars(
    figure: &str,
    title: &str,
    labels: &[String],
    counts: &[usize],
) -> Result<String, ReportError> {
    let max = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let n = labels.len().max(1) as u32;
    svg(figure, (560, 320), |root| {
        let mut chart =
            plot_frame(root, title).build_cartesian_2d((0..n).into_segmented(), 0.0..max)?;
        // One label at the centre of each bar's segment.
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n as usize)
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => labels.get(*i as usize).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .y_desc("buildings")
            .draw()?;
        chart.draw_series(
            Histogram::vertical(&chart)
                .margin(12)
                .style(BLUE.mix(0.7).filled())
                .data(
                    counts
                        .iter()
                        .enumerate()
                        .map(|(i, &c)| (i as u32, c as f64)),
                ),
        )?;
        chart.draw_series(counts.iter().enumerate().map(|(i, &c)| {
            Text::new(
                c.to_string(),
                (SegmentValue::CenterOf(i as u32), c as f64 + max * 0.02),
                ("sans-serif", 13),
            )
        }))?;
        Ok(())
    })
}

/// A histogram of `values` in `bins` bins from 0 to `top` (larger values in the last).
fn histogram(
    figure: &str,
    title: &str,
    x_desc: &str,
    values: &[f64],
    top: f64,
) -> Result<String, ReportError> {
    const BINS: usize = 25;
    let top = if top > 0.0 { top } else { 1.0 };
    let width = top / BINS as f64;
    let mut counts = [0usize; BINS];
    for v in values.iter().filter(|v| v.is_finite()) {
        counts[((v / width).floor().max(0.0) as usize).min(BINS - 1)] += 1;
    }
    let max = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    svg(figure, (560, 320), |root| {
        let mut chart = plot_frame(root, title).build_cartesian_2d(0.0..top, 0.0..max)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("buildings")
            .draw()?;
        chart.draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = i as f64 * width;
            Rectangle::new(
                [(x0, 0.0), (x0 + width * 0.95, c as f64)],
                BLUE.mix(0.7).filled(),
            )
        }))?;
        Ok(())
    })
}

/// RMSE against point density, one dot a building.
fn scatter(buildings: &[ReportBuilding]) -> Result<String, ReportError> {
    let pts: Vec<(f64, f64)> = buildings
        .iter()
        .filter_map(|b| Some((b.point_density?, b.rmse?)))
        .filter(|(d, r)| d.is_finite() && r.is_finite())
        .collect();
    let dmax = pts.iter().map(|p| p.0).fold(1.0f64, f64::max) * 1.05;
    let rmax = pts.iter().map(|p| p.1).fold(0.1f64, f64::max).min(3.0) * 1.05;
    svg("rmse-density", (560, 360), |root| {
        let mut chart = plot_frame(root, "Roof RMSE against point density")
            .build_cartesian_2d(0.0..dmax, 0.0..rmax)?;
        chart
            .configure_mesh()
            .x_desc("points per m2")
            .y_desc("RMSE (m)")
            .draw()?;
        chart.draw_series(
            pts.iter()
                .map(|&(d, r)| Circle::new((d, r.min(rmax)), 2, ramp(r / RMSE_RED_M).filled())),
        )?;
        Ok(())
    })
}

/// The footprints, filled by RMSE (grey: none).
fn map(buildings: &[ReportBuilding]) -> Result<String, ReportError> {
    let [x0, y0, x1, y1] = union_bbox(
        buildings
            .iter()
            .filter_map(|b| b.footprint.bounding_rect())
            .map(|r| [r.min().x, r.min().y, r.max().x, r.max().y]),
    );
    if !(x1 >= x0 && y1 >= y0) {
        return svg("rmse-map", (400, 100), |_| Ok(()));
    }
    let (w, h) = ((x1 - x0).max(1.0), (y1 - y0).max(1.0));
    let width = 760u32;
    let height = ((width as f64 - 80.0) * h / w + 80.0).clamp(200.0, 1200.0) as u32;
    svg("rmse-map", (width, height), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Roof RMSE: green 0 m, red {RMSE_RED_M} m and more, grey none"),
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x0 + w, y0..y0 + h)?;
        chart.configure_mesh().disable_mesh().draw()?;
        for b in buildings {
            let colour = b
                .rmse
                .map_or(RGBColor(160, 160, 160), |r| ramp(r / RMSE_RED_M));
            for p in &b.footprint.0 {
                let ring: Vec<(f64, f64)> = p.exterior().0.iter().map(|c| (c.x, c.y)).collect();
                chart.draw_series(std::iter::once(Polygon::new(ring, colour.filled())))?;
            }
        }
        Ok(())
    })
}

/// A worst building from above: roof faces and points coloured by height.
fn plan_view(figure: &str, pic: &WorstPicture) -> Result<String, ReportError> {
    let roofs: Vec<&crate::geom::Face> = pic
        .solid
        .faces
        .iter()
        .filter(|f| f.kind == SurfaceKind::Roof)
        .collect();
    let zs: Vec<f64> = roofs
        .iter()
        .flat_map(|f| f.exterior.iter().map(|p| p.z))
        .chain(pic.points.iter().map(|p| p[2]))
        .collect();
    let (zmin, zmax) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &z| {
        (a.0.min(z), a.1.max(z))
    });
    let [x0, y0, x1, y1] = union_bbox(
        roofs
            .iter()
            .flat_map(|f| f.exterior.iter().map(|p| [p.x, p.y, p.x, p.y]))
            .chain(pic.points.iter().map(|p| [p[0], p[1], p[0], p[1]])),
    );
    if !(x1 > x0 && y1 > y0) {
        return svg(figure, (220, 220), |_| Ok(()));
    }
    let side = (x1 - x0).max(y1 - y0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let t = |z: f64| {
        if zmax > zmin {
            (z - zmin) / (zmax - zmin)
        } else {
            0.5
        }
    };
    svg(figure, (220, 220), |root| {
        let mut chart = ChartBuilder::on(root).margin(6).build_cartesian_2d(
            cx - side / 2.0..cx + side / 2.0,
            cy - side / 2.0..cy + side / 2.0,
        )?;
        for f in &roofs {
            let mean = f.exterior.iter().map(|p| p.z).sum::<f64>() / f.exterior.len().max(1) as f64;
            let ring: Vec<(f64, f64)> = f.exterior.iter().map(|p| (p.x, p.y)).collect();
            chart.draw_series(std::iter::once(Polygon::new(
                ring.clone(),
                ramp(t(mean)).mix(0.55).filled(),
            )))?;
            let mut closed = ring;
            if let Some(&first) = closed.first() {
                closed.push(first);
            }
            chart.draw_series(std::iter::once(PathElement::new(
                closed,
                BLACK.stroke_width(1),
            )))?;
        }
        chart.draw_series(
            pic.points
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 1, ramp(t(p[2])).filled())),
        )?;
        Ok(())
    })
}

/// The report as one HTML document.
pub fn html(input: &ReportInput) -> Result<String, ReportError> {
    let b = &input.buildings;
    let count = |lod: &str| b.iter().filter(|x| x.lod == lod).count();
    let mut rmse: Vec<f64> = b
        .iter()
        .filter_map(|x| x.rmse)
        .filter(|r| r.is_finite())
        .collect();
    rmse.sort_by(f64::total_cmp);
    let mut times: Vec<f64> = b
        .iter()
        .filter_map(|x| x.elapsed_ms)
        .filter(|t| t.is_finite())
        .collect();
    times.sort_by(f64::total_cmp);
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for x in b {
        *reasons
            .entry(
                x.lod_reason
                    .clone()
                    .unwrap_or_else(|| "none (LoD2.2)".into()),
            )
            .or_default() += 1;
    }
    let fmt = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |v| format!("{v:.3} {unit}"));

    let mut figures = Vec::new();
    let lods = ["2.2", "1.3", "1.2"];
    figures.push((
        "lod-counts",
        "Buildings per LoD",
        bars(
            "lod-counts",
            "Buildings per LoD",
            &lods.map(|l| format!("LoD{l}")),
            &lods.map(count),
        )?,
    ));
    let (labels, counts): (Vec<String>, Vec<usize>) = reasons.into_iter().unzip();
    figures.push((
        "lod-reasons",
        "Why a building is below LoD2.2",
        bars(
            "lod-reasons",
            "Buildings per fallback reason",
            &labels,
            &counts,
        )?,
    ));
    figures.push((
        "rmse-histogram",
        "Roof RMSE: distance of the building points to the model",
        histogram("rmse-histogram", "Roof RMSE", "RMSE (m)", &rmse, 1.0)?,
    ));
    let time_top = quantile(&times, 0.99).unwrap_or(10.0).max(1.0);
    figures.push((
        "time-histogram",
        "Reconstruction time per building (the last bin holds the slowest 1 %)",
        histogram(
            "time-histogram",
            "Time per building",
            "ms",
            &times,
            time_top,
        )?,
    ));
    figures.push((
        "rmse-density",
        "Roof RMSE against point density",
        scatter(b)?,
    ));
    figures.push((
        "rmse-map",
        "The run from above, coloured by roof RMSE",
        map(b)?,
    ));

    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(
        w,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>tetto report: {src}</title><style>\
         body{{font-family:sans-serif;margin:2em}}\
         .figures{{display:flex;flex-wrap:wrap;max-width:1400px}}figure{{margin:0.5em 1em}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;text-align:left}}\
         .worst td{{vertical-align:top}}pre{{background:#f4f4f4;padding:1em}}\
         </style></head><body>\n<h1>tetto report: {src}</h1>",
        src = markup_escape(&input.source)
    );
    let _ = writeln!(
        w,
        "<table class=\"summary\"><tr><th>buildings</th><td>{}</td></tr>\
         <tr><th>LoD2.2 / 1.3 / 1.2</th><td>{} / {} / {}</td></tr>\
         <tr><th>valid solids</th><td>{}</td></tr>\
         <tr><th>roof RMSE median / p90</th><td>{} / {}</td></tr>\
         <tr><th>time per building median / p95 / max</th><td>{} / {} / {}</td></tr></table>",
        b.len(),
        count("2.2"),
        count("1.3"),
        count("1.2"),
        b.iter().filter(|x| x.valid).count(),
        fmt(quantile(&rmse, 0.5), "m"),
        fmt(quantile(&rmse, 0.9), "m"),
        fmt(quantile(&times, 0.5), "ms"),
        fmt(quantile(&times, 0.95), "ms"),
        fmt(times.last().copied(), "ms"),
    );
    let _ = writeln!(w, "<div class=\"figures\">");
    for (id, caption, svg) in &figures {
        let _ = writeln!(
            w,
            "<figure id=\"{id}\">{svg}<figcaption>{}</figcaption></figure>",
            markup_escape(caption)
        );
    }
    let _ = writeln!(w, "</div>");
    let _ = writeln!(
        w,
        "<h2>The {} worst buildings by roof RMSE</h2>\n<p>Plan view: roof faces and points coloured \
         by height on one scale (green low, red high); a point of another colour than the face \
         under it is a point the roof misses.</p>\n<table class=\"worst\"><tr><th>#</th><th>ref</th>\
         <th>LoD</th><th>roof</th><th>RMSE</th><th>reason</th><th>plan view</th></tr>",
        input.worst.len()
    );
    for (i, pic) in input.worst.iter().enumerate() {
        let Some(x) = b.iter().find(|x| x.id == pic.id) else {
            continue;
        };
        let figure = format!("worst-{}", i + 1);
        let view = plan_view(&figure, pic)?;
        let _ = writeln!(
            w,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td><figure id=\"{figure}\">{view}</figure></td></tr>",
            i + 1,
            markup_escape(&x.reference),
            markup_escape(&x.lod),
            markup_escape(x.roof_type.as_deref().unwrap_or("-")),
            fmt(x.rmse, "m"),
            markup_escape(x.lod_reason.as_deref().unwrap_or("-")),
        );
    }
    let _ = writeln!(w, "</table>");
    if let Some(text) = &input.reference {
        let _ = writeln!(
            w,
            "<section id=\"reference\"><h2>Footprints against the reference</h2><pre>{}</pre></section>",
            markup_escape(text)
        );
    }
    let _ = writeln!(w, "</body></html>");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Face;
    use geo::polygon;
    use nalgebra::Point3;

    fn building(id: i64, rmse: Option<f64>) -> ReportBuilding {
        let x = id as f64 * 20.0;
        ReportBuilding {
            id,
            reference: format!("b<{id}>"),
            lod: if rmse.is_some() { "2.2" } else { "1.2" }.into(),
            lod_reason: rmse.is_none().then(|| "too few points".to_string()),
            roof_type: Some("gable".into()),
            rmse,
            elapsed_ms: Some(3.0 + id as f64),
            point_density: Some(8.0),
            valid: true,
            footprint: MultiPolygon(vec![polygon![
                (x: x, y: 0.0), (x: x + 10.0, y: 0.0), (x: x + 10.0, y: 8.0), (x: x, y: 8.0)
            ]]),
        }
    }

    #[test]
    fn worst_are_the_highest_rmse_first() {
        let bs: Vec<ReportBuilding> = (0..30)
            .map(|i| building(i, (i != 3).then_some(i as f64 / 100.0)))
            .collect();
        let worst = worst_ids(&bs);
        assert_eq!(worst.len(), WORST);
        assert_eq!(worst[0], 29);
        assert!(!worst.contains(&3));
    }

    #[test]
    fn every_figure_is_in_the_page_and_refs_are_escaped() {
        let bs: Vec<ReportBuilding> = (0..5)
            .map(|i| building(i, (i != 2).then_some(0.1 * i as f64)))
            .collect();
        let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        let roof = Face {
            kind: SurfaceKind::Roof,
            exterior: vec![
                p(80.0, 0.0, 5.0),
                p(90.0, 0.0, 5.0),
                p(90.0, 8.0, 7.0),
                p(80.0, 8.0, 7.0),
            ],
            interiors: vec![],
        };
        let input = ReportInput {
            source: "test".into(),
            buildings: bs,
            worst: vec![WorstPicture {
                id: 4,
                solid: Solid { faces: vec![roof] },
                points: vec![[85.0, 4.0, 6.0], [82.0, 2.0, 5.5]],
            }],
            reference: Some("quality 90 %".into()),
        };
        let page = html(&input).unwrap();
        for id in FIGURE_IDS.iter().chain(&["worst-1", "reference"]) {
            assert!(page.contains(&format!("id=\"{id}\"")), "{id}");
        }
        assert_eq!(page.matches("<svg").count(), FIGURE_IDS.len() + 1);
        assert!(page.contains("b&lt;4&gt;") && !page.contains("b<4>"));
        assert!(page.contains("too few points"));
    }
}
