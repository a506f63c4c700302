//! `tetto view`: a local web page over the database. CesiumJS (vendored from the npm
//! registry by `scripts/deps.sh`, `viewer/package-lock.json`) draws the buildings as 3D
//! Tiles that this server builds from PostGIS when first asked and keeps in memory
//! until the workers store new results: they `NOTIFY qgis`, which drops the cache, so a
//! building rebuilt after a footprint edit shows on the next reload.
//!
//! Routes: `/` and `/app.js` (the page, compiled in), `/cesium/...` (the CesiumJS
//! build), `/tiles/tileset.json` and `/tiles/content/*.glb`, and
//! `/api/building?ref=...` (a building's attributes and where to look from, for the
//! search box).

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use bytes::Bytes;
use clap::Args;
use tower_http::services::ServeDir;

use super::export_3dtiles::build_tileset;
use super::{runtime, Global};
use crate::db::connect::forward_notifications;
use crate::db::export::ExportFilter;
use crate::db::DbTarget;

const INDEX_HTML: &str = include_str!("../../viewer/index.html");
const APP_JS: &str = include_str!("../../viewer/app.js");
const VIEW_BUILDING: &str = include_str!("../../sql/view_building.sql");
const VIEW_LISTEN: &str = include_str!("../../sql/view_listen.sql");

/// Where `scripts/deps.sh` puts the CesiumJS build.
const CESIUM_DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/viewer/node_modules/cesium/Build/Cesium"
);

#[derive(Debug, Args)]
pub(crate) struct ViewArgs {
    /// Port to serve on (0: any free one; the address is printed).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// Address to serve on; 0.0.0.0 shows the page to the network.
    #[arg(long, default_value = "127.0.0.1")]
    bind: IpAddr,
    /// The CesiumJS build directory (holding Cesium.js).
    #[arg(long, value_name = "DIR", env = "TETTO_CESIUM", default_value = CESIUM_DIR)]
    cesium: PathBuf,
    /// LoD to show: 1.2, 1.3 or 2.2 (default: each building's best).
    #[arg(long, value_parser = ["1.2", "1.3", "2.2"])]
    lod: Option<String>,
    /// Most buildings in one tile.
    #[arg(long, default_value_t = 250, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    max_per_tile: u32,
}

/// The built tiles: `tileset.json` and the contents by URI.
struct Tiles {
    tileset: Bytes,
    content: HashMap<String, Bytes>,
}

struct ViewState {
    target: DbTarget,
    lod: Option<String>,
    max_per_tile: usize,
    /// `None` until first asked and after every NOTIFY.
    cache: tokio::sync::Mutex<Option<Arc<Tiles>>>,
}

impl ViewState {
    /// The cached tiles, built first if there are none (one build at a time: the
    /// requests that arrive meanwhile wait for it).
    async fn tiles(&self) -> anyhow::Result<Arc<Tiles>> {
        let mut cache = self.cache.lock().await;
        if let Some(t) = cache.as_ref() {
            return Ok(t.clone());
        }
        let started = Instant::now();
        let mut client = self.target.connect().await?;
        let mut content = HashMap::new();
        let mut keep = |uri: &str, bytes: &[u8]| -> anyhow::Result<()> {
            content.insert(uri.to_string(), Bytes::copy_from_slice(bytes));
            Ok(())
        };
        let (tileset, summary) = build_tileset(
            &mut client,
            &ExportFilter::default(),
            self.lod.as_deref(),
            self.max_per_tile,
            &mut keep,
            &|_| {},
        )
        .await?;
        tracing::info!(
            buildings = summary.buildings,
            tiles = summary.tiles,
            ms = started.elapsed().as_millis() as u64,
            "tiles built"
        );
        let tiles = Arc::new(Tiles {
            tileset: Bytes::from(serde_json::to_vec(&tileset)?),
            content,
        });
        *cache = Some(tiles.clone());
        Ok(tiles)
    }
}

