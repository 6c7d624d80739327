//! lumos studio (`lumos serve`): a local web application that previews a scene live with the
//! combined equation of the lighting notes in WebGL2 and renders it progressively with the
//! path tracers of lumos-core on the same machine (docs/studio.md).
//!
//! The server is axum on tokio. Its page is three files embedded in the binary (`assets/`,
//! or read from `LUMOS_STUDIO_ASSETS` when that names a folder, for working on them). The
//! scene lives in a [`session::Session`] behind a lock; renders run on their own thread
//! ([`job`]) and reach the page as Server-Sent Events. Every request passes [`guard`] first:
//! the token, the `Host` (DNS rebinding) and the `Origin` (cross-site requests).

pub mod guard;
pub mod job;
pub mod model;
pub mod session;

use axum::body::Bytes;
use axum::extract::{DefaultBodyLimit, Path as UrlPath, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::SceneError;
use serde_json::{json, Value};
use session::Session;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};
use tokio_stream::wrappers::WatchStream;
use tokio_stream::StreamExt;

/// A lock's guard even after a thread panicked holding it: every writer replaces whole values,
/// so what the lock holds is never half-written, and the server goes on.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// [`lock`] for reading a [`RwLock`].
pub(crate) fn read<T>(l: &RwLock<T>) -> RwLockReadGuard<'_, T> {
    l.read().unwrap_or_else(PoisonError::into_inner)
}

/// [`lock`] for writing a [`RwLock`].
pub(crate) fn write<T>(l: &RwLock<T>) -> RwLockWriteGuard<'_, T> {
    l.write().unwrap_or_else(PoisonError::into_inner)
}

/// The largest request body taken (an uploaded scene or mesh).
pub const BODY_LIMIT: usize = 64 << 20;

/// The most samples per pixel a studio render takes.
const MAX_SPP: u64 = 1 << 16;

/// How `lumos serve` was started.
#[derive(Clone, Debug)]
pub struct Options {
    /// The scene to open (a file or a built-in name); the Cornell box when `None`.
    pub scene: Option<String>,
    /// Address to bind.
    pub host: String,
    /// Port (0: any free port).
    pub port: u16,
    /// A token every request must carry (required for a non-loopback host).
    pub token: Option<String>,
}

/// What every handler shares.
pub struct AppState {
    session: Arc<RwLock<Session>>,
    /// The preview model of the session's scene and its images (made again at each change).
    preview: Mutex<(Value, Vec<Arc<lumos_core::texture::TextureImage>>)>,
    jobs: Arc<job::Jobs>,
    /// A folder for uploaded files.
    uploads: PathBuf,
    assets: Option<PathBuf>,
}

type Shared = Arc<AppState>;

/// An error answer: a status and `{"error": message}`.
struct Fail(StatusCode, String);

impl IntoResponse for Fail {
    fn into_response(self) -> Response {
        (self.0, Json(json!({"error": self.1}))).into_response()
    }
}

impl From<SceneError> for Fail {
    fn from(e: SceneError) -> Fail {
        Fail(StatusCode::BAD_REQUEST, e.to_string())
    }
}

/// True for a file name the studio opens: a scene (.json, .xml, .gltf, .glb) or a mesh (.obj, .ply).
fn openable(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    matches!(ext.as_deref(), Some("json" | "xml" | "gltf" | "glb" | "obj" | "ply"))
}

/// Opens `scene` as `lumos render` would: a file when one exists (or the name looks like one),
/// else a built-in scene.
pub fn open(scene: &str) -> Result<Session, SceneError> {
    let path = Path::new(scene);
    if path.exists() || openable(path) {
        return Session::file(path);
    }
    Session::builtin(scene)
}

/// Why the studio could not start or went on.
#[derive(Debug)]
pub enum ServeError {
    /// The options (a usage error).
    Usage(String),
    /// The scene to open.
    Scene(SceneError),
    /// The machine: the port, threads, the upload folder.
    Runtime(String),
}

