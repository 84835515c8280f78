//! `adversar serve`: builds the wasm bundle when it is missing or stale, then serves the page
//! (`web/`), the maps (`maps/`) and the pretrained policies (`pretrained/`) on 127.0.0.1 only.
//!
//! Every request path is decoded, split into plain segments and resolved under one base folder;
//! the canonical result must still lie inside that folder, so `..`, encoded dots and symlinks out
//! cannot reach other files. `/maps/index.json` (the map files) and `/pretrained/index.json` (the
//! policy folders, those with a `manifest.json`) are generated listings.
//!
//! A file goes out gzip-encoded (`gzip.rs`) when the request's `Accept-Encoding` allows it and the
//! compressed bytes are fewer; `adversar bench wasm` counts the page's download through
//! [`Site::reply`], the same path a request takes.

pub(crate) mod build;
pub(crate) mod gzip;

use std::convert::Infallible;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{Context as _, Result, anyhow};
use http_body_util::Full;
use hyper::body::{Bytes, Incoming};
use hyper::header::{self, HeaderValue};
use hyper::server::conn::http1;
use hyper::service::service_fn;
use hyper::{Method, Request, Response, StatusCode};
use hyper_util::rt::TokioIo;
use tokio::net::TcpListener;

/// Arguments of `adversar serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Port on 127.0.0.1; 0 picks a free one.
    #[arg(long, default_value_t = 8000)]
    pub port: u16,
    /// Serve the bundle in web/pkg as it is, without rebuilding it when stale.
    #[arg(long)]
    pub no_build: bool,
    /// Serve as soon as the 128-bit SIMD build is ready, and build the relaxed-SIMD and threaded
    /// ones in the background (a page loaded before they are done runs the 128-bit one on one
    /// thread, and says so in its footer and its training line).
    #[arg(long, conflicts_with = "no_build")]
    pub serve_while_building: bool,
    /// The checkout holding web/, maps/ and pretrained/ (default: the current folder if it has
    /// web/index.html, else the checkout this binary was built from).
    #[arg(long)]
    pub root: Option<PathBuf>,
}

/// Runs the server until the process is stopped.
pub fn run(args: ServeArgs) -> Result<ExitCode> {
    let root = find_root(args.root)?;
    if args.serve_while_building {
        if build::ensure_base(&root)? {
            let rest = root.clone();
            std::thread::spawn(move || match build::build_rest(&rest) {
                Ok(()) => {
                    eprintln!("every wasm build is ready: a page loaded from now on runs the fastest its browser can")
                }
                Err(e) => eprintln!("the relaxed-SIMD build failed ({e:#}); the page runs the 128-bit SIMD build"),
            });
        }
    } else if !args.no_build {
        build::ensure_bundle(&root)?;
    } else if !build::pkg_dir(&root).exists() {
        return Err(anyhow!("{} is missing; run without --no-build", build::pkg_dir(&root).display()));
    }
    let site = Arc::new(Site::new(&root)?);
    // The bundle's wasm files are the largest: compressed before the first request, so the first page
    // load does not wait for it (if this fails, a request tries again and falls back to the plain file).
    for wasm in [build::BUNDLE_WASM, build::BUNDLE_WASM_RELAXED] {
        let _ = site.gzip.get(&build::pkg_dir(&root).join(wasm));
    }
    let runtime = tokio::runtime::Builder::new_multi_thread().enable_io().build().context("cannot start the server")?;
    runtime.block_on(async {
        let listener = TcpListener::bind(("127.0.0.1", args.port))
            .await
            .map_err(|e| anyhow!("cannot listen on port {}: {e}", args.port))?;
        let port = listener.local_addr()?.port();
        // The browser tests wait for this exact line.
        println!("serving http://127.0.0.1:{port}/");
        serve(listener, site).await;
        Ok::<_, anyhow::Error>(ExitCode::SUCCESS)
    })
}

