// tetto's viewer: the run's 3D Tiles (served by `tetto view` from PostGIS) in CesiumJS.
// Offline by design: no base map, no terrain, no Cesium ion token. The globe is hidden
// (heights are the database's, not the ellipsoid's, so a globe would cut the bases).
// `window.tetto` is the handle the browser test drives.
"use strict";

const PALETTES = {
  roof_type: [
    ["flat", "#4e79a7"], ["gable", "#f28e2b"], ["hip", "#59a14f"], ["shed", "#edc948"],
    ["pyramid", "#b07aa1"], ["complex", "#e15759"],
  ],
  lod: [["2.2", "#2166ac"], ["1.3", "#f4a582"], ["1.2", "#b2182b"]],
  // Upper bounds: RMSE in metres, height above the ground in metres.
  rmse: [[0.1, "#1a9850"], [0.2, "#91cf60"], [0.3, "#fee08b"], [0.5, "#fc8d59"], [Infinity, "#d73027"]],
  height: [[5, "#ffffcc"], [10, "#a1dab4"], [20, "#41b6c4"], [40, "#2c7fb8"], [Infinity, "#253494"]],
};
const NONE = "#bab0ac";

function style(colouring) {
  const p = PALETTES[colouring];
  if (!p) return undefined;
  let conditions;
  if (colouring === "rmse" || colouring === "height") {
    conditions = [[`\${${colouring}} < 0`, `color('${NONE}')`]].concat(
      p.map(([top, c]) => [top === Infinity ? "true" : `\${${colouring}} < ${top}`, `color('${c}')`]));
  } else {
    conditions = p.map(([v, c]) => [`\${${colouring}} === '${v}'`, `color('${c}')`]);
    conditions.push(["true", `color('${NONE}')`]);
  }
  return new Cesium.Cesium3DTileStyle({ color: { conditions } });
}

function legend(colouring) {
  const el = document.getElementById("legend");
  const p = PALETTES[colouring];
  if (!p) {
    el.innerHTML = '<span style="background:#9e291a"></span>roof<span style="background:#e6e0d1"></span>wall';
    return;
  }
  const label = (v, i) => (typeof v === "number"
    ? (v === Infinity ? `≥ ${p[i - 1][0]}` : `< ${v}`) + (colouring === "rmse" || colouring === "height" ? " m" : "")
    : v);
  el.innerHTML = p.map(([v, c], i) => `<span style="background:${c}"></span>${label(v, i)}`).join("");
}

const PROPERTIES = ["ref", "footprint_id", "lod", "roof_type", "rmse", "h_max", "height", "lod_reason"];

function showInfo(feature) {
  const el = document.getElementById("info");
  if (!feature) {
    el.textContent = "No building there.";
    return null;
  }
  const values = {};
  for (const name of PROPERTIES) {
    const v = feature.getProperty(name);
    values[name] = typeof v === "number" ? (v === -9999 ? null : Math.round(v * 1000) / 1000) : (v === "" ? null : v);
  }
  const rows = PROPERTIES.map((n) => `<tr><td>${n}</td><td>${values[n] ?? "–"}</td></tr>`).join("");
  el.innerHTML = `<table>${rows}</table>`;
  el.dataset.ref = values.ref;
  return values;
}

