//! What the editor's HTTP tests share: copies of the project's stages and the shared assets, and
//! a server running on its own thread with a client that carries its token.
#![allow(dead_code)] // each test file uses what it needs
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers may panic: that is a failed test

use curvenet_editor::{Config, Server, TOKEN_HEADER};
use serde_json::Value;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn arm() -> PathBuf {
    repo().join("examples/arm")
}

/// A temporary copy of examples/arm.
pub fn copy_arm() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(arm()).unwrap() {
        let p = entry.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// A shared asset (`../shared/assets/NAME`, beside the repository).
pub fn asset(name: &str) -> PathBuf {
    let p = repo().join("../shared/assets").join(name);
    assert!(
        p.exists(),
        "test asset {} is missing (the shared/ folder sits beside the repository)",
        p.display()
    );
    p
}

/// `s` as `encodeURIComponent` spells it (enough for paths and names).
pub fn enc(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'_' | b'-' | b'.' => (b as char).to_string(),
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// A server on an ephemeral port and a client for it.
pub struct Running {
    pub port: u16,
    pub token: String,
    pub agent: ureq::Agent,
}

impl Running {
    /// Starts a server on its own thread (it owns the session there).
    pub fn start(stage: PathBuf, layer: Option<PathBuf>, anim_layer: Option<PathBuf>) -> Running {
        let (port, token) = Server::spawn(Config {
            stage,
            layer,
            anim_layer,
            port: 0,
        })
        .unwrap();
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into();
        Running { port, token, agent }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://127.0.0.1:{}{path}", self.port)
    }

    pub fn get_bytes(&self, path: &str) -> (u16, Vec<u8>) {
        let mut r = self
            .agent
            .get(self.url(path))
            .header(TOKEN_HEADER, &self.token)
            .call()
            .unwrap();
        (r.status().as_u16(), r.body_mut().read_to_vec().unwrap())
    }

    pub fn get(&self, path: &str) -> (u16, Value) {
        let (status, body) = self.get_bytes(path);
        (status, serde_json::from_slice(&body).unwrap())
    }

    /// A text answer, which must be 200.
    pub fn get_text(&self, path: &str) -> String {
        let (status, body) = self.get_bytes(path);
        assert_eq!(status, 200);
        String::from_utf8(body).unwrap()
    }

    pub fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        let mut r = self
            .agent
            .post(self.url(path))
            .header(TOKEN_HEADER, &self.token)
            .header("Content-Type", "application/json")
            .send(body.to_string().as_bytes())
            .unwrap();
        let status = r.status().as_u16();
        (
            status,
            serde_json::from_str(&r.body_mut().read_to_string().unwrap()).unwrap(),
        )
    }
}
