//! The studio's HTTP interface, spoken to over raw TCP: what it refuses (path traversal,
//! foreign Host and Origin, missing tokens, oversized and malformed bodies, broken scenes),
//! that it keeps serving after each, that edits keep the BVH when the geometry stays, and that
//! a progressive render ends on `lumos render`'s image, bit for bit.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

/// Starts a studio on a free port (its thread lives as long as the test process).
fn start(scene: &str, token: Option<&str>) -> SocketAddr {
    let (tx, rx) = mpsc::channel();
    let options = lumos_studio::Options { scene: Some(scene.into()), host: "127.0.0.1".into(), port: 0, token: token.map(String::from) };
    std::thread::spawn(move || {
        let result = lumos_studio::serve(options, |addr| tx.send(addr).expect("the test waits"));
        panic!("the studio stopped: {result:?}");
    });
    rx.recv_timeout(Duration::from_secs(60)).expect("the studio starts")
}

/// One request; returns (status, headers, body).
fn request(addr: SocketAddr, method: &str, target: &str, headers: &[(&str, &str)], body: &[u8]) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let host = format!("127.0.0.1:{}", addr.port());
    let mut head = format!("{method} {target} HTTP/1.1\r\nConnection: close\r\nContent-Length: {}\r\n", body.len());
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        head += &format!("Host: {host}\r\n");
    }
    for (k, v) in headers {
        head += &format!("{k}: {v}\r\n");
    }
    head += "\r\n";
    s.write_all(head.as_bytes()).unwrap();
    // A refused body may be answered before it is all sent: a write error is not a failure.
    let _ = s.write_all(body);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let split = out.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
    let head = String::from_utf8_lossy(&out[..split]).into_owned();
    let status = head.split(' ').nth(1).and_then(|c| c.parse().ok()).expect("a status");
    let mut body = out[split + 4..].to_vec();
    if head.to_ascii_lowercase().contains("transfer-encoding: chunked") {
        body = dechunk(&body);
    }
    (status, head, body)
}

fn dechunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let Some(eol) = b.windows(2).position(|w| w == b"\r\n") else { return out };
        let n = usize::from_str_radix(String::from_utf8_lossy(&b[..eol]).trim(), 16).unwrap_or(0);
        if n == 0 {
            return out;
        }
        out.extend_from_slice(&b[eol + 2..eol + 2 + n]);
        b = &b[eol + 4 + n..];
    }
}

fn get(addr: SocketAddr, target: &str) -> (u16, Vec<u8>) {
    let (s, _, b) = request(addr, "GET", target, &[], b"");
    (s, b)
}

fn json(body: &[u8]) -> serde_json::Value {
    serde_json::from_slice(body).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(body)))
}

/// A folder with a scene file, a texture beside it and a secret above it (and a symbolic link
/// to the secret inside).
fn scene_folder(name: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("lumos-studio-test-{name}-{}", std::process::id()));
    let dir = root.join("scene");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(root.join("secret.txt"), "TOP-SECRET-CONTENT").unwrap();
    std::fs::write(dir.join("notes.txt"), "hello").unwrap();
    #[cfg(unix)]
    let _ = std::os::unix::fs::symlink(root.join("secret.txt"), dir.join("link.txt"));
    let scene = r#"{
  "film": {"width": 64, "height": 48},
  "camera": {"type": "perspective", "position": [0, 1, 5], "look_at": [0, 0.5, 0], "fov": 40},
  "render": {"integrator": "local", "spp": 4},
  "materials": {"red": {"type": "phong", "kd": [0.7, 0.2, 0.1], "ks": 0.3, "shininess": 20}},
  "lights": [{"type": "point", "position": [2, 3, 4], "intensity": 10}],
  "objects": [
    {"shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "material": "red"},
    {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": {"type": "diffuse", "reflectance": 0.5}}
  ]
}"#;
    std::fs::write(dir.join("scene.json"), scene).unwrap();
    dir
}

