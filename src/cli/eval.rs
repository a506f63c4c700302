//! `tetto eval footprints`: the outlines the last detections traced
//! (`tetto.footprint_detected`) scored against a reference file, with seed 001's
//! by-area and by-building figures and seed 004's outline RMSE
//! ([`crate::detect::score`]), and a CSV of every building.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use geo::{BoundingRect, MultiPolygon, Polygon, Rect};

use super::{runtime, Global};
use crate::detect::score::{self, Evaluation};
use crate::geom::wkb;
use crate::io::footprints::{self, ReadOptions};

#[derive(Debug, Subcommand)]
pub(crate) enum EvalCommand {
    /// Score the detected footprints (`tetto detect footprints`) against reference
    /// footprints.
    ///
    /// Scored where both are: inside the scanned clouds (less 2 m) and the reference's
    /// convex hull, by footprint centroid. Prints completeness, correctness, branching
    /// factor and quality by area, the references found per size class (under 25,
    /// 25-100 and over 100 m2), and the outline RMSE (each detected vertex to the
    /// nearest reference boundary).
    Footprints(FootprintArgs),
}

#[derive(Debug, Args)]
pub(crate) struct FootprintArgs {
    #[command(flatten)]
    reference: ReferenceArgs,
    /// Write one line per building to this CSV file: kind (reference, detected), id,
    /// area_m2, size_class, share (of a reference: detected; of a detection: inside
    /// the reference), matched (found, correct), outline_rmse_m.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
}

/// The reference footprints to score detection against (`eval footprints`, `report`).
#[derive(Debug, Args)]
pub(crate) struct ReferenceArgs {
    /// Reference footprints: GeoJSON or GeoPackage, in the database's CRS.
    #[arg(long, value_name = "FILE")]
    pub(crate) reference: PathBuf,
    /// Property or column holding the reference's identifier (default: the feature id,
    /// else the feature's position).
    #[arg(long, value_name = "NAME")]
    pub(crate) ref_field: Option<String>,
    /// GeoPackage layer (default: the first features table).
    #[arg(long)]
    pub(crate) layer: Option<String>,
    /// EPSG code of a reference file that does not say.
    #[arg(long)]
    pub(crate) srid: Option<i32>,
    /// Only this box (database CRS).
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = super::parse_bbox, allow_hyphen_values = true)]
    pub(crate) bbox: Option<[f64; 4]>,
}

/// Cloud edges this close are not scored, metres.
const EDGE_M: f64 = 2.0;