async function main() {
  const viewer = new Cesium.Viewer("globe", {
    baseLayer: false,
    baseLayerPicker: false,
    geocoder: false,
    timeline: false,
    animation: false,
    sceneModePicker: false,
    navigationHelpButton: false,
    fullscreenButton: false,
    infoBox: false,
    selectionIndicator: false,
    terrainProvider: new Cesium.EllipsoidTerrainProvider(),
    contextOptions: { webgl: { preserveDrawingBuffer: true } },
  });
  const scene = viewer.scene;
  scene.globe.show = false;
  scene.skyBox.show = false;
  scene.skyAtmosphere.show = false;
  scene.sun.show = false;
  scene.moon.show = false;
  scene.backgroundColor = Cesium.Color.WHITE;
  viewer.cesiumWidget.creditContainer.style.display = "none";

  const tileset = await Cesium.Cesium3DTileset.fromUrl("/tiles/tileset.json");
  tileset.colorBlendMode = Cesium.Cesium3DTileColorBlendMode.REPLACE;
  scene.primitives.add(tileset);
  await viewer.zoomTo(tileset, new Cesium.HeadingPitchRange(0.0, -0.9, 0));

  const select = document.getElementById("colouring");
  const colour = (name) => {
    select.value = name;
    tileset.style = style(name);
    legend(name);
  };
  select.addEventListener("change", () => colour(select.value));
  colour("kind");

  const handler = new Cesium.ScreenSpaceEventHandler(scene.canvas);
  const pickAt = (position) => {
    const picked = scene.pick(position);
    return showInfo(picked instanceof Cesium.Cesium3DTileFeature ? picked : null);
  };
  handler.setInputAction((click) => pickAt(click.position), Cesium.ScreenSpaceEventType.LEFT_CLICK);

  // Looks straight down on a building from `above` metres over its top (default 1.5
  // times its footprint's size, at least 40 m).
  const search = async (ref, above) => {
    const response = await fetch(`/api/building?ref=${encodeURIComponent(ref)}`);
    if (!response.ok) {
      document.getElementById("info").textContent = `No building ${ref}.`;
      return null;
    }
    const b = await response.json();
    viewer.camera.setView({
      destination: Cesium.Cartesian3.fromDegrees(b.lon, b.lat, b.z_max + (above ?? Math.max(40, 1.5 * b.size_m))),
      orientation: { heading: 0, pitch: -Cesium.Math.PI_OVER_TWO, roll: 0 },
    });
    await settled();
    return b;
  };
  document.getElementById("search").addEventListener("submit", async (e) => {
    e.preventDefault();
    const b = await search(document.getElementById("ref").value.trim());
    if (b) pickAt(new Cesium.Cartesian2(scene.canvas.clientWidth / 2, scene.canvas.clientHeight / 2));
  });

  // Resolves once the tiles in view are loaded and drawn: `tilesLoaded` over three
  // rendered frames in a row (it is also true before the first request goes out).
  const settled = () => new Promise((resolve) => {
    let stable = 0;
    const check = () => {
      scene.render();
      stable = tileset.tilesLoaded ? stable + 1 : 0;
      if (stable >= 3) resolve();
      else setTimeout(check, 100);
    };
    setTimeout(check, 100);
  });
  await new Promise((resolve) => {
    tileset.initialTilesLoaded.addEventListener(resolve);
    setTimeout(resolve, 60000);
  });
  await settled();

  window.tetto = {
    viewer, tileset, colour, search, settled,
    // The canvas' pixels as [r, g, b] triples, every `step`th pixel of every `step`th
    // row, of the whole canvas or of the centre square `centre` pixels wide.
    pixels(step = 4, centre = 0) {
      scene.render();
      const c = scene.canvas;
      const copy = document.createElement("canvas");
      copy.width = c.width;
      copy.height = c.height;
      const ctx = copy.getContext("2d");
      ctx.drawImage(c, 0, 0);
      const data = ctx.getImageData(0, 0, c.width, c.height).data;
      const out = [];
      const [x0, x1, y0, y1] = centre > 0
        ? [(c.width - centre) >> 1, (c.width + centre) >> 1, (c.height - centre) >> 1, (c.height + centre) >> 1]
        : [0, c.width, 0, c.height];
      for (let y = y0; y < y1; y += step) {
        for (let x = x0; x < x1; x += step) {
          const i = (y * c.width + x) * 4;
          out.push([data[i], data[i + 1], data[i + 2]]);
        }
      }
      return out;
    },
    clickCentre() {
      const c = scene.canvas;
      return pickAt(new Cesium.Cartesian2(c.clientWidth / 2, c.clientHeight / 2));
    },
    ready: true,
  };
}

main().catch((e) => {
  document.getElementById("info").textContent = `Could not load the tiles: ${e}`;
  console.error(e);
  window.tetto = { ready: false, error: String(e) };
});
