"""Renders an oblique view of tetto.surface with QGIS, for the README.

Run by tests/qgis_client.rs with /usr/bin/python3 and QT_QPA_PLATFORM=offscreen:

    qgis_picture.py SPEC.json

SPEC is the one qgis_check.py reads (connection, project, out_dir, size). The PyQGIS
of QGIS 3.22 cannot render its 3D view offscreen, so the oblique view is a 2D map of a
query layer: PostGIS turns each face towards the viewer (ST_Affine: a rotation about
z, then a tilt that lifts points by their height), and the faces are drawn far to near
(painter's order) with the surface layer's own style from the generated project.

Writes SPEC.out_dir/oblique.png; prints a JSON summary; exits 1 when the picture is
blank or QGIS reports an error.
"""

import json
import math
import os
import sys

from qgis.core import (
    QgsApplication,
    QgsDataSourceUri,
    QgsFeatureRequest,
    QgsMapRendererSequentialJob,
    QgsMapSettings,
    QgsProject,
    QgsProperty,
    QgsSymbolLayer,
    QgsVectorLayer,
)
from qgis.PyQt.QtCore import QSize
from qgis.PyQt.QtGui import QColor

BACKGROUND = (255, 255, 255)
# Looking north-north-east, 40 degrees above the horizon.
VIEW_AZIMUTH_DEG = 25.0
ELEVATION_DEG = 40.0


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    QgsApplication.setPrefixPath("/usr", True)
    app = QgsApplication([], False)
    app.initQgis()
    try:
        project = QgsProject.instance()
        if not project.read(spec["project"]):
            raise RuntimeError(f"cannot read {spec['project']}")
        styled = project.mapLayer("tetto_surface")
        if styled is None or not styled.isValid():
            raise RuntimeError("the project has no valid tetto_surface layer")
        cx = styled.extent().center().x()
        cy = styled.extent().center().y()

        t = math.radians(VIEW_AZIMUTH_DEG)
        e = math.radians(ELEVATION_DEG)
        # Rotate so that the view direction is +y, then screen y = depth * sin(e) + z * cos(e).
        a, b = math.cos(t), -math.sin(t)
        d, ee, f = math.sin(t) * math.sin(e), math.cos(t) * math.sin(e), math.cos(e)
        depth = f"(ST_X(ST_Centroid(s.geom)) - {cx}) * {math.sin(t)} + (ST_Y(ST_Centroid(s.geom)) - {cy}) * {math.cos(t)}"
        # Walls are shaded by how squarely they face the light (from the south-south-
        # east, over the viewer's right shoulder), from their Newell normal in plan.
        lx, ly = math.sin(math.radians(150.0)), math.cos(math.radians(150.0))
        normal = (
            "SELECT sum((p.y - p.y1) * (p.z + p.z1)) AS nx, sum((p.z - p.z1) * (p.x + p.x1)) AS ny FROM ("
            " SELECT ST_X(d.geom) AS x, ST_Y(d.geom) AS y, ST_Z(d.geom) AS z,"
            " lead(ST_X(d.geom)) OVER w AS x1, lead(ST_Y(d.geom)) OVER w AS y1, lead(ST_Z(d.geom)) OVER w AS z1"
            " FROM ST_DumpPoints(ST_ExteriorRing(s.geom)) d WINDOW w AS (ORDER BY d.path)) p"
        )
        shade = (
            f"round(150 + 85 * greatest(0, (n.nx * {lx} + n.ny * {ly}) / "
            "nullif(sqrt(n.nx * n.nx + n.ny * n.ny), 0)))::int"
        )
        sql = (
            f"SELECT s.id, s.kind, s.slope, coalesce({shade}, 200) AS shade, "
            f"CASE WHEN s.kind = 'GroundSurface' THEN 1e9 ELSE {depth} END AS depth, "
            f"ST_Force2D(ST_Affine(ST_Translate(s.geom, {-cx}, {-cy}, 0), "
            f"{a}, {b}, 0, {d}, {ee}, {f}, 0, 0, 1, 0, 0, 0))::geometry(Polygon) AS geom "
            f"FROM tetto.surface s CROSS JOIN LATERAL ({normal}) n"
        )
        uri = QgsDataSourceUri()
        uri.setConnection(spec["host"], str(spec["port"]), spec["dbname"], spec["user"], "")
        uri.setDataSource("", f"({sql})", "geom", "", "id")
        layer = QgsVectorLayer(uri.uri(False), "oblique", "postgres")
        if not layer.isValid():
            raise RuntimeError(f"the oblique query layer is not valid: {layer.source()}")
        renderer = styled.renderer().clone()
        # Painter's order replaces the project's symbol levels: far faces first.
        renderer.setUsingSymbolLevels(False)
        renderer.setOrderBy(QgsFeatureRequest.OrderBy([QgsFeatureRequest.OrderByClause("depth", False)]))
        renderer.setOrderByEnabled(True)
        for rule in renderer.rootRule().children():
            if rule.label() == "wall":
                rule.symbol().symbolLayer(0).setDataDefinedProperty(
                    QgsSymbolLayer.PropertyFillColor,
                    QgsProperty.fromExpression('color_rgb("shade", "shade", "shade")'),
                )
        layer.setRenderer(renderer)

        extent = layer.extent()
        extent.grow(4.0)
        settings = QgsMapSettings()
        settings.setLayers([layer])
        settings.setBackgroundColor(QColor(*BACKGROUND))
        size = spec.get("size", [900, 600])
        # Keep the picture's aspect ratio to the data's, within the requested width.
        height = max(200, int(size[0] * extent.height() / extent.width()))
        settings.setOutputSize(QSize(size[0], height))
        settings.setExtent(extent)
        settings.setFlag(QgsMapSettings.Antialiasing, True)
        job = QgsMapRendererSequentialJob(settings)
        job.start()
        job.waitForFinished()
        if job.errors():
            raise RuntimeError("; ".join(f"{x.layerID}: {x.message}" for x in job.errors()))
        image = job.renderedImage()
        png = os.path.join(spec["out_dir"], "oblique.png")
        if not image.save(png, "PNG"):
            raise RuntimeError(f"cannot write {png}")
        bg = QColor(*BACKGROUND).rgb()
        painted = sum(
            1 for y in range(image.height()) for x in range(image.width()) if image.pixel(x, y) != bg
        )
        share = painted / (image.width() * image.height())
        if share < 0.05:
            raise RuntimeError(f"the oblique picture is blank ({painted} pixels painted)")
        print(json.dumps({"png": png, "painted_share": round(share, 3), "features": layer.featureCount()}))
    except RuntimeError as err:
        print(json.dumps({"error": str(err)}))
        app.exitQgis()
        sys.exit(1)
    app.exitQgis()


if __name__ == "__main__":
    main()