pub(crate) fn run(global: &Global, cmd: EvalCommand) -> anyhow::Result<ExitCode> {
    let EvalCommand::Footprints(args) = cmd;
    let scored = score_reference(global, &args.reference)?;
    println!("{}", scored.scope);
    println!("{}", scored.evaluation);
    if let Some(path) = &args.csv {
        write_csv(path, &scored).with_context(|| format!("writing {}", path.display()))?;
        println!("per building: {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Detection scored against a reference file.
pub(crate) struct Scored {
    /// What was scored where: "scored: N detected and M reference footprints ...".
    pub(crate) scope: String,
    pub(crate) evaluation: Evaluation,
    /// The detected polygons scored, with their outline ids.
    detected: Vec<(i64, Polygon<f64>)>,
    /// The reference footprints scored, with their refs.
    reference: Vec<(String, MultiPolygon<f64>)>,
}

/// The outlines the last detections traced, scored against `args`' reference.
pub(crate) fn score_reference(global: &Global, args: &ReferenceArgs) -> anyhow::Result<Scored> {
    let file = footprints::read(
        &args.reference,
        &ReadOptions {
            ref_field: args.ref_field.clone(),
            layer: args.layer.clone(),
            index_as_ref: args.ref_field.is_none(),
        },
    )
    .with_context(|| format!("reading {}", args.reference.display()))?;
    let target = global.target()?;
    let (outlines, extents) = runtime()?.block_on(async {
        let client = target.connect().await?;
        let srid = crate::db::import::database_srid(&client).await?;
        let file_srid = args.srid.or(file.epsg.map(|e| e as i32));
        match file_srid {
            Some(s) if s == srid => {}
            Some(s) => bail!(
                "{}: the reference is in EPSG:{s}, the database in EPSG:{srid}; reproject it first (ogr2ogr -t_srs EPSG:{srid})",
                args.reference.display()
            ),
            None => bail!(
                "{}: the file does not say its CRS; pass --srid N",
                args.reference.display()
            ),
        }
        let outlines = crate::db::detect::outlines(&client, args.bbox).await?;
        let extents = crate::db::detect::extents(&client).await?;
        anyhow::Ok((outlines, extents))
    })?;
    if outlines.is_empty() {
        bail!(
            "no detected footprints in the database{}: run `tetto detect footprints` first",
            if args.bbox.is_some() {
                " within --bbox"
            } else {
                ""
            }
        );
    }
    let decode = |w: &[u8]| -> anyhow::Result<MultiPolygon<f64>> {
        Ok(wkb::read_multipolygon(w)
            .context("decoding a stored outline")?
            .0)
    };
    let mut clouds: Vec<Rect<f64>> = Vec::with_capacity(extents.len());
    for e in &extents {
        if let Some(r) = decode(e)?.bounding_rect() {
            clouds.push(r);
        }
    }
    if let Some(b) = args.bbox {
        clouds = clouds
            .iter()
            .filter_map(|r| {
                let (x0, y0) = (r.min().x.max(b[0]), r.min().y.max(b[1]));
                let (x1, y1) = (r.max().x.min(b[2]), r.max().y.min(b[3]));
                (x0 < x1 && y0 < y1).then(|| Rect::new((x0, y0), (x1, y1)))
            })
            .collect();
    }
    let all_refs: Vec<MultiPolygon<f64>> = file.features.iter().map(|f| f.geom.clone()).collect();
    let area = score::comparable_area(&clouds, &all_refs, EDGE_M);
    let mut detected: Vec<(i64, Polygon<f64>)> = Vec::new();
    for o in &outlines {
        let g = decode(&o.wkb)?;
        if score::centroid_within(&g, &area) {
            detected.extend(g.0.into_iter().map(|p| (o.id, p)));
        }
    }
    let reference: Vec<(String, MultiPolygon<f64>)> = file
        .features
        .into_iter()
        .filter(|f| score::centroid_within(&f.geom, &area))
        .map(|f| (f.reference, f.geom))
        .collect();
    if reference.is_empty() {
        bail!(
            "{}: no reference footprint lies where detection scanned; is it the same area?",
            args.reference.display()
        );
    }
    let polys: Vec<Polygon<f64>> = detected.iter().map(|(_, p)| p.clone()).collect();
    let refs: Vec<MultiPolygon<f64>> = reference.iter().map(|(_, g)| g.clone()).collect();
    let evaluation = score::evaluate(&polys, &refs);
    let scope = format!(
        "scored: {} detected and {} reference footprints where both are ({:.0} m2)",
        polys.len(),
        refs.len(),
        geo::Area::unsigned_area(&area)
    );
    Ok(Scored {
        scope,
        evaluation,
        detected,
        reference,
    })
}

/// One line per reference and per detected footprint.
fn write_csv(path: &Path, scored: &Scored) -> anyhow::Result<()> {
    let (e, detected, reference) = (&scored.evaluation, &scored.detected, &scored.reference);
    let labels = score::size_class_labels();
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        out,
        "kind,id,area_m2,size_class,share,matched,outline_rmse_m"
    )?;
    for ((name, _), r) in reference.iter().zip(&e.references) {
        writeln!(
            out,
            "reference,{},{:.1},{},{:.3},{},",
            csv_field(name),
            r.area_m2,
            labels[r.size_class],
            r.covered,
            r.found
        )?;
    }
    for ((id, _), d) in detected.iter().zip(&e.detected) {
        writeln!(
            out,
            "detected,{id},{:.1},,{:.3},{},{}",
            d.area_m2,
            d.inside,
            d.correct,
            d.rmse_m.map_or(String::new(), |v| format!("{v:.3}"))
        )?;
    }
    out.flush()?;
    Ok(())
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::csv_field;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("NL.IMBAG.Pand.1"), "NL.IMBAG.Pand.1");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
    }
}