/// Serves the studio until the process is stopped. `ready` is called with the bound address
/// once requests are taken (the CLI prints the URL there).
pub fn serve(options: Options, ready: impl FnOnce(SocketAddr)) -> Result<(), ServeError> {
    let loopback = guard::is_loopback(&options.host);
    if !loopback && options.token.is_none() {
        return Err(ServeError::Usage(format!("--host {} is not a loopback address: other machines could reach the studio; give --token", options.host)));
    }
    let session = open(options.scene.as_deref().unwrap_or("cornell-box")).map_err(ServeError::Scene)?;
    let uploads = std::env::temp_dir().join(format!("lumos-studio-{}", std::process::id()));
    std::fs::create_dir_all(&uploads).map_err(|e| ServeError::Runtime(format!("{}: cannot make the upload folder: {e}", uploads.display())))?;
    let assets = std::env::var_os("LUMOS_STUDIO_ASSETS").map(PathBuf::from).filter(|p| p.is_dir());
    let preview = model::preview(&session);
    let state = Arc::new(AppState { session: Arc::new(RwLock::new(session)), preview: Mutex::new(preview), jobs: Arc::new(job::Jobs::default()), uploads, assets });
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().map_err(|e| ServeError::Runtime(format!("cannot start the server's threads: {e}")))?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind((options.host.as_str(), options.port)).await.map_err(|e| ServeError::Runtime(format!("cannot listen on {}:{}: {e}", options.host, options.port)))?;
        let addr = listener.local_addr().map_err(|e| ServeError::Runtime(e.to_string()))?;
        let guard = Arc::new(guard::Guard::new(&options.host, addr.port(), options.token.clone()));
        let app = router(state).layer(axum::middleware::from_fn_with_state(guard, guard::check));
        ready(addr);
        axum::serve(listener, app).await.map_err(|e| ServeError::Runtime(format!("the server stopped: {e}")))
    })
}

/// The routes (the guard is layered on by [`serve`]).
pub fn router(state: Shared) -> Router {
    Router::new()
        .route("/", get(|s: State<Shared>| asset(s, "index.html")))
        .route("/studio.js", get(|s: State<Shared>| asset(s, "studio.js")))
        .route("/studio.css", get(|s: State<Shared>| asset(s, "studio.css")))
        .route("/api/scenes", get(|| async { Json(json!({"builtins": lumos_scene::builtin::names().collect::<Vec<_>>()})) }))
        .route("/api/scene", get(scene))
        .route("/api/open", post(open_builtin))
        .route("/api/upload", post(upload))
        .route("/api/edit", post(edit))
        .route("/api/mesh/{index}", get(mesh))
        .route("/api/texture/{index}", get(texture))
        .route("/api/render", post(start_render))
        .route("/api/render/stop", post(stop_render))
        .route("/api/render/events", get(events))
        .route("/api/render.png", get(|s: State<Shared>| render_image(s, "png")))
        .route("/api/render.exr", get(|s: State<Shared>| render_image(s, "exr")))
        .route("/files/{*path}", get(file))
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .with_state(state)
}

const INDEX_HTML: &str = include_str!("../assets/index.html");
const STUDIO_JS: &str = include_str!("../assets/studio.js");
const STUDIO_CSS: &str = include_str!("../assets/studio.css");

async fn asset(State(state): State<Shared>, name: &'static str) -> Response {
    let kind = match name.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        _ => "text/css; charset=utf-8",
    };
    let body = match &state.assets {
        Some(dir) => std::fs::read_to_string(dir.join(name)).unwrap_or_default(),
        None => match name {
            "index.html" => INDEX_HTML,
            "studio.js" => STUDIO_JS,
            _ => STUDIO_CSS,
        }
        .to_string(),
    };
    ([(header::CONTENT_TYPE, kind), (header::CACHE_CONTROL, "no-store")], body).into_response()
}

/// Runs blocking work (scene loading, BVH builds, waiting for a render to stop) off the
/// async threads.
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, Fail> {
    tokio::task::spawn_blocking(f).await.map_err(|e| Fail(StatusCode::INTERNAL_SERVER_ERROR, format!("internal error: {e}")))
}

/// `{label, desc, preview}` of the current scene.
fn scene_answer(state: &AppState) -> Value {
    let session = read(&state.session);
    let preview = lock(&state.preview);
    json!({"label": session.label, "desc": session.desc, "preview": preview.0, "notes": session.loaded.notes})
}

async fn scene(State(state): State<Shared>) -> Json<Value> {
    Json(scene_answer(&state))
}

/// Makes `session` the open scene (stopping any render).
fn replace(state: &AppState, session: Session) {
    state.jobs.stop();
    let preview = model::preview(&session);
    *write(&state.session) = session;
    *lock(&state.preview) = preview;
}