/// The checkout to serve: `given`, else the current folder if it has web/index.html, else the
/// checkout this binary was built from.
pub(crate) fn find_root(given: Option<PathBuf>) -> Result<PathBuf> {
    let root = given.unwrap_or_else(|| {
        let here = PathBuf::from(".");
        if here.join("web/index.html").is_file() { here } else { Path::new(env!("CARGO_MANIFEST_DIR")).join("..") }
    });
    let root = root.canonicalize().map_err(|e| anyhow!("{}: {e}", root.display()))?;
    if !root.join("web/index.html").is_file() {
        return Err(anyhow!("{} has no web/index.html; pass --root", root.display()));
    }
    Ok(root)
}

/// The folders a request may read from, canonicalised once, and the files compressed so far.
pub(crate) struct Site {
    web: PathBuf,
    maps: Option<PathBuf>,
    pretrained: Option<PathBuf>,
    gzip: gzip::Cache,
}

/// What is sent for a request path: status, MIME type, body, and whether the body is gzip.
pub(crate) struct Reply {
    pub status: u16,
    pub mime: &'static str,
    pub body: Vec<u8>,
    pub gzip: bool,
}

impl Site {
    /// The site of the checkout at `root` (`web/` must exist; `maps/` and `pretrained/` may not).
    pub(crate) fn new(root: &Path) -> Result<Self> {
        Ok(Self {
            web: root.join("web").canonicalize()?,
            maps: root.join("maps").canonicalize().ok(),
            pretrained: root.join("pretrained").canonicalize().ok(),
            gzip: gzip::Cache::default(),
        })
    }

    /// The reply to a GET of `url`; a file is gzip-encoded when `gzip_ok` and that is smaller.
    pub(crate) fn reply(&self, url: &str, gzip_ok: bool) -> Reply {
        let not_found =
            Reply { status: 404, mime: "text/plain; charset=utf-8", body: b"not found\n".to_vec(), gzip: false };
        match self.route(url) {
            Route::File(path) => {
                let Ok(plain) = std::fs::read(&path) else { return not_found };
                let mime = mime_type(&path);
                if gzip_ok
                    && let Ok(packed) = self.gzip.get(&path)
                    && packed.len() < plain.len()
                {
                    return Reply { status: 200, mime, body: packed, gzip: true };
                }
                Reply { status: 200, mime, body: plain, gzip: false }
            }
            Route::Listing(names) => Reply {
                status: 200,
                mime: "application/json",
                body: serde_json::to_vec(&names).unwrap_or_default(),
                gzip: false,
            },
            Route::NotFound => not_found,
        }
    }

    /// What a request path maps to.
    fn route(&self, url: &str) -> Route {
        let path = url.split(['?', '#']).next().unwrap_or("");
        let Some(path) = percent_decode(path) else { return Route::NotFound };
        let (base, rest) = if let Some(rest) = path.strip_prefix("/maps/") {
            if rest == "index.json" {
                return Route::Listing(self.maps.as_deref().map(map_files).unwrap_or_default());
            }
            (self.maps.as_deref(), rest)
        } else if let Some(rest) = path.strip_prefix("/pretrained/") {
            if rest == "index.json" {
                return Route::Listing(self.pretrained.as_deref().map(policy_folders).unwrap_or_default());
            }
            (self.pretrained.as_deref(), rest)
        } else {
            let rest = path.strip_prefix('/').unwrap_or(&path);
            (Some(self.web.as_path()), if rest.is_empty() { "index.html" } else { rest })
        };
        match base.and_then(|b| resolve(b, rest)) {
            Some(file) => Route::File(file),
            None => Route::NotFound,
        }
    }
}

/// The answer to a request path.
#[derive(Debug, PartialEq)]
enum Route {
    File(PathBuf),
    Listing(Vec<String>),
    NotFound,
}

