//! The HTTP side: one `tiny_http` listener on the loopback interface, served on the calling
//! thread. The server is single-threaded on purpose: it owns the [`Editor`] (and through it
//! openusd's stage, which is not `Send`), and handling one request at a time also means no two
//! edits ever interleave.
//!
//! Every request must name the loopback address in `Host` (a page on another site that rebinds
//! its DNS name to 127.0.0.1 sends its own name) and carry the token minted at start: `?token=`
//! for the page, in the path for its assets (`/s/TOKEN/...`, so ES-module imports carry it
//! too), and the `X-Curvenet-Token` header for the API (a header no cross-site form or image
//! can send). No CORS headers are sent, so other origins cannot read answers.

use crate::assets;
use crate::editor::{ApiError, Editor};
use crate::ops;
use crate::view::Pose;
use serde_json::{json, Value};
use std::io::{Read, Write};
use tiny_http::{Header, Method, Request, Response};

/// Request bodies larger than this are refused (413) unread.
pub const MAX_BODY: usize = 1 << 20;
pub const TOKEN_HEADER: &str = "X-Curvenet-Token";

type Reply = Response<std::io::Cursor<Vec<u8>>>;

pub struct Server {
    http: tiny_http::Server,
    editor: Editor,
    token: String,
    port: u16,
}

/// 32 hex digits from the operating system's random source.
fn mint_token() -> Result<String, std::io::Error> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Compares in time independent of where the strings differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

fn header(name: &str, value: &str) -> Option<Header> {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).ok()
}

fn with_headers(mut r: Reply, headers: &[(&str, &str)]) -> Reply {
    for (n, v) in headers {
        if let Some(h) = header(n, v) {
            r = r.with_header(h);
        }
    }
    r
}

fn reply(status: u16, content_type: &str, body: Vec<u8>) -> Reply {
    with_headers(
        // A frame has a known length: send it whole (Content-Length), not in chunks.
        Response::from_data(body)
            .with_status_code(status)
            .with_chunked_threshold(usize::MAX),
        &[
            ("Content-Type", content_type),
            ("Cache-Control", "no-store"),
            ("X-Content-Type-Options", "nosniff"),
            // The page's URL carries the token: never hand it to another site.
            ("Referrer-Policy", "no-referrer"),
        ],
    )
}

fn json_reply(status: u16, value: &Value) -> Reply {
    reply(status, "application/json", value.to_string().into_bytes())
}

fn error_reply(e: &ApiError) -> Reply {
    json_reply(e.status, &json!({"error": e.message}))
}

/// `%2F` and the like back to their bytes (a query value as `encodeURIComponent` spells it).
fn percent_decoded(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok());
        match (b[i], hex.and_then(|h| u8::from_str_radix(h, 16).ok())) {
            (b'%', Some(byte)) => {
                out.push(byte);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn query<'a>(url: &'a str, key: &str) -> Option<&'a str> {
    let (_, q) = url.split_once('?')?;
    q.split('&').find_map(|kv| match kv.split_once('=') {
        Some((k, v)) if k == key => Some(v),
        _ => None,
    })
}

/// How long the server waits for a request before it uses the pause to evaluate the next frame:
/// longer than the page takes to send the next request of a burst (the check and changes panels
/// after a frame), short next to a frame of playback.
const IDLE: std::time::Duration = std::time::Duration::from_millis(5);

impl Server {
    /// Opens the editing session and binds `127.0.0.1:port` (0: any free port).
    pub fn start(config: &crate::Config) -> Result<Server, crate::StartError> {
        let editor = Editor::open(
            &config.stage,
            config.layer.as_deref(),
            config.anim_layer.as_deref(),
        )
        .map_err(|e| crate::StartError::Open(e.message))?;
        let http = tiny_http::Server::http(("127.0.0.1", config.port))
            .map_err(|e| crate::StartError::Bind(format!("127.0.0.1:{}: {e}", config.port)))?;
        let port = http
            .server_addr()
            .to_ip()
            .map(|a| a.port())
            .ok_or_else(|| crate::StartError::Bind("not an IP listener".into()))?;
        let token = mint_token().map_err(|e| crate::StartError::Bind(e.to_string()))?;
        Ok(Server {
            http,
            editor,
            token,
            port,
        })
    }