async fn open_builtin(State(state): State<Shared>, body: Bytes) -> Result<Json<Value>, Fail> {
    let v: Value = serde_json::from_slice(&body).map_err(|e| Fail(StatusCode::BAD_REQUEST, format!("expected a JSON body {{\"builtin\": NAME}}: {e}")))?;
    let name = v.get("builtin").and_then(Value::as_str).ok_or_else(|| Fail(StatusCode::BAD_REQUEST, "expected {\"builtin\": NAME}".into()))?.to_string();
    let s = state.clone();
    blocking(move || {
        let session = Session::builtin(&name)?;
        replace(&s, session);
        Ok(Json(scene_answer(&s)))
    })
    .await?
}

async fn upload(State(state): State<Shared>, Query(q): Query<HashMap<String, String>>, body: Bytes) -> Result<Json<Value>, Fail> {
    let name = q.get("name").map(|n| n.rsplit(['/', '\\']).next().unwrap_or("").to_string()).filter(|n| !n.is_empty() && n != "." && n != "..");
    let name = name.ok_or_else(|| Fail(StatusCode::BAD_REQUEST, "expected ?name=FILE.ext naming the uploaded file".into()))?;
    if !openable(Path::new(&name)) {
        return Err(Fail(StatusCode::UNSUPPORTED_MEDIA_TYPE, format!("{name}: expected a scene (.json, .xml, .gltf, .glb) or a mesh (.obj, .ply)")));
    }
    let s = state.clone();
    blocking(move || {
        // Each upload in a folder of its own, so that files of different uploads never mix.
        let dir = s.uploads.join(format!("{}", std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos())));
        std::fs::create_dir_all(&dir).map_err(|e| Fail(StatusCode::INTERNAL_SERVER_ERROR, format!("cannot store the upload: {e}")))?;
        let path = dir.join(&name);
        std::fs::write(&path, &body).map_err(|e| Fail(StatusCode::INTERNAL_SERVER_ERROR, format!("cannot store the upload: {e}")))?;
        // Errors name the file as the user knows it, not the upload folder.
        let session = Session::file(&path).map_err(|e| SceneError { file: e.file.map(|f| f.strip_prefix(&dir).map_or(f.clone(), Path::to_path_buf)), ..e })?;
        replace(&s, session);
        Ok(Json(scene_answer(&s)))
    })
    .await?
}

/// The `desc` member of a JSON body.
fn desc_of(body: &[u8]) -> Result<Value, Fail> {
    let v: Value = serde_json::from_slice(body).map_err(|e| Fail(StatusCode::BAD_REQUEST, format!("expected a JSON body with `desc`: {e}")))?;
    match v.get("desc") {
        Some(d) if d.is_object() => Ok(d.clone()),
        _ => Err(Fail(StatusCode::BAD_REQUEST, "expected a JSON body {\"desc\": SCENE}".into())),
    }
}

/// Applies an edited description; returns whether the BVH was kept. The edit is validated
/// first (a refused edit leaves a running render running), then the render is stopped and the
/// edit built in.
fn apply_edit(state: &Shared, desc: Value) -> Result<bool, Fail> {
    let edit = read(&state.session).prepare_edit(desc)?;
    state.jobs.stop();
    let mut session = write(&state.session);
    let kept = session.apply(edit);
    *lock(&state.preview) = model::preview(&session);
    Ok(kept)
}

async fn edit(State(state): State<Shared>, body: Bytes) -> Result<Json<Value>, Fail> {
    let desc = desc_of(&body)?;
    let s = state.clone();
    blocking(move || {
        let kept = apply_edit(&s, desc)?;
        let preview = lock(&s.preview).0.clone();
        Ok(Json(json!({"preview": preview, "kept_bvh": kept})))
    })
    .await?
}

fn index(text: &str) -> Result<usize, Fail> {
    text.parse().map_err(|_| Fail(StatusCode::NOT_FOUND, format!("no such item: {text}")))
}

fn binary(bytes: Vec<u8>) -> Response {
    ([(header::CONTENT_TYPE, "application/octet-stream")], bytes).into_response()
}

async fn mesh(State(state): State<Shared>, UrlPath(i): UrlPath<String>) -> Result<Response, Fail> {
    let i = index(&i)?;
    let s = state.clone();
    blocking(move || {
        let session = read(&s.session);
        model::mesh_bytes(&session, i).map(binary).ok_or_else(|| Fail(StatusCode::NOT_FOUND, format!("no mesh {i}")))
    })
    .await?
}

async fn texture(State(state): State<Shared>, UrlPath(i): UrlPath<String>) -> Result<Response, Fail> {
    let i = index(&i)?;
    let image = lock(&state.preview).1.get(i).cloned();
    let image = image.ok_or_else(|| Fail(StatusCode::NOT_FOUND, format!("no texture {i}")))?;
    Ok(binary(model::texture_bytes(&image)))
}

