//! gzip `Content-Encoding` for `adversar serve`: whether a request accepts it, and each file's
//! compressed bytes, made once per version of the file and kept in memory.
//!
//! Browsers decode gzip transparently, `WebAssembly.instantiateStreaming` included, so what a
//! visitor downloads is the compressed size. A file is compressed again only when its
//! modification time or size changes, so a rebuilt bundle is never served from a stale copy.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};
use std::time::SystemTime;

use flate2::Compression;
use flate2::write::GzEncoder;

/// True when an `Accept-Encoding` value allows gzip (RFC 9110 12.5.3): `gzip` (or its alias
/// `x-gzip`) listed with a non-zero weight, or `*` with one and gzip not refused by name.
pub fn accepts_gzip(accept_encoding: &str) -> bool {
    let mut named = None;
    let mut any = false;
    for item in accept_encoding.split(',') {
        let mut parts = item.split(';');
        let coding = parts.next().unwrap_or("").trim().to_ascii_lowercase();
        let allowed = parts
            .filter_map(|p| p.trim().strip_prefix("q=").or_else(|| p.trim().strip_prefix("Q=")))
            .all(|q| q.trim().parse::<f32>().is_ok_and(|q| q > 0.0));
        match coding.as_str() {
            "gzip" | "x-gzip" => named = Some(named.unwrap_or(false) || allowed),
            "*" => any |= allowed,
            _ => {}
        }
    }
    named.unwrap_or(any)
}

/// gzip of `bytes` at the best compression (made once per file version, so its time is paid once).
pub fn compress(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut encoder = GzEncoder::new(Vec::with_capacity(bytes.len() / 2), Compression::best());
    encoder.write_all(bytes)?;
    encoder.finish()
}

/// What identifies one version of a file: its modification time and size.
type Version = (Option<SystemTime>, u64);

/// Compressed files by path, each with the version it was made from.
#[derive(Default)]
pub struct Cache {
    files: Mutex<HashMap<PathBuf, (Version, Vec<u8>)>>,
}

impl Cache {
    /// The gzip bytes of the file at `path`, compressed now if the cached copy is missing or
    /// was made from another version of it.
    pub fn get(&self, path: &Path) -> std::io::Result<Vec<u8>> {
        let meta = std::fs::metadata(path)?;
        let version = (meta.modified().ok(), meta.len());
        if let Some((v, bytes)) = self.files.lock().unwrap_or_else(PoisonError::into_inner).get(path)
            && *v == version
        {
            return Ok(bytes.clone());
        }
        let bytes = compress(&std::fs::read(path)?)?;
        self.files.lock().unwrap_or_else(PoisonError::into_inner).insert(path.to_path_buf(), (version, bytes.clone()));
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accept_encoding_values() {
        for yes in ["gzip", "gzip, deflate, br, zstd", "br;q=1.0, gzip;q=0.8", "X-GZIP", "*", "br, *;q=0.1"] {
            assert!(accepts_gzip(yes), "{yes}");
        }
        for no in ["", "identity", "br, zstd", "gzip;q=0", "gzip;q=0.000", "*;q=0", "gzip;q=0, *", "deflate"] {
            assert!(!accepts_gzip(no), "{no}");
        }
    }

    #[test]
    fn a_changed_file_is_compressed_again() {
        let dir = std::env::temp_dir().join(format!("adversar-serve-gzip-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        std::fs::write(&path, "first").unwrap();
        let cache = Cache::default();
        let decode = |gz: &[u8]| {
            let mut text = String::new();
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(gz), &mut text).unwrap();
            text
        };
        assert_eq!(decode(&cache.get(&path).unwrap()), "first");
        // A different size is a different version even when the clock did not move.
        std::fs::write(&path, "second").unwrap();
        assert_eq!(decode(&cache.get(&path).unwrap()), "second");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