pub(crate) fn run(global: &Global, args: ViewArgs) -> anyhow::Result<ExitCode> {
    if !args.cesium.join("Cesium.js").is_file() {
        anyhow::bail!(
            "CesiumJS is not at {}: scripts/deps.sh installs it (npm ci in viewer/), or pass --cesium DIR",
            args.cesium.display()
        );
    }
    let target = global.target()?;
    runtime()?.block_on(async {
        // Fail at the door when the database is not there or not migrated.
        let client = target.connect().await?;
        crate::db::import::database_srid(&client).await?;
        drop(client);
        let state = Arc::new(ViewState {
            target,
            lod: args.lod.clone(),
            max_per_tile: args.max_per_tile as usize,
            cache: tokio::sync::Mutex::new(None),
        });
        let app = Router::new()
            .route("/", get(|| async { Html(INDEX_HTML) }))
            .route(
                "/app.js",
                get(|| async { ([(header::CONTENT_TYPE, "text/javascript")], APP_JS) }),
            )
            // No icon, and no 404 in the browser's console for it.
            .route("/favicon.ico", get(|| async { StatusCode::NO_CONTENT }))
            .route("/tiles/tileset.json", get(tileset))
            .route("/tiles/content/{name}", get(content))
            .route("/api/building", get(building))
            .nest_service("/cesium", ServeDir::new(&args.cesium))
            .layer(axum::middleware::map_response(no_store))
            .with_state(state.clone());
        let listener = tokio::net::TcpListener::bind(SocketAddr::new(args.bind, args.port))
            .await
            .with_context(|| format!("listening on {}:{}", args.bind, args.port))?;
        let addr = listener.local_addr()?;
        println!("tetto view: http://{addr}/ (Ctrl-C stops)");
        tokio::spawn(drop_cache_on_notify(state));
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
            .context("serving")?;
        anyhow::Ok(ExitCode::SUCCESS)
    })
}

/// Every answer is asked again on a reload: the tiles change when the results do.
async fn no_store(mut r: Response) -> Response {
    r.headers_mut().insert(
        header::CACHE_CONTROL,
        header::HeaderValue::from_static("no-store"),
    );
    r
}

fn failure(e: anyhow::Error) -> Response {
    tracing::warn!(error = format!("{e:#}"), "view request failed");
    (StatusCode::INTERNAL_SERVER_ERROR, format!("{e:#}")).into_response()
}

async fn tileset(State(state): State<Arc<ViewState>>) -> Response {
    match state.tiles().await {
        Ok(t) => (
            [(header::CONTENT_TYPE, "application/json")],
            t.tileset.clone(),
        )
            .into_response(),
        Err(e) => failure(e),
    }
}

async fn content(State(state): State<Arc<ViewState>>, Path(name): Path<String>) -> Response {
    match state.tiles().await {
        Ok(t) => match t.content.get(&format!("content/{name}")) {
            Some(b) => ([(header::CONTENT_TYPE, "model/gltf-binary")], b.clone()).into_response(),
            None => (StatusCode::NOT_FOUND, format!("no tile {name}")).into_response(),
        },
        Err(e) => failure(e),
    }
}

#[derive(serde::Deserialize)]
struct RefQuery {
    #[serde(rename = "ref")]
    reference: String,
}

async fn building(State(state): State<Arc<ViewState>>, Query(q): Query<RefQuery>) -> Response {
    let found = async {
        let client = state.target.connect().await?;
        let row = client
            .query_opt(VIEW_BUILDING, &[&q.reference])
            .await
            .context("finding the building")?;
        anyhow::Ok(row.map(|r| {
            serde_json::json!({
                "ref": r.get::<_, String>(0),
                "footprint_id": r.get::<_, i64>(1),
                "lod": r.get::<_, String>(2),
                "roof_type": r.get::<_, Option<String>>(3),
                "rmse": r.get::<_, Option<f64>>(4),
                "h_max": r.get::<_, Option<f64>>(5),
                "lod_reason": r.get::<_, Option<String>>(6),
                "lon": r.get::<_, f64>(7),
                "lat": r.get::<_, f64>(8),
                "z_max": r.get::<_, f64>(9),
                "size_m": r.get::<_, f64>(10),
            })
        }))
    };
    match found.await {
        Ok(Some(b)) => axum::Json(b).into_response(),
        Ok(None) => (
            StatusCode::NOT_FOUND,
            format!("no building {}", q.reference),
        )
            .into_response(),
        Err(e) => failure(e),
    }
}

/// LISTENs on `qgis` and drops the tile cache on every notification, reconnecting
/// after a lost connection (and dropping the cache then too: a notification may have
/// been missed).
async fn drop_cache_on_notify(state: Arc<ViewState>) {
    loop {
        match state.target.connect_raw().await {
            Ok((client, connection)) => {
                let (driver, mut rx) = forward_notifications(connection);
                match client.batch_execute(VIEW_LISTEN).await {
                    Ok(()) => {
                        *state.cache.lock().await = None;
                        while rx.recv().await.is_some() {
                            *state.cache.lock().await = None;
                            tracing::info!(
                                "results stored: the tiles are rebuilt on the next request"
                            );
                        }
                    }
                    Err(e) => tracing::warn!(error = %e, "LISTEN qgis failed"),
                }
                driver.abort();
            }
            Err(e) => tracing::warn!(error = %e, "the viewer's LISTEN connection failed"),
        }
        tokio::time::sleep(Duration::from_secs(2)).await;
    }
}
