//! Tests of routing, path traversal, MIME types and gzip encoding, against a real server on a free port.

use std::io::{Read, Write};
use std::net::TcpStream;

use super::*;

/// A throwaway checkout: web/ with a page and a bundle file, maps/, and a secret beside them.
fn site_dir() -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("adversar-serve-{}-{:?}", std::process::id(), std::thread::current().id()));
    for (path, text) in [
        ("web/index.html", "<!doctype html>"),
        ("web/main.js", "export {}"),
        ("web/pkg/adversar_wasm_bg.wasm", "\0asm"),
        ("maps/a.txt", "###\n#1#\n###\n"),
        ("maps/notes.md", "not a map"),
        ("pretrained/case_x/manifest.json", "{}"),
        ("pretrained/case_x/policy.safetensors", "weights"),
        ("pretrained/notes/readme.txt", "no manifest: not a policy"),
        ("pretrained/stray.json", "{}"),
        ("secret.txt", "do not serve"),
    ] {
        let path = dir.join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

#[test]
fn routes_files_listings_and_nothing_outside() {
    let dir = site_dir();
    let site = Site::new(&dir).unwrap();
    let web = dir.join("web").canonicalize().unwrap();
    assert_eq!(site.route("/"), Route::File(web.join("index.html")));
    assert_eq!(site.route("/main.js?v=1"), Route::File(web.join("main.js")));
    assert_eq!(site.route("/maps/index.json"), Route::Listing(vec!["a.txt".into()]));
    assert_eq!(site.route("/pretrained/index.json"), Route::Listing(vec!["case_x".into()]));
    let pretrained = dir.join("pretrained").canonicalize().unwrap();
    assert_eq!(site.route("/pretrained/case_x/manifest.json"), Route::File(pretrained.join("case_x/manifest.json")));
    for evil in [
        "/../secret.txt",
        "/%2e%2e/secret.txt",
        "/%2E%2E%2Fsecret.txt",
        "/maps/../secret.txt",
        "/maps/..%2f..%2fsecret.txt",
        "/..\\secret.txt",
        "/pkg/../../secret.txt",
        "/%00",
        "/%zz",
        "/web",
    ] {
        assert_eq!(site.route(evil), Route::NotFound, "{evil}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn symlinks_out_of_the_site_are_refused() {
    let dir = site_dir();
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir.join("secret.txt"), dir.join("web/link.txt")).unwrap();
    let site = Site::new(&dir).unwrap();
    assert_eq!(site.route("/link.txt"), Route::NotFound);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A server for the checkout at `dir` on a free port, answering on a thread of its own until the
/// test process ends.
fn start(dir: &Path) -> u16 {
    let site = Arc::new(Site::new(dir).unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_io().build().unwrap();
        runtime.block_on(async {
            let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
            tx.send(listener.local_addr().unwrap().port()).unwrap();
            serve(listener, site).await;
        });
    });
    rx.recv().unwrap()
}

fn get(port: u16, path: &str) -> String {
    let (head, body) = get_with(port, path, "");
    head + &String::from_utf8(body).unwrap()
}

/// The response's head (status line and headers, up to the blank line, lowercased: header names
/// are case-insensitive) and its body bytes.
fn get_with(port: u16, path: &str, headers: &str) -> (String, Vec<u8>) {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(stream, "GET {path} HTTP/1.1\r\nHost: localhost\r\n{headers}Connection: close\r\n\r\n").unwrap();
    let mut bytes = Vec::new();
    stream.read_to_end(&mut bytes).unwrap();
    let end = bytes.windows(4).position(|w| w == b"\r\n\r\n").unwrap() + 4;
    let body = bytes.split_off(end);
    let head = String::from_utf8(bytes).unwrap().to_lowercase();
    assert!(!head.contains("transfer-encoding"), "every body goes out with its length: {head}");
    (head, body)
}

/// A browser may leave a large response unread while it fetches other files; the server must
/// answer those meanwhile.
#[test]
fn a_response_left_unread_holds_up_no_other_request() {
    let dir = site_dir();
    std::fs::write(dir.join("web/pkg/adversar_wasm_bg.wasm"), vec![7u8; 64 << 20]).unwrap();
    let port = start(&dir);
    let mut unread = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(unread, "GET /pkg/adversar_wasm_bg.wasm HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(get(port, "/main.js")).unwrap());
    let reply = rx.recv_timeout(std::time::Duration::from_secs(20)).expect("/main.js waited for the unread response");
    assert!(reply.starts_with("http/1.1 200") && reply.ends_with("export {}"), "{reply}");
    drop(unread);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn serves_with_mime_types_over_http() {
    let dir = site_dir();
    let port = start(&dir);
    let wasm = get(port, "/pkg/adversar_wasm_bg.wasm");
    assert!(wasm.starts_with("http/1.1 200"), "{wasm}");
    assert!(wasm.contains("content-type: application/wasm"), "{wasm}");
    let script = get(port, "/main.js");
    assert!(script.contains("content-type: text/javascript"), "{script}");
    // Cross-origin isolated, so the worker can share memory with its own workers.
    assert!(script.contains("cross-origin-opener-policy: same-origin"), "{script}");
    assert!(script.contains("cross-origin-embedder-policy: require-corp"), "{script}");
    assert!(get(port, "/maps/a.txt").contains("content-type: text/plain"));
    let evil = get(port, "/../secret.txt");
    assert!(evil.starts_with("http/1.1 404") && !evil.contains("do not serve"), "{evil}");
    let evil = get(port, "/%2e%2e/secret.txt");
    assert!(evil.starts_with("http/1.1 404") && !evil.contains("do not serve"), "{evil}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gzip_when_accepted_and_smaller_plain_otherwise() {
    let dir = site_dir();
    // A bundle-like file that compresses well, as the real wasm does (about 5x).
    let wasm: Vec<u8> = (0..64 * 1024).map(|i| (i % 251) as u8 / 4).collect();
    std::fs::write(dir.join("web/pkg/adversar_wasm_bg.wasm"), &wasm).unwrap();
    let port = start(&dir);
    let browser = "Accept-Encoding: gzip, deflate, br, zstd\r\n";

    let (head, body) = get_with(port, "/pkg/adversar_wasm_bg.wasm", browser);
    assert!(head.starts_with("http/1.1 200") && head.contains("content-encoding: gzip"), "{head}");
    assert!(head.contains("content-type: application/wasm") && head.contains("vary: accept-encoding"), "{head}");
    assert!(body.len() < wasm.len() / 4, "{} bytes", body.len());
    let mut decoded = Vec::new();
    flate2::read::GzDecoder::new(body.as_slice()).read_to_end(&mut decoded).unwrap();
    assert!(decoded == wasm, "the gzip body does not decode to the file");

    for plain in ["", "Accept-Encoding: identity\r\n", "Accept-Encoding: gzip;q=0, br\r\n"] {
        let (head, body) = get_with(port, "/pkg/adversar_wasm_bg.wasm", plain);
        assert!(head.starts_with("http/1.1 200") && !head.contains("content-encoding"), "{plain}: {head}");
        assert!(body == wasm, "{plain}: the plain body is not the file");
    }
    // A file gzip would make larger goes out as it is.
    let (head, body) = get_with(port, "/main.js", browser);
    assert!(!head.contains("content-encoding") && body == b"export {}", "{head}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A browser opens several keep-alive connections at once and keeps them open; every one of them
/// must be answered while the others stay open.
#[test]
fn connections_opened_together_are_all_answered_while_they_stay_open() {
    let dir = site_dir();
    let port = start(&dir);
    for round in 0..20 {
        let start = std::sync::Arc::new(std::sync::Barrier::new(12));
        let (tx, rx) = std::sync::mpsc::channel();
        let held: Vec<_> = (0..12)
            .map(|_| {
                let (start, tx) = (start.clone(), tx.clone());
                std::thread::spawn(move || {
                    start.wait();
                    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
                    write!(stream, "GET /main.js HTTP/1.1\r\nHost: localhost\r\n\r\n").unwrap();
                    let mut head = Vec::new();
                    let mut byte = [0u8; 1];
                    while !head.ends_with(b"export {}") && stream.read(&mut byte).unwrap() == 1 {
                        head.push(byte[0]);
                    }
                    tx.send(()).unwrap();
                    stream // kept open, as a browser keeps its connections
                })
            })
            .collect();
        for k in 0..12 {
            rx.recv_timeout(std::time::Duration::from_secs(10))
                .unwrap_or_else(|_| panic!("round {round}: {k} of 12 connections answered in 10 s"));
        }
        drop(held.into_iter().map(|h| h.join().unwrap()).collect::<Vec<_>>());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
