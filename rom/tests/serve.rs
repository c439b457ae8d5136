//! The HTTP server over loopback: health, model description, a query with
//! its answer equal to `Model::query`'s, and the refusals (unknown or missing
//! parameter, bad JSON, oversized body, missing length, wrong method, unknown
//! path) with the right status codes; the ambiguous requests RFC 9112 and a
//! strict JSON reading refuse (duplicate keys, conflicting Content-Length,
//! unknown keys, `Transfer-Encoding: identity`), `Expect: 100-continue`
//! answered once; the connection cap answering 503 with `Retry-After`;
//! slow clients cut at the request deadline while a fast one is answered.
//! Bounded: every server stops by itself after the requests (or the time)
//! of its test.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::Arc;
use std::time::Duration;

use hoogoven_rom::Model;
use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{BasisChoice, FitOptions, fit_dataset};
use hoogoven_rom::serve::{ServeLimits, route, serve, timeout_from_secs};
use serde_json::Value;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

fn example_model() -> Arc<Model> {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let ds = Dataset::from_path(&path).unwrap();
    let options = FitOptions {
        ranks: vec![1, 2],
        bases: vec![BasisChoice::Legendre { degree: 2 }],
        ridges: vec![1e-8],
        ..FitOptions::default()
    };
    Arc::new(fit_dataset(&ds, &options).unwrap())
}

/// Starts a server on a free loopback port in its own thread.
fn start(model: &Arc<Model>, limits: ServeLimits) -> (SocketAddr, std::thread::JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let model = Arc::clone(model);
    let handle = std::thread::spawn(move || serve(model, listener, limits).unwrap());
    (addr, handle)
}

/// Sends `raw` and reads the whole answer as text (status lines, heads,
/// bodies), whatever it holds.
fn exchange(addr: SocketAddr, raw: &[u8]) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(raw).unwrap();
    let mut out = String::new();
    s.read_to_string(&mut out).unwrap();
    out
}

fn status_of(text: &str) -> u16 {
    text.split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0)
}

