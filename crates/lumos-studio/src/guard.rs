//! What every request must pass, and which files may be served.
//!
//! - **Token.** With `--token`, a request carries it as the `X-Lumos-Token` header or a
//!   `token=` query parameter (an `EventSource` or a download link cannot set headers).
//! - **Host.** The `Host` header must name this server: loopback names with its port, or the
//!   `--host` it was bound to. A page on another name that resolves here (DNS rebinding) is
//!   refused.
//! - **Origin.** A request that says where it comes from (`Origin`, sent by browsers on
//!   cross-origin requests, POSTs and upgrades) must come from this server's own origin:
//!   another site open in the browser cannot drive the studio.
//!
//! Files: [`inside`] resolves a requested path under the scene's folder, refusing `..`,
//! absolute paths, and symbolic links that lead out of it (the canonical path must stay inside).

use axum::body::Body;
use axum::extract::State;
use axum::http::{header, Request, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// The checks, set up once for the bound address.
pub struct Guard {
    /// `Host` values that name this server.
    hosts: Vec<String>,
    /// Bound to every interface (0.0.0.0 or ::, which needs a token): the page then uses a name
    /// of the machine this guard cannot know, and the token stands for the Host check.
    any_name: bool,
    token: Option<String>,
}

/// True for addresses only this machine reaches.
pub fn is_loopback(host: &str) -> bool {
    let h = host.trim_start_matches('[').trim_end_matches(']');
    h.eq_ignore_ascii_case("localhost") || h.parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

fn is_unspecified(host: &str) -> bool {
    host.trim_start_matches('[').trim_end_matches(']').parse::<std::net::IpAddr>().is_ok_and(|ip| ip.is_unspecified())
}

impl Guard {
    /// The guard of a server bound to `host`:`port`, requiring `token` when given.
    pub fn new(host: &str, port: u16, token: Option<String>) -> Guard {
        let mut names = vec!["127.0.0.1".to_string(), "localhost".to_string(), "[::1]".to_string()];
        let bound = if host.contains(':') && !host.starts_with('[') { format!("[{host}]") } else { host.to_string() };
        if !names.iter().any(|n| n.eq_ignore_ascii_case(&bound)) {
            names.push(bound);
        }
        let mut hosts = Vec::new();
        for n in names {
            hosts.push(format!("{n}:{port}").to_ascii_lowercase());
            if port == 80 {
                hosts.push(n.to_ascii_lowercase());
            }
        }
        Guard { hosts, any_name: is_unspecified(host) && token.is_some(), token }
    }

    fn host_ok(&self, host: &str) -> bool {
        self.any_name || self.hosts.iter().any(|h| h.eq_ignore_ascii_case(host))
    }

    fn token_ok(&self, request: &Request<Body>) -> bool {
        let Some(token) = &self.token else { return true };
        let header = request.headers().get("x-lumos-token").and_then(|v| v.to_str().ok());
        let query = request.uri().query().into_iter().flat_map(|q| q.split('&')).find_map(|kv| kv.strip_prefix("token="));
        [header, query].into_iter().flatten().any(|given| same(given.as_bytes(), token.as_bytes()))
    }
}

/// Equality in time independent of where the strings differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

fn refuse(status: StatusCode, message: &str) -> Response {
    (status, Json(json!({"error": message}))).into_response()
}

/// The middleware: refuses a request that fails any check (403), else passes it on.
pub async fn check(State(guard): State<Arc<Guard>>, request: Request<Body>, next: Next) -> Response {
    if !guard.token_ok(&request) {
        return refuse(StatusCode::FORBIDDEN, "this studio needs its token (?token=… in the URL it printed)");
    }
    let host = request.headers().get(header::HOST).and_then(|v| v.to_str().ok()).filter(|h| guard.host_ok(h));
    let Some(host) = host else {
        return refuse(StatusCode::FORBIDDEN, "the Host header does not name this server");
    };
    // Same origin: the page that sends the request was loaded from the very host it asks.
    if let Some(origin) = request.headers().get(header::ORIGIN) {
        if origin.to_str().ok() != Some(format!("http://{host}").as_str()) {
            return refuse(StatusCode::FORBIDDEN, "requests from another origin are refused");
        }
    }
    next.run(request).await
}

/// `requested` (a path from a URL, already percent-decoded) as a file under `folder`, or
/// `None` when it leaves the folder in any way: `..`, an absolute path or drive, a symbolic
/// link pointing out, or something that is not a file.
pub fn inside(folder: &Path, requested: &str) -> Option<PathBuf> {
    let relative = Path::new(requested);
    if requested.contains('\0') || relative.components().any(|c| !matches!(c, Component::Normal(_))) {
        return None;
    }
    let root = folder.canonicalize().ok()?;
    let target = root.join(relative).canonicalize().ok()?;
    (target.starts_with(&root) && target.is_file()).then_some(target)
}

/// The media type of a served file, by extension.
pub fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
        Some("json" | "gltf") => "application/json",
        Some("xml") => "application/xml",
        Some("obj" | "mtl" | "ies" | "ldt" | "txt") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_names() {
        for h in ["127.0.0.1", "localhost", "::1", "[::1]", "127.0.0.5"] {
            assert!(is_loopback(h), "{h}");
        }
        for h in ["0.0.0.0", "192.168.1.4", "example.org", "::"] {
            assert!(!is_loopback(h), "{h}");
        }
    }

    #[test]
    fn only_this_servers_names_pass() {
        let g = Guard::new("127.0.0.1", 8123, None);
        for h in ["127.0.0.1:8123", "localhost:8123", "LOCALHOST:8123", "[::1]:8123"] {
            assert!(g.host_ok(h), "{h}");
        }
        for h in ["127.0.0.1:8124", "evil.example:8123", "127.0.0.1", "localhost.evil.example:8123"] {
            assert!(!g.host_ok(h), "{h}");
        }
        let any = Guard::new("0.0.0.0", 8123, Some("t".into()));
        assert!(any.host_ok("studio.lan:8123"), "bound to every interface, the token stands for the name");
        assert!(!Guard::new("0.0.0.0", 8123, None).host_ok("studio.lan:8123"));
    }

    #[test]
    fn files_stay_inside_the_folder() {
        let dir = std::env::temp_dir().join(format!("lumos-guard-{}", std::process::id()));
        let sub = dir.join("scene");
        std::fs::create_dir_all(sub.join("textures")).unwrap();
        std::fs::write(sub.join("textures/wood.png"), b"x").unwrap();
        std::fs::write(dir.join("secret.txt"), b"s").unwrap();
        assert!(inside(&sub, "textures/wood.png").is_some());
        for bad in ["../secret.txt", "textures/../../secret.txt", "/etc/passwd", "textures", "", "missing.png", "a\0b"] {
            assert!(inside(&sub, bad).is_none(), "{bad:?}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(dir.join("secret.txt"), sub.join("link.txt")).unwrap();
            assert!(inside(&sub, "link.txt").is_none(), "a symbolic link out of the folder");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