async fn start_render(State(state): State<Shared>, body: Bytes) -> Result<Json<Value>, Fail> {
    let v: Value = serde_json::from_slice(&body).map_err(|e| Fail(StatusCode::BAD_REQUEST, format!("expected a JSON body: {e}")))?;
    let integrator = match v.get("integrator").and_then(Value::as_str) {
        None => None,
        Some("local") => Some(IntegratorDesc::Local),
        Some("whitted") => Some(IntegratorDesc::Whitted),
        Some("path") => Some(IntegratorDesc::Path),
        Some("bdpt") => Some(IntegratorDesc::Bdpt),
        Some(other) => return Err(Fail(StatusCode::BAD_REQUEST, format!("integrator: expected local, whitted, path or bdpt, found `{other}`"))),
    };
    let spp = match v.get("spp") {
        None | Some(Value::Null) => None,
        Some(n) => match n.as_u64() {
            Some(n) if (1..=MAX_SPP).contains(&n) => Some(n as u32),
            _ => return Err(Fail(StatusCode::BAD_REQUEST, format!("spp: expected a whole number in 1..={MAX_SPP}, found {n}"))),
        },
    };
    let spectral = match v.get("spectral") {
        None | Some(Value::Null) => None,
        Some(Value::Bool(b)) => Some(*b),
        Some(other) => return Err(Fail(StatusCode::BAD_REQUEST, format!("spectral: expected true or false, found {other}"))),
    };
    let desc = v.get("desc").filter(|d| d.is_object()).cloned();
    let s = state.clone();
    blocking(move || {
        if let Some(desc) = desc {
            apply_edit(&s, desc)?;
        }
        let spp = spp.unwrap_or_else(|| read(&s.session).loaded.config.spp);
        let id = s.jobs.start(Arc::clone(&s.session), job::Request { integrator, spp, spectral });
        Ok(Json(json!({"job": id})))
    })
    .await?
}

async fn stop_render(State(state): State<Shared>) -> Result<Json<Value>, Fail> {
    let s = state.clone();
    blocking(move || {
        s.jobs.stop();
        Json(json!({}))
    })
    .await
}

async fn events(State(state): State<Shared>) -> impl IntoResponse {
    let stream = WatchStream::new(state.jobs.events.subscribe()).map(|v| Ok::<_, std::convert::Infallible>(Event::default().data(v.to_string())));
    Sse::new(stream).keep_alive(KeepAlive::default())
}

async fn render_image(State(state): State<Shared>, format: &'static str) -> Result<Response, Fail> {
    let frame = lock(&state.jobs.latest).clone();
    let frame = frame.ok_or_else(|| Fail(StatusCode::NOT_FOUND, "nothing rendered yet: press Render".into()))?;
    // The PNG shows it with the scene's display transform (film.tonemap), as `lumos render` does.
    let tonemap = read(&state.session).loaded.config.tonemap;
    let bytes = blocking(move || -> Result<Vec<u8>, Fail> {
        let image = frame.image();
        let fail = |e: lumos_scene::image_io::ImageError| Fail(StatusCode::INTERNAL_SERVER_ERROR, e.to_string());
        match format {
            "png" => lumos_scene::image_io::png_bytes(&image, lumos_scene::image_io::Display { exposure: 0.0, tonemap }).map_err(fail),
            _ => lumos_scene::image_io::exr_bytes(&image).map_err(fail),
        }
    })
    .await??;
    let kind = if format == "png" { "image/png" } else { "image/x-exr" };
    let mut headers = HeaderMap::new();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(kind));
    if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"render.{format}\"")) {
        headers.insert(header::CONTENT_DISPOSITION, v);
    }
    Ok((headers, bytes).into_response())
}

async fn file(State(state): State<Shared>, UrlPath(path): UrlPath<String>) -> Result<Response, Fail> {
    let folder = read(&state.session).folder.clone();
    let folder = folder.ok_or_else(|| Fail(StatusCode::NOT_FOUND, "a built-in scene has no folder".into()))?;
    let target = guard::inside(&folder, &path).ok_or_else(|| Fail(StatusCode::FORBIDDEN, format!("{path}: not a file under the scene's folder")))?;
    let bytes = std::fs::read(&target).map_err(|_| Fail(StatusCode::NOT_FOUND, format!("{path}: no such file")))?;
    Ok(([(header::CONTENT_TYPE, guard::content_type(&target))], bytes).into_response())
}