fn request(addr: std::net::SocketAddr, raw: &[u8]) -> (u16, Value) {
    let out = exchange(addr, raw);
    let body = out.split("\r\n\r\n").nth(1).unwrap();
    (status_of(&out), serde_json::from_str(body).unwrap())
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
    let model = example_model();
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let limits = ServeLimits {
        max_body_bytes: 1024,
        timeout: Duration::from_secs(5),
        max_requests: Some(11),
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

    let long = format!(
        "GET /health HTTP/1.1\r\nX-Long: {}\r\n\r\n",
        "y".repeat(9000)
    );
    assert_eq!(status_of(&exchange(addr, long.as_bytes())), 431);

    server.join().unwrap().unwrap();
}

/// Requests whose meaning is ambiguous are refused, not guessed: a JSON
/// object with a key twice (serde_json kept the last), two different
/// Content-Length headers (RFC 9112 6.3: 400), a top-level key other than
/// `params` (was ignored), `Transfer-Encoding: identity` (chunked not the
/// final coding: RFC 9112 6.3 says 400; it was refused as chunked, 411).
/// A chunked body is read. `Expect: 100-continue` gets its interim 100 at
/// once (clients waited a second for it) and exactly one final answer.
#[test]
fn server_refuses_ambiguous_requests() {
    let model = example_model();
    let limits = ServeLimits {
        max_body_bytes: 1024,
        max_requests: Some(8),
        ..ServeLimits::default()
    };
    let (addr, server) = start(&model, limits);

    let (st, v) = post(
        addr,
        r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0, "raceway_rate": 0.0019}}"#,
    );
    assert_eq!(st, 400, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("duplicate key \"raceway_rate\""), "{e}");

    let (st, v) = post(
        addr,
        r#"{"params": {"ore_coke": 3.0}, "params": {"ore_coke": 4.0}}"#,
    );
    assert_eq!(st, 400, "{v}");
    assert!(v["error"].as_str().unwrap().contains("\"params\""));

    let (st, v) = post(
        addr,
        r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0}, "mode": "fast"}"#,
    );
    assert_eq!(st, 400, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(e.contains("unknown key \"mode\""), "{e}");

    let body = r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0}}"#;
    let out = exchange(
        addr,
        format!(
            "POST /query HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\nContent-Length: {}\r\n\r\n{body}",
            body.len(),
            body.len() + 1
        )
        .as_bytes(),
    );
    assert_eq!(status_of(&out), 400, "{out}");

    let out = exchange(
        addr,
        format!(
            "POST /query HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: identity\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .as_bytes(),
    );
    assert_eq!(status_of(&out), 400, "{out}");

    let out = exchange(
        addr,
        format!(
            "POST /query HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n{:x}\r\n{body}\r\n0\r\n\r\n",
            body.len()
        )
        .as_bytes(),
    );
    assert_eq!(status_of(&out), 200, "{out}");

    // Expect: 100-continue, as curl sends it: wait (curl: up to 1 s) for
    // the interim answer, then send the body. The interim 100 must come at
    // once (it never came: each such client waited its second out).
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
    write!(
        s,
        "POST /query HTTP/1.1\r\nHost: x\r\nExpect: 100-continue\r\nContent-Length: {}\r\n\r\n",
        body.len()
    )
    .unwrap();
    let asked = Instant::now();
    let mut interim = [0u8; 256];
    let n = s.read(&mut interim).unwrap_or(0);
    let interim = String::from_utf8_lossy(&interim[..n]).into_owned();
    assert!(
        interim.starts_with("HTTP/1.1 100 Continue\r\n"),
        "{interim:?}"
    );
    assert!(asked.elapsed() < Duration::from_millis(500));
    s.write_all(body.as_bytes()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut rest = String::new();
    s.read_to_string(&mut rest).unwrap();
    let all = interim + &rest;
    let finals: Vec<&str> = all
        .lines()
        .filter(|l| l.starts_with("HTTP/1.") && !l.contains(" 100 "))
        .collect();
    assert_eq!(finals.len(), 1, "exactly one final answer:\n{all}");
    assert!(finals[0].contains(" 200 "), "{all}");
    assert_eq!(all.matches(" 100 Continue").count(), 1, "{all}");

    // Too large by its Content-Length: refused at once, no 100, one answer.
    let out = exchange(
        addr,
        b"POST /query HTTP/1.1\r\nHost: x\r\nExpect: 100-continue\r\nContent-Length: 5000\r\n\r\n",
    );
    assert_eq!(status_of(&out), 413, "{out}");
    assert_eq!(out.matches("HTTP/1.1 ").count(), 1, "{out}");

    server.join().unwrap();
}

/// Over the connection cap a client is told so: 503 with `Retry-After`,
/// a JSON body, and the connection closed gently (it used to be reset when
/// the client had sent its request, so the 503 was lost).
#[test]
fn over_the_connection_cap_clients_get_503_with_retry_after() {
    let model = example_model();
    let limits = ServeLimits {
        max_connections: 2,
        timeout: Duration::from_millis(1500),
        max_requests: Some(3),
        ..ServeLimits::default()
    };
    let (addr, server) = start(&model, limits);
    let idle: Vec<TcpStream> = (0..2).map(|_| TcpStream::connect(addr).unwrap()).collect();
    std::thread::sleep(Duration::from_millis(200));
    let out = exchange(
        addr,
        format!(
            "POST /query HTTP/1.1\r\nHost: x\r\nContent-Length: 2000\r\n\r\n{}",
            "x".repeat(2000)
        )
        .as_bytes(),
    );
    assert_eq!(status_of(&out), 503, "{out}");
    let (head, body) = out.split_once("\r\n\r\n").unwrap();
    assert!(
        head.to_ascii_lowercase().contains("\r\nretry-after: 1\r\n"),
        "{head}"
    );
    let v: Value = serde_json::from_str(body).unwrap();
    assert!(
        v["error"].as_str().unwrap().contains("2 connections"),
        "{v}"
    );
    drop(idle);
    server.join().unwrap();
}

/// Slow clients cannot lock others out. The timeout used to be per read,
/// so 33 clients dripping one byte per 0.5 s held every connection for as
/// long as they dripped and everyone else got 503. Here 40 such clients
/// drip (and reconnect when cut) for 4 s against a 1.5 s request deadline:
/// each is answered 408 and let go within 3 s, and a fast client querying
/// every 100 ms is answered 200 each time within 1 s.
#[test]
fn slow_clients_are_cut_at_the_deadline_while_a_fast_client_is_answered() {
    let model = example_model();
    let deadline = Duration::from_millis(1500);
    let limits = ServeLimits {
        timeout: deadline,
        max_uptime: Some(Duration::from_secs(6)),
        ..ServeLimits::default()
    };
    let (addr, server) = start(&model, limits);
    let stop = Arc::new(AtomicBool::new(false));
    let cut = Arc::new(AtomicUsize::new(0));
    let held_too_long = Arc::new(AtomicUsize::new(0));
    let drippers: Vec<_> = (0..40)
        .map(|_| {
            let (stop, cut, held_too_long) = (
                Arc::clone(&stop),
                Arc::clone(&cut),
                Arc::clone(&held_too_long),
            );
            std::thread::spawn(move || {
                let head = b"POST /query HTTP/1.1\r\nHost: x\r\nX-Slow: dripdripdripdripdripdrip";
                while !stop.load(Ordering::SeqCst) {
                    let Ok(mut s) = TcpStream::connect(addr) else {
                        continue;
                    };
                    let since = Instant::now();
                    s.set_read_timeout(Some(Duration::from_millis(1))).unwrap();
                    let mut answer = Vec::new();
                    // Read before each byte: the answer is taken before a
                    // write to a closed connection could reset it.
                    for &b in head.iter().cycle() {
                        let mut buf = [0u8; 512];
                        match s.read(&mut buf) {
                            Ok(0) => break,
                            Ok(n) => answer.extend_from_slice(&buf[..n]),
                            Err(_) => {}
                        }
                        if !answer.is_empty()
                            || stop.load(Ordering::SeqCst)
                            || s.write_all(&[b]).is_err()
                        {
                            break;
                        }
                        std::thread::sleep(Duration::from_millis(500));
                    }
                    if answer.starts_with(b"HTTP/1.1 408 ") {
                        cut.fetch_add(1, Ordering::SeqCst);
                    }
                    if since.elapsed() > deadline + Duration::from_millis(1500)
                        && !stop.load(Ordering::SeqCst)
                    {
                        held_too_long.fetch_add(1, Ordering::SeqCst);
                    }
                }
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let started = Instant::now();
    let mut answered = 0;
    while started.elapsed() < Duration::from_secs(4) {
        let t = Instant::now();
        let body = r#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0}}"#;
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
        write!(
            s,
            "POST /query HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        let mut out = String::new();
        let read = s.read_to_string(&mut out);
        assert!(read.is_ok(), "fast client: no answer within 1 s: {read:?}");
        assert_eq!(status_of(&out), 200, "fast client: {out}");
        assert!(t.elapsed() < Duration::from_secs(1));
        answered += 1;
        std::thread::sleep(Duration::from_millis(100));
    }
    stop.store(true, Ordering::SeqCst);
    for d in drippers {
        d.join().unwrap();
    }
    assert!(answered >= 20, "{answered} fast answers");
    assert!(
        cut.load(Ordering::SeqCst) >= 40,
        "{} slow clients answered 408",
        cut.load(Ordering::SeqCst)
    );
    assert_eq!(held_too_long.load(Ordering::SeqCst), 0);
    server.join().unwrap();
}

/// `hoogoven serve --timeout 1e300` used to panic after printing
/// "serving" (a Duration cannot hold it): the deadline is checked first,
/// and the error shows the number short.
#[test]
fn out_of_range_deadlines_are_refused_with_the_number() {
    assert_eq!(timeout_from_secs(2.5), Ok(Duration::from_millis(2500)));
    for bad in [1e300, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e-12] {
        let e = timeout_from_secs(bad).unwrap_err();
        assert!(e.contains("3600"), "{e}");
        assert!(e.len() < 160, "{e}");
    }
    let e = timeout_from_secs(1e300).unwrap_err();
    assert!(e.contains("1e300"), "{e}");
}

/// A parameter of 1e308 over a box 0.001 wide is 1e311 widths out, which
/// overflowed to infinity: `null` in the JSON answer, inf in the C ABI. The
/// distance now saturates at `f64::MAX` (documented) and stays flagged.
#[test]
fn a_huge_parameter_is_out_of_the_box_by_a_finite_distance() {
    let model = example_model();
    for x in [1e308, -1e308, f64::MAX] {
        let body = format!(r#"{{"params": {{"raceway_rate": {x:e}, "ore_coke": 3.0}}}}"#);
        let r = route(&model, "POST", "/query", body.as_bytes());
        assert_eq!(r.status, 200, "{}", r.body);
        assert_eq!(r.body["inside_box"], false);
        assert_eq!(
            r.body["out_of_box"]["raceway_rate"].as_f64(),
            Some(f64::MAX),
            "{x:e}: {}",
            r.body
        );
        assert_eq!(r.body["max_out_of_box"].as_f64(), Some(f64::MAX));
        let a = model.query(&[x, 3.0]).unwrap();
        assert_eq!(a.out_of_box[0], f64::MAX);
        assert_eq!(a.out_of_box[1], 0.0);
    }
}

/// A small deterministic generator (xorshift64*), so the garbage below is
/// the same on every run.
struct Garbage(u64);

impl Garbage {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// `good` with a few bytes replaced, deleted or repeated.
    fn mutate(&mut self, good: &[u8]) -> Vec<u8> {
        const PIECES: [&[u8]; 10] = [
            b"\"",
            b"{",
            b"}",
            b"1e308",
            b"-0",
            b"null",
            b"\xff",
            b",",
            b"\"params\"",
            b"\r\n",
        ];
        let mut out = good.to_vec();
        for _ in 0..1 + self.below(4) {
            let at = self.below(out.len() + 1);
            match self.below(3) {
                0 if at < out.len() => {
                    out.remove(at);
                }
                1 => {
                    let piece = PIECES[self.below(PIECES.len())];
                    out.splice(at..at, piece.iter().copied());
                }
                _ => {
                    let b = (self.next() & 0xff) as u8;
                    out.insert(at, b);
                }
            }
        }
        out
    }
}

/// Bad input never panics: 3000 mutated query bodies through the pure
/// route() answer 200, 400 or 422, each refusal with an error text; 150
/// mutated raw requests over the wire are answered or closed, and the
/// server answers a good request after them.
#[test]
fn garbage_requests_never_panic_and_the_server_keeps_answering() {
    let model = example_model();
    let mut g = Garbage(0x9e37_79b9_7f4a_7c15);
    let good = br#"{"params": {"raceway_rate": 0.0015, "ore_coke": 3.0}}"#;
    for _ in 0..3000 {
        let body = g.mutate(good);
        let r = route(&model, "POST", "/query", &body);
        assert!(
            [200, 400, 422].contains(&r.status),
            "{} for {:?}",
            r.status,
            String::from_utf8_lossy(&body)
        );
        if r.status != 200 {
            assert!(r.body["error"].as_str().is_some_and(|e| !e.is_empty()));
        }
    }

    let limits = ServeLimits {
        timeout: Duration::from_millis(300),
        max_requests: Some(151),
        ..ServeLimits::default()
    };
    let (addr, server) = start(&model, limits);
    let raw = format!(
        "POST /query HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{}",
        good.len(),
        String::from_utf8_lossy(good)
    );
    for _ in 0..150 {
        let bytes = g.mutate(raw.as_bytes());
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let _ = s.write_all(&bytes);
        let mut out = Vec::new();
        let _ = s.read_to_end(&mut out);
        let text = String::from_utf8_lossy(&out);
        assert!(
            out.is_empty() || text.starts_with("HTTP/1.1 "),
            "{text:?} for {:?}",
            String::from_utf8_lossy(&bytes)
        );
    }
    let (st, _) = post(addr, std::str::from_utf8(good).unwrap());
    assert_eq!(st, 200);
    server.join().unwrap();
}