#[test]
fn path_traversal_foreign_hosts_and_origins_are_refused() {
    let dir = scene_folder("guard");
    let addr = start(dir.join("scene.json").to_str().unwrap(), None);
    let port = addr.port();
    assert_eq!(get(addr, "/files/notes.txt"), (200, b"hello".to_vec()), "a file of the scene's folder is served");
    for target in ["/..%2f..%2fetc/passwd", "/../../etc/passwd", "/studio.js/../../etc/passwd"] {
        assert_eq!(get(addr, target).0, 404, "{target}: no such route");
    }
    for target in ["/files/..%2fsecret.txt", "/files/..%2f..%2f..%2fetc%2fpasswd", "/files/%2fetc%2fpasswd", "/files//etc/passwd", "/files/link.txt", "/files/"] {
        let (status, body) = get(addr, target);
        assert!(status == 403 || status == 404, "{target}: {status}");
        assert!(!String::from_utf8_lossy(&body).contains("TOP-SECRET") && !String::from_utf8_lossy(&body).contains("root:"), "{target} leaked a file");
    }
    assert_eq!(get(addr, "/files/..%2fsecret.txt").0, 403);
    let own = format!("127.0.0.1:{port}");
    for host in ["evil.example", "evil.example:80", &format!("evil.example:{port}"), &format!("127.0.0.1:{}", port + 1), "localhost"] {
        let (status, _, _) = request(addr, "GET", "/api/scene", &[("Host", host)], b"");
        assert_eq!(status, 403, "Host: {host}");
    }
    assert_eq!(request(addr, "GET", "/api/scene", &[("Host", &format!("localhost:{port}"))], b"").0, 200);
    for origin in ["http://evil.example", &format!("http://evil.example:{port}"), "null", &format!("https://{own}")] {
        let (status, _, _) = request(addr, "POST", "/api/render/stop", &[("Origin", origin)], b"");
        assert_eq!(status, 403, "Origin: {origin}");
        // The upgrade a WebSocket would ask for, from a foreign page.
        let (status, _, _) = request(addr, "GET", "/api/render/events", &[("Origin", origin), ("Upgrade", "websocket"), ("Connection", "Upgrade")], b"");
        assert_eq!(status, 403, "upgrade from Origin: {origin}");
    }
    assert_eq!(request(addr, "POST", "/api/render/stop", &[("Origin", &format!("http://{own}"))], b"").0, 200, "the page's own origin");
    assert_eq!(get(addr, "/api/scene").0, 200, "still serving");
}