/// Resolves `rest` (already decoded) under `base`; `None` unless it names a file inside `base`.
fn resolve(base: &Path, rest: &str) -> Option<PathBuf> {
    if rest.contains(['\\', '\0', ':']) {
        return None;
    }
    let mut path = base.to_path_buf();
    for segment in rest.split('/').filter(|s| !s.is_empty()) {
        if segment == ".." || segment == "." {
            return None;
        }
        path.push(segment);
    }
    let path = path.canonicalize().ok()?;
    (path.starts_with(base) && path.is_file()).then_some(path)
}

/// Decodes `%XX` escapes; `None` for a bad escape or a result that is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Map files directly in `dir` (text, JSON or TOML), sorted.
pub(crate) fn map_files(dir: &Path) -> Vec<String> {
    entries(dir, |path, name| {
        path.is_file()
            && name != "index.json"
            && ["txt", "json", "toml"].iter().any(|x| name.ends_with(&format!(".{x}")))
    })
}

/// Folders directly in `dir` that hold a trained policy (a `manifest.json`), sorted.
pub(crate) fn policy_folders(dir: &Path) -> Vec<String> {
    entries(dir, |path, _| path.join("manifest.json").is_file())
}

fn entries(dir: &Path, keep: impl Fn(&Path, &str) -> bool) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok().map(|n| (e.path(), n)))
        .filter(|(path, name)| keep(path, name))
        .map(|(_, name)| name)
        .collect();
    names.sort();
    names
}

/// The MIME type of a file, by extension.
fn mime_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "txt" | "md" | "toml" => "text/plain; charset=utf-8",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        _ => "application/octet-stream",
    }
}

/// Answers every connection on a task of its own and every request's file on the blocking pool,
/// so that neither a connection the browser keeps open nor a response it reads slowly (a large
/// file put off while it fetches the page's modules) holds up another.
async fn serve(listener: TcpListener, site: Arc<Site>) {
    loop {
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                eprintln!("serve: {e}");
                continue;
            }
        };
        let site = site.clone();
        tokio::spawn(async move {
            let service = service_fn(move |request| answer(request, site.clone()));
            if let Err(e) = http1::Builder::new().serve_connection(TokioIo::new(stream), service).await {
                eprintln!("serve: {e}");
            }
        });
    }
}

async fn answer(request: Request<Incoming>, site: Arc<Site>) -> Result<Response<Full<Bytes>>, Infallible> {
    if !matches!(*request.method(), Method::GET | Method::HEAD) {
        let mut response = Response::new(Full::from("method not allowed\n"));
        *response.status_mut() = StatusCode::METHOD_NOT_ALLOWED;
        return Ok(response);
    }
    let gzip_ok = request
        .headers()
        .get_all(header::ACCEPT_ENCODING)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(gzip::accepts_gzip);
    let url = request.uri().path().to_owned();
    let reply = tokio::task::spawn_blocking(move || site.reply(&url, gzip_ok)).await.unwrap_or_else(|_| Reply {
        status: 500,
        mime: "text/plain; charset=utf-8",
        body: b"the server failed to read the file\n".to_vec(),
        gzip: false,
    });
    let mut response = Response::new(Full::from(reply.body));
    *response.status_mut() = StatusCode::from_u16(reply.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(reply.mime));
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    // The page loads nothing from elsewhere; wasm compilation needs 'wasm-unsafe-eval'.
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; img-src 'self' blob: data:",
        ),
    );
    // Cross-origin isolation: the page's worker may then share memory with workers of its own
    // (the threaded wasm build, `web/wasm.js`); the page loads nothing from other origins.
    headers.insert("cross-origin-opener-policy", HeaderValue::from_static("same-origin"));
    headers.insert("cross-origin-embedder-policy", HeaderValue::from_static("require-corp"));
    // A file's reply depends on the request's encoding, so caches must key on it.
    headers.insert(header::VARY, HeaderValue::from_static("Accept-Encoding"));
    if reply.gzip {
        headers.insert(header::CONTENT_ENCODING, HeaderValue::from_static("gzip"));
    }
    Ok(response)
}

#[cfg(test)]
mod tests;
