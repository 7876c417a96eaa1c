//! What a mesh file names by URI: its buffers and images, relative to the file (`%XX` escapes
//! decoded) or inline as base64 data URIs.

use crate::error::{Error, Result};
use base64::Engine as _;
use std::path::{Path, PathBuf};

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}

/// The bytes of `uri`, a data URI or a file relative to `base` (the mesh `path`'s folder).
pub(super) fn load_uri(path: &Path, base: &Path, uri: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest.split_once(";base64,").ok_or_else(|| bad(path, "a data URI that is not base64"))?;
        return base64::engine::general_purpose::STANDARD.decode(data).map_err(|e| bad(path, format!("bad base64 buffer: {e}")));
    }
    let decoded = percent_decode(uri);
    let file: PathBuf = base.join(decoded);
    std::fs::read(&file).map_err(|e| bad(path, format!("cannot read its buffer {}: {e}", file.display())))
}

/// `%XX` escapes of a relative URI.
pub(super) fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            if let Some(Ok(v)) = s.get(i + 1..i + 3).map(|h| u8::from_str_radix(h, 16)) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

