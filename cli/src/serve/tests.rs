//! Tests of routing, path traversal and MIME types, against a real server on a free port.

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

fn get(port: u16, path: &str) -> String {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(stream, "GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").unwrap();
    let mut text = String::new();
    stream.read_to_string(&mut text).unwrap();
    text
}

#[test]
fn serves_with_mime_types_over_http() {
    let dir = site_dir();
    let server = Server::http("127.0.0.1:0").unwrap();
    let port = server.server_addr().to_ip().unwrap().port();
    let site = Site::new(&dir).unwrap();
    std::thread::spawn(move || serve(&server, &site));
    let wasm = get(port, "/pkg/adversar_wasm_bg.wasm");
    assert!(wasm.starts_with("HTTP/1.1 200"), "{wasm}");
    assert!(wasm.contains("Content-Type: application/wasm"), "{wasm}");
    assert!(get(port, "/main.js").contains("Content-Type: text/javascript"));
    assert!(get(port, "/maps/a.txt").contains("Content-Type: text/plain"));
    let evil = get(port, "/../secret.txt");
    assert!(evil.starts_with("HTTP/1.1 404") && !evil.contains("do not serve"), "{evil}");
    let evil = get(port, "/%2e%2e/secret.txt");
    assert!(evil.starts_with("HTTP/1.1 404") && !evil.contains("do not serve"), "{evil}");
    std::fs::remove_dir_all(&dir).unwrap();
}
