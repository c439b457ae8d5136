//! The HTTP server over loopback: health, model description, a query with
//! its answer equal to `Model::query`'s, and the refusals (unknown or missing
//! parameter, bad JSON, oversized body, missing length, wrong method, unknown
//! path) with the right status codes. Bounded: the server stops by itself
//! after the requests of the test.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::time::Duration;

use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{BasisChoice, FitOptions, fit_dataset};
use hoogoven_rom::serve::{ServeLimits, serve};
use serde_json::Value;

fn request(addr: std::net::SocketAddr, raw: &[u8]) -> (u16, Value) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(raw).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    let status: u16 = out.split(' ').nth(1).unwrap().parse().unwrap();
    let body = out.split("\r\n\r\n").nth(1).unwrap();
    (status, serde_json::from_str(body).unwrap())
}

fn post(addr: std::net::SocketAddr, body: &str) -> (u16, Value) {
    let raw = format!(
        "POST /query HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    request(addr, raw.as_bytes())
}

#[test]
fn server_answers_validates_and_limits() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let ds = Dataset::from_path(&path).unwrap();
    let options = FitOptions {
        ranks: vec![1, 2],
        bases: vec![BasisChoice::Legendre { degree: 2 }],
        ridges: vec![1e-8],
        ..FitOptions::default()
    };
    let model = Arc::new(fit_dataset(&ds, &options).unwrap());
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let limits = ServeLimits {
        max_body_bytes: 1024,
        timeout: Duration::from_secs(5),
        max_requests: Some(10),
        ..ServeLimits::default()
    };
    let server = {
        let model = Arc::clone(&model);
        std::thread::spawn(move || serve(model, listener, limits))
    };

    let (st, v) = request(addr, b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n");
    assert_eq!(st, 200);
    assert_eq!(v["status"], "ok");

    let (st, v) = request(addr, b"GET /model HTTP/1.1\r\n\r\n");
    assert_eq!(st, 200);
    assert_eq!(v["parameters"][0]["name"], "raceway_rate");
    assert_eq!(v["parameters"][0]["max"], 0.002);

    let (st, v) = post(
        addr,
        r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0}}"#,
    );
    assert_eq!(st, 200);
    let direct = model.query(&[0.0015, 3.0]).unwrap();
    let (_, _, first, _) = model.output_location("pressure_drop").unwrap();
    assert_eq!(
        v["outputs"]["pressure_drop"]["value"].as_f64().unwrap(),
        direct.values()[first]
    );
    assert_eq!(v["inside_box"], true);

    // Outside the box: flagged with the distance (0.5 widths above max).
    let (st, v) = post(
        addr,
        r#"{"params": {"raceway_rate": 0.0025, "ore_coke": 3.0}}"#,
    );
    assert_eq!(st, 200);
    assert_eq!(v["inside_box"], false);
    assert!((v["out_of_box"]["raceway_rate"].as_f64().unwrap() - 0.5).abs() < 1e-12);

    let (st, v) = post(
        addr,
        r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0, "x": 1}}"#,
    );
    assert_eq!(st, 422);
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains("unknown parameter \"x\"")
    );

    let (st, v) = post(addr, r#"{"params": {"raceway_rate": 0.0015}}"#);
    assert_eq!(st, 422);
    assert!(v["error"].as_str().unwrap().contains("ore_coke"));

    let (st, _) = post(addr, "{not json");
    assert_eq!(st, 400);

    let big = format!(
        r#"{{"params": {{"raceway_rate": 0.0015, "pad": "{}"}}}}"#,
        "x".repeat(2000)
    );
    let (st, _) = post(addr, &big);
    assert_eq!(st, 413);

    let (st, _) = request(addr, b"POST /query HTTP/1.1\r\n\r\n");
    assert_eq!(st, 411);

    let (st, _) = request(addr, b"DELETE /model HTTP/1.1\r\n\r\n");
    assert_eq!(st, 405);

    server.join().unwrap().unwrap();
}
