"""Opens tetto's results in QGIS (PyQGIS, headless) and checks what a user would see.

Run by tests/qgis_client.rs with /usr/bin/python3 and QT_QPA_PLATFORM=offscreen:

    qgis_check.py SPEC.json

SPEC holds the connection keywords (host, port, dbname, user), the project path written
by `tetto qgis-project`, the expected counts, probe points and an output directory.
Checks, each failing with a message naming the layer:

1. tetto.building and tetto.surface load straight from PostGIS with the right
   geometry type, feature count and attribute names;
2. the project reads back (QgsProject.read): CRS, the four layers valid, types,
   counts, refresh on notification, the renderers, 3D renderers on building and surface;
3. the project's layers render to a PNG that is not blank, and probe points on roofs
   show their slope class colour;
4. `NOTIFY qgis` on the database repaints every project layer (and nothing does
   before it).

Prints a JSON summary on stdout; exits 1 on the first failed check.
"""

import json
import os
import sys
import time

from qgis.core import (
    QgsApplication,
    QgsDataSourceUri,
    QgsMapRendererSequentialJob,
    QgsMapSettings,
    QgsPointXY,
    QgsProject,
    QgsProviderRegistry,
    QgsReadWriteContext,
    QgsRectangle,
    QgsVectorLayer,
    QgsWkbTypes,
)
try:
    from qgis._3d import Qgs3D
except ImportError:  # QGIS built without 3D
    Qgs3D = None
from qgis.PyQt.QtCore import QEventLoop, QSize, QTimer
from qgis.PyQt.QtGui import QColor, QImage
from qgis.PyQt.QtXml import QDomDocument

BACKGROUND = (255, 255, 255)