#[test]
fn bad_bodies_and_broken_scenes_get_located_errors_and_the_server_goes_on() {
    let addr = start("phong-grid", None);
    let (status, _, body) = request(addr, "POST", "/api/edit", &[("Content-Type", "application/json")], b"{not json");
    assert_eq!(status, 400);
    assert!(json(&body)["error"].as_str().unwrap().contains("JSON"));
    let (status, _, _) = request(addr, "POST", "/api/edit", &[], br#"{"desc": 3}"#);
    assert_eq!(status, 400);
    // An edit that breaks the scene: the JSON path and what was expected; the scene stays.
    let (_, desc) = get(addr, "/api/scene");
    let mut desc = json(&desc)["desc"].clone();
    desc["materials"]["ks0_n5"]["shininess"] = serde_json::json!("shiny");
    let (status, _, body) = request(addr, "POST", "/api/edit", &[], serde_json::json!({"desc": desc}).to_string().as_bytes());
    assert_eq!(status, 400);
    let message = json(&body)["error"].as_str().unwrap().to_string();
    assert!(message.contains("materials.ks0_n5"), "{message}");
    // A broken upload: the file, line and column.
    let broken = b"{\n  \"film\": {\"width\": 64, \"height\": 48},\n  \"camera\": {\"type\": \"perspective\", \"position\": [0, 0, 5], \"look_at\": [0, 0, 0], \"fov\": 40},\n  \"objects\": [{\"shape\": \"sphere\", \"center\": [0, 0, 0], \"radius\": -1, \"material\": {\"type\": \"diffuse\"}}]\n}\n";
    let (status, _, body) = request(addr, "POST", "/api/upload?name=broken.json", &[], broken);
    assert_eq!(status, 400);
    let message = json(&body)["error"].as_str().unwrap().to_string();
    assert!(message.contains("broken.json:4:") && message.contains("objects[0].radius"), "{message}");
    let (status, _, _) = request(addr, "POST", "/api/upload?name=image.png", &[], b"\x89PNG");
    assert_eq!(status, 415);
    let (status, _, _) = request(addr, "POST", "/api/upload?name=..%2F..%2Fscene.json", &[], b"{}");
    assert_eq!(status, 400, "a name with folders is cut to its file name: `{{}}` is not a scene");
    let (status, _, _) = request(addr, "POST", "/api/open", &[], br#"{"builtin": "no-such-scene"}"#);
    assert_eq!(status, 400);
    let (status, _, _) = request(addr, "POST", "/api/render", &[], br#"{"spp": 0}"#);
    assert_eq!(status, 400);
    let (status, _, _) = request(addr, "POST", "/api/render", &[], br#"{"integrator": "raytracer"}"#);
    assert_eq!(status, 400);
    for target in ["/api/mesh/99", "/api/mesh/x", "/api/texture/0"] {
        assert_eq!(get(addr, target).0, 404, "{target}");
    }
    // A body over the limit: 413, before it is read.
    let big = vec![b' '; lumos_studio::BODY_LIMIT + 1];
    let (status, _, _) = request(addr, "POST", "/api/upload?name=big.json", &[], &big);
    assert_eq!(status, 413);
    let (status, body) = get(addr, "/api/scene");
    assert_eq!(status, 200, "still serving");
    assert_eq!(json(&body)["label"], "<built-in phong-grid>", "the failed opens left the scene as it was");
}

#[test]
fn a_token_is_required_on_every_request_when_given() {
    let addr = start("point-light", Some("s3cret"));
    for target in ["/", "/api/scene", "/studio.js", "/api/render/events"] {
        assert_eq!(get(addr, target).0, 403, "{target} without the token");
    }
    assert_eq!(get(addr, "/api/scene?token=wrong").0, 403);
    assert_eq!(get(addr, "/api/scene?token=s3cret").0, 200);
    assert_eq!(request(addr, "GET", "/api/scene", &[("X-Lumos-Token", "s3cret")], b"").0, 200);
    let refused = lumos_studio::serve(lumos_studio::Options { scene: None, host: "0.0.0.0".into(), port: 0, token: None }, |_| panic!("must not start"));
    assert!(matches!(refused, Err(lumos_studio::ServeError::Usage(_))), "another host without a token: {refused:?}");
}

#[test]
fn edits_keep_the_bvh_unless_the_geometry_changes() {
    let dir = scene_folder("edit");
    let addr = start(dir.join("scene.json").to_str().unwrap(), None);
    let (_, body) = get(addr, "/api/scene");
    let scene = json(&body);
    let preview = &scene["preview"];
    let red = preview["materials"].as_array().unwrap().iter().find(|m| m["desc_path"] == "materials.red").expect("the named material");
    assert_eq!(red["kd"]["constant"][0].as_f64().unwrap() as f32, 0.7);
    assert_eq!(preview["objects"][0]["desc_path"], "objects[0]");
    assert_eq!(preview["lights"][0]["desc_path"], "lights[0]");
    let mut desc = scene["desc"].clone();
    desc["materials"]["red"]["kd"] = serde_json::json!([0.1, 0.8, 0.1]);
    desc["lights"][0]["position"] = serde_json::json!([1, 4, 2]);
    let (status, _, body) = request(addr, "POST", "/api/edit", &[], serde_json::json!({"desc": desc}).to_string().as_bytes());
    assert_eq!(status, 200);
    let answer = json(&body);
    assert_eq!(answer["kept_bvh"], true, "a colour and a light moved: the BVH stays");
    assert_eq!(answer["preview"]["lights"][0]["position"], serde_json::json!([1.0, 4.0, 2.0]));
    desc["objects"][0]["radius"] = serde_json::json!(0.75);
    let (_, _, body) = request(addr, "POST", "/api/edit", &[], serde_json::json!({"desc": desc}).to_string().as_bytes());
    let answer = json(&body);
    assert_eq!(answer["kept_bvh"], false, "the sphere grew: the BVH is built again");
    assert_eq!(answer["preview"]["objects"][0]["radius"].as_f64(), Some(0.75));
    // Meshes arrive in their binary form: 2 triangles per quad would be a mesh only for a box;
    // this scene has none.
    assert_eq!(get(addr, "/api/mesh/0").0, 404);
}

#[test]
fn a_progressive_render_ends_on_lumos_renders_image_bit_for_bit() {
    let addr = start("lambert-spheres", None);
    let final_png = wait_for_final(addr, serde_json::json!({"integrator": "path", "spp": 16}), 16);
    assert!(final_png == cli_png("lambert-spheres", 16, false), "the studio's 16-spp render is lumos render's");
    let spectral = wait_for_final(addr, serde_json::json!({"integrator": "path", "spp": 4, "spectral": true}), 4);
    assert!(spectral == cli_png("lambert-spheres", 4, true), "spectral mode too");
}

/// `lumos render SCENE --integrator path --spp N [--spectral]` as PNG bytes.
fn cli_png(scene: &str, spp: u64, spectral: bool) -> Vec<u8> {
    let source = lumos_scene::builtin::get(scene).unwrap();
    let overrides = lumos_scene::Overrides { integrator: Some(lumos_scene::desc::IntegratorDesc::Path), spp: Some(spp), spectral: spectral.then_some(true), ..Default::default() };
    let loaded = lumos_scene::load_str(source, None, std::path::Path::new("."), &overrides).unwrap();
    let integrator = lumos_scene::build::integrator(&loaded.config);
    let out = lumos_core::render::render(&loaded.scene, integrator.as_ref(), &loaded.config.settings(false), &|_, _| {}, &std::sync::atomic::AtomicBool::new(false)).unwrap();
    let image = lumos_scene::image_io::Image { width: out.width, height: out.height, data: out.beauty.iter().flat_map(|c| c.to_array()).collect() };
    lumos_scene::image_io::png_bytes(&image, 0.0).unwrap()
}

/// The studio's event stream (Server-Sent Events), one event at a time.
struct Events {
    stream: TcpStream,
    pending: String,
}

impl Events {
    fn open(addr: SocketAddr) -> Events {
        let mut stream = TcpStream::connect(addr).unwrap();
        stream.set_read_timeout(Some(Duration::from_secs(300))).unwrap();
        write!(stream, "GET /api/render/events HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", addr.port()).unwrap();
        Events { stream, pending: String::new() }
    }

    /// The next event's JSON (the first is the stream's current value).
    fn next(&mut self) -> serde_json::Value {
        let mut buf = [0u8; 65536];
        loop {
            while let Some(start) = self.pending.find("data: ") {
                let Some(len) = self.pending[start..].find('\n') else { break };
                let event = serde_json::from_str(&self.pending[start + 6..start + len]);
                self.pending.drain(..start + len);
                if let Ok(event) = event {
                    return event;
                }
            }
            let n = self.stream.read(&mut buf).expect("events arrive");
            assert!(n > 0, "the event stream ended");
            self.pending.push_str(&String::from_utf8_lossy(&buf[..n]));
        }
    }
}

/// Starts a render (`settings`: integrator, spp, spectral; the scene's description added) and
/// reads the event stream until its final pass of `spp`; returns that pass's PNG (from the
/// download route, which holds the latest pass).
fn wait_for_final(addr: SocketAddr, mut settings: serde_json::Value, spp: u64) -> Vec<u8> {
    let (_, body) = get(addr, "/api/scene");
    settings["desc"] = json(&body)["desc"].clone();
    let (_, _, body) = request(addr, "POST", "/api/render", &[], settings.to_string().as_bytes());
    let job = json(&body)["job"].as_u64().unwrap();
    let mut events = Events::open(addr);
    while !matches!(events.next(), e if e["job"] == job && e["done"] == true && e["spp"] == spp) {}
    let (status, png) = get(addr, "/api/render.png");
    assert_eq!(status, 200);
    png
}

/// The latest event of the stream (its current value), as JSON.
fn latest_event(addr: SocketAddr) -> serde_json::Value {
    Events::open(addr).next()
}

#[test]
fn a_refused_edit_leaves_the_render_running() {
    let addr = start("cornell-box", None);
    let (_, body) = get(addr, "/api/scene");
    let desc = json(&body)["desc"].clone();
    let (_, _, body) = request(addr, "POST", "/api/render", &[], serde_json::json!({"integrator": "path", "spp": 65536}).to_string().as_bytes());
    let job = json(&body)["job"].clone();
    let mut broken = desc.clone();
    broken["objects"][0]["shape"] = serde_json::json!("teapot");
    let (status, _, _) = request(addr, "POST", "/api/edit", &[], serde_json::json!({"desc": broken}).to_string().as_bytes());
    assert_eq!(status, 400);
    std::thread::sleep(Duration::from_millis(700));
    let event = latest_event(addr);
    assert_eq!(event["job"], job, "{event}");
    assert!(event.get("stopped").is_none() && event["done"] == false, "the render goes on: {event}");
    // A valid edit stops it (the page starts it again on the edited scene).
    let (status, _, _) = request(addr, "POST", "/api/edit", &[], serde_json::json!({"desc": desc}).to_string().as_bytes());
    assert_eq!(status, 200);
    assert_eq!(latest_event(addr)["stopped"], true);
}