    /// Starts a server on a thread of its own, which then owns the session (openusd's stage is
    /// not `Send`, so it must be opened where it is served), and returns its port and token once
    /// it listens; for hosts that keep their own thread (tests, an embedding application).
    pub fn spawn(config: crate::Config) -> Result<(u16, String), crate::StartError> {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || match Server::start(&config) {
            Ok(server) => {
                let _ = tx.send(Ok((server.port, server.token.clone())));
                server.run()
            }
            Err(e) => {
                let _ = tx.send(Err(e));
                Ok(())
            }
        });
        rx.recv().map_err(|_| {
            crate::StartError::Open("the editor's thread ended before it listened".into())
        })?
    }

    pub fn port(&self) -> u16 {
        self.port
    }

    pub fn token(&self) -> &str {
        &self.token
    }

    /// The page's address, token included.
    pub fn url(&self) -> String {
        format!("http://127.0.0.1:{}/?token={}", self.port, self.token)
    }

    /// Serves requests one at a time until the listener fails. When none has come for
    /// [`IDLE`], it evaluates the frame playback will ask for next ([`Editor::prefetch`]).
    pub fn run(mut self) -> std::io::Result<()> {
        loop {
            let mut request = match self.http.recv_timeout(IDLE)? {
                Some(r) => r,
                None if self.editor.prefetch() => continue,
                None => self.http.recv()?,
            };
            let response = self.handle(&mut request);
            // A client that went away is not the server's problem.
            let _ = respond(request, response);
        }
    }

    fn host_ok(&self, request: &Request) -> bool {
        let allowed = [
            format!("127.0.0.1:{}", self.port),
            format!("localhost:{}", self.port),
        ];
        let hosts: Vec<&str> = request
            .headers()
            .iter()
            .filter(|h| h.field.equiv("Host"))
            .map(|h| h.value.as_str())
            .collect();
        matches!(hosts.as_slice(), [h] if allowed.iter().any(|a| a.eq_ignore_ascii_case(h)))
    }

    fn api_token(request: &Request) -> Option<&str> {
        request
            .headers()
            .iter()
            .find(|h| h.field.equiv(TOKEN_HEADER))
            .map(|h| h.value.as_str())
    }

    fn handle(&mut self, request: &mut Request) -> Reply {
        if !self.host_ok(request) {
            let e = ApiError::new(
                403,
                "the Host header must be 127.0.0.1:PORT or localhost:PORT",
            );
            return error_reply(&e);
        }
        let url = request.url().to_string();
        let path = url.split('?').next().unwrap_or("").to_string();
        // The page and its assets: GET only, token in the query or the path.
        if path == "/" || path == "/index.html" {
            let ok = query(&url, "token").is_some_and(|t| same(t, &self.token));
            if !ok || *request.method() != Method::Get {
                let e = ApiError::new(
                    401,
                    "open the URL `curvenet edit` printed (it carries the token)",
                );
                return error_reply(&e);
            }
            let page = assets::INDEX.replace("{{TOKEN}}", &self.token);
            return reply(200, "text/html; charset=utf-8", page.into_bytes());
        }
        if let Some(rest) = path.strip_prefix("/s/") {
            let (token, asset) = rest.split_once('/').unwrap_or((rest, ""));
            if !same(token, &self.token) {
                return error_reply(&ApiError::new(401, "missing or wrong token"));
            }
            return match assets::get(asset) {
                Some((mime, bytes)) => reply(200, mime, bytes.to_vec()),
                None => error_reply(&ApiError::new(404, format!("{asset}: no such file"))),
            };
        }
        if !path.starts_with("/api/") {
            return error_reply(&ApiError::new(404, format!("{path}: not found")));
        }
        if !Self::api_token(request).is_some_and(|t| same(t, &self.token)) {
            let e = ApiError::new(401, format!("missing or wrong {TOKEN_HEADER} header"));
            return error_reply(&e);
        }
        let body = match read_body(request) {
            Ok(b) => b,
            Err(e) => return error_reply(&e),
        };
        let method = request.method().clone();
        match self.route(&method, &path, &url, &body) {
            Ok(r) => r,
            Err(e) => error_reply(&e),
        }
    }

    fn route(
        &mut self,
        method: &Method,
        path: &str,
        url: &str,
        body: &[u8],
    ) -> Result<Reply, ApiError> {
        let ed = &mut self.editor;
        let ok = |v: Value| Ok(json_reply(200, &v));
        match (method, path) {
            (Method::Get, "/api/scene") => ok(ed.scene(query(url, "meshes") != Some("0"))?),
            (Method::Get, "/api/status") => ok(ed.status()),
            (Method::Get, "/api/frame") => {
                let t = query(url, "t")
                    .and_then(|t| t.parse::<f64>().ok())
                    .ok_or_else(|| ApiError::new(400, "frame needs ?t=TIME"))?;
                let pose = match query(url, "pose") {
                    None | Some("deformed") => Pose::Deformed,
                    Some("skinning") => Pose::Skinning,
                    Some(p) => {
                        let e = format!("pose {p}: expected deformed or skinning");
                        return Err(ApiError::new(400, e));
                    }
                };
                Ok(reply(
                    200,
                    "application/octet-stream",
                    ed.frame(t, pose)?.to_vec(),
                ))
            }
            (Method::Get, "/api/profile-frames") => {
                let t = query(url, "t").and_then(|t| t.parse::<f64>().ok());
                let net = query(url, "curvenet").map(percent_decoded);
                match (t, net) {
                    (Some(t), Some(net)) => ok(ed.profile_frames(&net, t)?),
                    _ => Err(ApiError::new(
                        400,
                        "profile-frames needs ?t=TIME&curvenet=PATH",
                    )),
                }
            }
            (Method::Get, "/api/merge-radii") => match query(url, "curvenet") {
                Some(net) => ok(ed.merge_radii(&percent_decoded(net))?),
                None => Err(ApiError::new(400, "merge-radii needs ?curvenet=PATH")),
            },
            (Method::Get, "/api/reach") => match query(url, "curvenet") {
                Some(net) => {
                    // An empty distance is none: the curvenet's own setting.
                    let distance = query(url, "distance")
                        .map(percent_decoded)
                        .filter(|d| !d.trim().is_empty());
                    ok(ed.reach(&percent_decoded(net), distance.as_deref())?)
                }
                None => Err(ApiError::new(
                    400,
                    "reach needs ?curvenet=PATH (and optionally &distance=D: 0 derives, inf is no limit)",
                )),
            },
            (Method::Get, "/api/joints") => match query(url, "curvenet") {
                Some(net) => {
                    let q = query(url, "q").map(percent_decoded).unwrap_or_default();
                    ok(ed.joints(&percent_decoded(net), &q)?)
                }
                None => Err(ApiError::new(400, "joints needs ?curvenet=PATH&q=NAME")),
            },
            (Method::Get, "/api/new-curvenet") => match query(url, "mesh") {
                Some(mesh) => ok(ed.new_curvenet(&percent_decoded(mesh))?),
                None => Err(ApiError::new(400, "new-curvenet needs ?mesh=PATH")),
            },
            (Method::Get, "/api/layer") => Ok(reply(
                200,
                "text/plain; charset=utf-8",
                ed.layer_text()?.into_bytes(),
            )),
            (Method::Get, "/api/diff") => ok(ed.diff()?),
            (Method::Get, "/api/check") => ok(ed.check()?),
            (Method::Post, "/api/op") => {
                let op: Value = serde_json::from_slice(body)
                    .map_err(|e| ApiError::new(400, format!("op: {e}")))?;
                let op = ops::Request::from_json(op)?;
                let result = ed.apply(op)?;
                ok(json!({"result": result, "status": ed.status()}))
            }
            (Method::Post, "/api/undo") => {
                ed.undo()?;
                ok(json!({"status": ed.status()}))
            }
            (Method::Post, "/api/redo") => {
                ed.redo()?;
                ok(json!({"status": ed.status()}))
            }
            (Method::Post, "/api/save") => {
                let saved = ed.save()?;
                ok(json!({"saved": saved, "status": ed.status()}))
            }
            (
                _,
                "/api/scene"
                | "/api/status"
                | "/api/frame"
                | "/api/profile-frames"
                | "/api/merge-radii"
                | "/api/reach"
                | "/api/joints"
                | "/api/new-curvenet"
                | "/api/layer"
                | "/api/diff"
                | "/api/check"
                | "/api/op"
                | "/api/undo"
                | "/api/redo"
                | "/api/save",
            ) => Err(ApiError::new(405, format!("{path}: method not allowed"))),
            _ => Err(ApiError::new(404, format!("{path}: no such endpoint"))),
        }
    }
}

/// Sends `response` in one write. `Request::respond` writes the head and the body separately,
/// and a body that follows a head still unacknowledged waits (Nagle's algorithm) for the
/// client's delayed ACK: about 40 ms on every small answer of a keep-alive connection.
fn respond(request: Request, response: Reply) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    let head_only = *request.method() == Method::Head;
    response.raw_print(
        &mut bytes,
        request.http_version().clone(),
        request.headers(),
        head_only,
        None,
    )?;
    let mut writer = request.into_writer();
    writer.write_all(&bytes)?;
    writer.flush()
}

/// The body, refused past [`MAX_BODY`] whether or not the client declared its length.
fn read_body(request: &mut Request) -> Result<Vec<u8>, ApiError> {
    let too_big = || ApiError::new(413, format!("request body over {MAX_BODY} bytes"));
    if request.body_length().is_some_and(|n| n > MAX_BODY) {
        return Err(too_big());
    }
    let mut body = Vec::new();
    request
        .as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut body)
        .map_err(|e| ApiError::new(400, format!("cannot read the body: {e}")))?;
    if body.len() > MAX_BODY {
        return Err(too_big());
    }
    Ok(body)
}