class CheckFailed(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise CheckFailed(msg)


def db_layer(spec, table, key, wkb):
    uri = QgsDataSourceUri()
    uri.setConnection(spec["host"], str(spec["port"]), spec["dbname"], spec["user"], "")
    uri.setDataSource("tetto", table, "geom", "", key)
    return QgsVectorLayer(uri.uri(False), table, "postgres")


def check_layer(layer, what, wkb, count, fields):
    check(layer is not None, f"{what}: layer missing")
    check(layer.isValid(), f"{what}: layer is not valid ({layer.source()})")
    check(
        layer.wkbType() == wkb,
        f"{what}: geometry type {QgsWkbTypes.displayString(layer.wkbType())}, "
        f"expected {QgsWkbTypes.displayString(wkb)}",
    )
    n = layer.featureCount()
    check(n == count, f"{what}: {n} features, expected {count}")
    names = [f.name() for f in layer.fields()]
    missing = [f for f in fields if f not in names]
    check(not missing, f"{what}: attributes {missing} missing from {names}")
    # featureCount() may come from statistics: iterate to be sure the rows are there.
    seen = sum(1 for f in layer.getFeatures() if f.hasGeometry())
    check(seen == count, f"{what}: {seen} features with geometry read, expected {count}")


def render(layers, extent, crs, path, size):
    settings = QgsMapSettings()
    settings.setLayers(layers)
    settings.setDestinationCrs(crs)
    settings.setBackgroundColor(QColor(*BACKGROUND))
    settings.setOutputSize(QSize(*size))
    settings.setExtent(extent)
    settings.setFlag(QgsMapSettings.Antialiasing, True)
    job = QgsMapRendererSequentialJob(settings)
    job.start()
    job.waitForFinished()
    for err in job.errors():
        raise CheckFailed(f"render: {err.layerID}: {err.message}")
    image = job.renderedImage()
    check(image.save(path, "PNG"), f"render: cannot write {path}")
    return settings, QImage(path)


def painted_pixels(image):
    bg = QColor(*BACKGROUND).rgb()
    n = 0
    for y in range(image.height()):
        for x in range(image.width()):
            if image.pixel(x, y) != bg:
                n += 1
    return n


def spin(seconds):
    """Runs the Qt event loop for a while (notifications arrive as queued signals)."""
    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec_()


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    QgsApplication.setPrefixPath("/usr", True)
    app = QgsApplication([], False)
    app.initQgis()
    if Qgs3D is not None:
        # Registers the 3D renderer types, as the QGIS application does at start.
        Qgs3D.initialize()
    summary = {}
    try:
        exp = spec["expected"]
        building_fields = ["footprint_id", "ref", "lod", "roof_type", "h_70p", "valid"]
        surface_fields = ["id", "footprint_id", "kind", "slope", "azimuth", "area"]

        # 1. Straight from the database.
        b = db_layer(spec, "building", "footprint_id", QgsWkbTypes.MultiPolygonZ)
        check_layer(b, "db tetto.building", QgsWkbTypes.MultiPolygonZ, exp["buildings"], building_fields)
        s = db_layer(spec, "surface", "id", QgsWkbTypes.PolygonZ)
        check_layer(s, "db tetto.surface", QgsWkbTypes.PolygonZ, exp["surfaces"], surface_fields)

        # 2. From the generated project.
        project = QgsProject.instance()
        check(project.read(spec["project"]), f"project: QgsProject.read({spec['project']}) failed")
        crs = project.crs()
        check(crs.isValid(), "project: CRS is not valid")
        check(crs.authid() == spec["authid"], f"project: CRS {crs.authid()}, expected {spec['authid']}")
        layers = {lid: project.mapLayer(lid) for lid in
                  ["tetto_building", "tetto_surface", "tetto_roof_solar", "tetto_footprint"]}
        check_layer(layers["tetto_building"], "project building", QgsWkbTypes.MultiPolygonZ,
                    exp["buildings"], building_fields)
        check_layer(layers["tetto_surface"], "project surface", QgsWkbTypes.PolygonZ,
                    exp["surfaces"], surface_fields)
        check_layer(layers["tetto_roof_solar"], "project roof_solar", QgsWkbTypes.PolygonZ,
                    exp["roofs"], ["id", "slope", "azimuth", "roof_type"])
        check_layer(layers["tetto_footprint"], "project footprint", QgsWkbTypes.MultiPolygon,
                    exp["buildings"], ["id", "ref"])
        # No detection ran on these databases: the layer opens, empty.
        check_layer(project.mapLayer("tetto_footprint_change"), "project footprint_change",
                    QgsWkbTypes.MultiPolygon, 0, ["id", "kind", "footprint_id", "building_points"])
        for lid, layer in layers.items():
            check(layer.isRefreshOnNotifyEnabled(), f"{lid}: refresh on notification is off")
            check(layer.refreshOnNotifyMessage() == "", f"{lid}: refresh message filter set")
            check("password" not in layer.source(), f"{lid}: the source names a password")
            check(layer.crs().authid() == spec["authid"], f"{lid}: CRS {layer.crs().authid()}")
        for lid in ["tetto_building", "tetto_surface"]:
            r3d = layers[lid].renderer3D()
            check(r3d is not None, f"{lid}: no 3D renderer")
            check(r3d.type() == "vector", f"{lid}: 3D renderer type {r3d.type()}")
            # PyQGIS hands out the abstract base class: read the symbol back from XML.
            doc = QDomDocument()
            elem = doc.createElement("renderer-3d")
            r3d.writeXml(elem, QgsReadWriteContext())
            sym = elem.firstChildElement("symbol")
            check(sym.attribute("type") == "polygon", f"{lid}: 3D symbol is not a polygon symbol")
            clamping = sym.firstChildElement("data").attribute("alt-clamping")
            check(clamping == "absolute", f"{lid}: altitude clamping {clamping!r}, expected absolute")
        surface_renderer = layers["tetto_surface"].renderer()
        check(surface_renderer.type() == "RuleRenderer",
              f"tetto_surface: renderer {surface_renderer.type()}, expected rule-based")
        labels = [r.label() for r in surface_renderer.rootRule().children()]
        check("wall" in labels and "ground" in labels, f"tetto_surface: rules {labels}")
        solar_renderer = layers["tetto_roof_solar"].renderer()
        check(solar_renderer.type() == "graduatedSymbol",
              f"tetto_roof_solar: renderer {solar_renderer.type()}, expected graduated")
        check(len(solar_renderer.ranges()) == 6, "tetto_roof_solar: expected 6 azimuth ranges")
        summary["layers"] = {lid: l.featureCount() for lid, l in layers.items()}
        view = project.viewSettings().defaultViewExtent()
        data = layers["tetto_footprint"].extent()
        check(not view.isEmpty() and view.contains(data),
              f"project: default view {view.toString()} does not show the data {data.toString()}")

        # 3. Render what the project shows (its checked layers) over the data.
        root = project.layerTreeRoot()
        shown = [l for l in project.layerTreeRoot().layerOrder()
                 if root.findLayer(l.id()).isVisible()]
        check([l.id() for l in shown] == ["tetto_surface", "tetto_footprint"],
              f"project: visible layers {[l.id() for l in shown]}")
        extent = QgsRectangle(layers["tetto_footprint"].extent())
        extent.grow(5.0)
        png = os.path.join(spec["out_dir"], spec.get("png_name", "map.png"))
        size = spec.get("size", [600, 450])
        settings, image = render(shown, extent, crs, png, size)
        painted = painted_pixels(image)
        share = painted / (image.width() * image.height())
        check(share > 0.05, f"render: only {painted} of {image.width() * image.height()} pixels painted")
        summary["painted_share"] = round(share, 3)
        summary["visible_area"] = settings.visibleExtent().area()
        m2p = settings.mapToPixel()
        probes = []
        for probe in spec.get("probes", []):
            p = m2p.transform(QgsPointXY(probe["x"], probe["y"]))
            c = QColor(image.pixel(int(p.x()), int(p.y())))
            got = [c.red(), c.green(), c.blue()]
            want = probe["rgb"]
            check(all(abs(g - w) <= 8 for g, w in zip(got, want)),
                  f"render: at ({probe['x']}, {probe['y']}) ({probe['what']}) colour {got}, expected {want}")
            probes.append({"what": probe["what"], "rgb": got})
        summary["probes"] = probes
        summary["png"] = png

        # 4. `NOTIFY qgis` (what the worker sends after each batch) repaints every layer.
        repaints = {lid: 0 for lid in layers}
        for lid, layer in layers.items():
            layer.repaintRequested.connect(lambda *_, lid=lid: repaints.__setitem__(lid, repaints[lid] + 1))
        spin(1.0)  # the provider's LISTEN starts in its own thread
        check(not any(repaints.values()), f"notify: repaints before any NOTIFY: {repaints}")
        conn = QgsProviderRegistry.instance().providerMetadata("postgres").createConnection(
            layers["tetto_building"].source(), {})
        conn.executeSql("NOTIFY qgis, 'batch committed'")
        deadline = time.monotonic() + 10.0
        while not all(repaints.values()) and time.monotonic() < deadline:
            spin(0.1)
        check(all(repaints.values()), f"notify: layers not repainted after NOTIFY qgis: {repaints}")
        summary["repaints"] = repaints
    except CheckFailed as e:
        print(json.dumps({"error": str(e)}))
        app.exitQgis()
        sys.exit(1)
    print(json.dumps(summary))
    app.exitQgis()


if __name__ == "__main__":
    main()
