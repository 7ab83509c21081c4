//! The page, embedded: the editor runs offline, with nothing fetched at install or run time.

/// The page; `{{TOKEN}}` is replaced by the session's token when served.
pub const INDEX: &str = include_str!("../web/index.html");

macro_rules! files {
    ($($name:literal => $mime:literal),* $(,)?) => {
        /// Every asset under `/s/TOKEN/`, by path relative to `web/`.
        pub fn get(path: &str) -> Option<(&'static str, &'static [u8])> {
            match path {
                $($name => Some(($mime, include_bytes!(concat!("../web/", $name)))),)*
                _ => None,
            }
        }
    };
}

files! {
    "app.js" => "text/javascript; charset=utf-8",
    "animate.js" => "text/javascript; charset=utf-8",
    "viewport.js" => "text/javascript; charset=utf-8",
    "api.js" => "text/javascript; charset=utf-8",
    "settings.js" => "text/javascript; charset=utf-8",
    "names.js" => "text/javascript; charset=utf-8",
    "overlay.js" => "text/javascript; charset=utf-8",
    "style.css" => "text/css; charset=utf-8",
    "vendor/three/three.module.js" => "text/javascript; charset=utf-8",
    "vendor/three/three.core.js" => "text/javascript; charset=utf-8",
    "vendor/three/addons/controls/OrbitControls.js" => "text/javascript; charset=utf-8",
    "vendor/three/addons/controls/TransformControls.js" => "text/javascript; charset=utf-8",
    "vendor/three/LICENSE" => "text/plain; charset=utf-8",
}
