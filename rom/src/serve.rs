//! A small JSON-over-HTTP server for one model (std, feature `serve`), used
//! by `hoogoven serve`: `POST /query`, `GET /health`, `GET /model`.
//!
//! HTTP/1.1 is parsed by hyper (request line, headers, Content-Length and
//! chunked bodies, `Expect: 100-continue`, the refusals RFC 9112 requires)
//! on a current-thread tokio runtime: one thread, every connection a task,
//! one request per connection (`Connection: close`). This module adds the
//! limits: a deadline per request (from accept to the last byte of the
//! body; 408 when missed), the size of the head (431) and of the body
//! (413), a cap on connections at once (over it: 503 with `Retry-After`).
//! Plant software on the same machine talks to it over loopback; the caller
//! decides the address (the CLI binds loopback unless told otherwise).
//!
//! Owns: the limits, routing ([`route`], a pure function of the request),
//! the JSON reading of a query and the responses.
//! Must not: panic on any request, evaluate anything but `Model::query`,
//! read more than the limits allow, or let a client hold a connection past
//! its deadline.

use std::convert::Infallible;
use std::string::{String, ToString};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use std::vec::Vec;
use std::{format, io};

use http_body_util::{BodyExt, Full, LengthLimitError, Limited};
use hyper::body::{Body, Bytes, Incoming};
use hyper::header::{CONNECTION, CONTENT_LENGTH, CONTENT_TYPE, HeaderValue, TRANSFER_ENCODING};
use hyper::server::conn::http1;
use hyper::service::service_fn;
use hyper::{Method, Request, StatusCode};
use hyper_util::rt::{TokioIo, TokioTimer};
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::sync::Semaphore;
use tokio::task::JoinSet;

use crate::json::{
    answer_json, fmt_number, model_summary_json, params_from_json, parse_json_strict,
};
use crate::model::{Answer, Model};

/// Longest request deadline [s] (an hour: beyond it a "deadline" guards
/// nothing, and `Duration` arithmetic stays far from overflow).
pub const MAX_TIMEOUT_S: f64 = 3600.0;
/// Shortest request deadline [s].
pub const MIN_TIMEOUT_S: f64 = 0.001;
/// Smallest head limit hyper can hold to [bytes] (its least read buffer).
pub const MIN_HEAD_BYTES: usize = 8192;
/// What a client over the connection cap is told to wait [s].
pub const RETRY_AFTER_S: u32 = 1;

/// Limits of the server.
#[derive(Clone, Copy, Debug)]
pub struct ServeLimits {
    /// Largest request head (request line + headers) [bytes]; at least
    /// [`MIN_HEAD_BYTES`].
    pub max_head_bytes: usize,
    /// Largest request body [bytes].
    pub max_body_bytes: usize,
    /// Deadline of a whole request, from accepting the connection to the
    /// last byte of its body (408 when missed); writing the answer gets as
    /// long again, at most 1 s. Between [`MIN_TIMEOUT_S`] and
    /// [`MAX_TIMEOUT_S`].
    pub timeout: Duration,
    /// Most connections handled at once (more get 503 with `Retry-After`).
    /// A connection is a task, not a thread: holding many costs little, and
    /// none is held past its deadline.
    pub max_connections: usize,
    /// Stop after accepting this many connections (None: serve forever). For
    /// tests and scripts.
    pub max_requests: Option<usize>,
    /// Stop accepting after this long, then finish the open requests (None:
    /// serve forever). For tests.
    pub max_uptime: Option<Duration>,
}

impl Default for ServeLimits {
    fn default() -> Self {
        ServeLimits {
            max_head_bytes: 8 * 1024,
            max_body_bytes: 16 * 1024,
            timeout: Duration::from_secs(5),
            max_connections: 256,
            max_requests: None,
            max_uptime: None,
        }
    }
}

impl ServeLimits {
    /// Checks the limits; the error names the field, its value and what
    /// would be valid.
    pub fn check(&self) -> Result<(), String> {
        let t = self.timeout.as_secs_f64();
        if !(MIN_TIMEOUT_S..=MAX_TIMEOUT_S).contains(&t) {
            return Err(format!(
                "timeout {} s: must be between {MIN_TIMEOUT_S} and {MAX_TIMEOUT_S} s",
                fmt_number(t)
            ));
        }
        if self.max_head_bytes < MIN_HEAD_BYTES {
            return Err(format!(
                "max_head_bytes {}: must be at least {MIN_HEAD_BYTES}",
                self.max_head_bytes
            ));
        }
        if self.max_connections == 0 {
            return Err("max_connections 0: must be at least 1".to_string());
        }
        Ok(())
    }
}

/// A request deadline of `secs` seconds, or an error with the number (short:
/// `1e300`, not 301 digits) and the valid range.
pub fn timeout_from_secs(secs: f64) -> Result<Duration, String> {
    if !(MIN_TIMEOUT_S..=MAX_TIMEOUT_S).contains(&secs) {
        return Err(format!(
            "{} s: a request deadline must be between {MIN_TIMEOUT_S} and {MAX_TIMEOUT_S} s",
            fmt_number(secs)
        ));
    }
    Ok(Duration::from_secs_f64(secs))
}

/// An HTTP response: status code and JSON body.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// Status code.
    pub status: u16,
    /// Body.
    pub body: Value,
}

fn error(status: u16, message: impl Into<String>) -> Response {
    Response {
        status,
        body: json!({ "error": message.into() }),
    }
}

/// Answers one parsed request (method, path without query string, body).
pub fn route(model: &Model, method: &str, path: &str, body: &[u8]) -> Response {
    match (method, path) {
        ("GET", "/health") => Response {
            status: 200,
            body: json!({
                "status": "ok",
                "dataset_hash": model.provenance.dataset_hash.as_str(),
                "parameters": model.params.len(),
                "values": model.n_values(),
            }),
        },
        ("GET", "/model") => Response {
            status: 200,
            body: model_summary_json(model),
        },
        ("POST", "/query") => {
            let value = match parse_json_strict(body) {
                Ok(v) => v,
                Err(e) => return error(400, format!("cannot read the body as JSON: {e}")),
            };
            if let Some(obj) = value.as_object().filter(|o| o.contains_key("params"))
                && let Some(k) = obj.keys().find(|k| k.as_str() != "params")
            {
                return error(
                    400,
                    format!(
                        "unknown key {k:?} in the request; the body is \
                         {{\"params\": {{\"name\": number, ...}}}}"
                    ),
                );
            }
            let params = match params_from_json(model, &value) {
                Ok(p) => p,
                Err(e) => return error(422, e),
            };
            let mut answer = Answer::EMPTY;
            match model.query_into(&params, &mut answer) {
                Ok(()) => Response {
                    status: 200,
                    body: answer_json(model, &params, &answer),
                },
                Err(e) => error(422, e.to_string()),
            }
        }
        (_, "/health") | (_, "/model") | (_, "/query") => error(
            405,
            format!("{method} {path}: use GET /health, GET /model or POST /query"),
        ),
        _ => error(
            404,
            format!("{path}: no such endpoint; use GET /health, GET /model or POST /query"),
        ),
    }
}

/// The bytes of a complete response, for the answers given without hyper
/// (over the cap, or a head that missed its deadline).
fn raw_response(r: &Response, extra_headers: &str) -> Vec<u8> {
    let body = json_body(r);
    let reason = StatusCode::from_u16(r.status)
        .ok()
        .and_then(|s| s.canonical_reason())
        .unwrap_or("Error");
    let mut out = format!(
        "HTTP/1.1 {} {reason}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\
         {extra_headers}Connection: close\r\n\r\n",
        r.status,
        body.len()
    )
    .into_bytes();
    out.extend_from_slice(&body);
    out
}

fn json_body(r: &Response) -> Vec<u8> {
    let mut body = serde_json::to_vec(&r.body).unwrap_or_else(|_| b"{}".to_vec());
    body.push(b'\n');
    body
}

fn hyper_response(r: &Response) -> hyper::Response<Full<Bytes>> {
    let mut out = hyper::Response::new(Full::new(Bytes::from(json_body(r))));
    *out.status_mut() = StatusCode::from_u16(r.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let headers = out.headers_mut();
    headers.insert(CONTENT_TYPE, HeaderValue::from_static("application/json"));
    headers.insert(CONNECTION, HeaderValue::from_static("close"));
    out
}

/// The body of a `POST`, read by `deadline` and within the body limit.
async fn read_body(
    req: Request<Incoming>,
    limits: &ServeLimits,
    deadline: tokio::time::Instant,
) -> Result<Vec<u8>, Response> {
    let headers = req.headers();
    if !headers.contains_key(CONTENT_LENGTH) && !headers.contains_key(TRANSFER_ENCODING) {
        return Err(error(
            411,
            "POST needs a Content-Length (or a chunked body)",
        ));
    }
    let too_large = || {
        error(
            413,
            format!(
                "body over {} bytes; at most that is accepted",
                limits.max_body_bytes
            ),
        )
    };
    // NOTE: refused on its announced length before a byte of it is read, so
    // a client that sent `Expect: 100-continue` gets no 100 and one answer.
    if req.body().size_hint().lower() > limits.max_body_bytes as u64 {
        return Err(too_large());
    }
    let body = Limited::new(req.into_body(), limits.max_body_bytes);
    match tokio::time::timeout_at(deadline, body.collect()).await {
        Ok(Ok(collected)) => Ok(collected.to_bytes().to_vec()),
        Ok(Err(e)) if e.downcast_ref::<LengthLimitError>().is_some() => Err(too_large()),
        Ok(Err(e)) => Err(error(400, format!("cannot read the body: {e}"))),
        Err(_) => Err(error(
            408,
            format!(
                "request not received within its deadline of {} s",
                fmt_number(limits.timeout.as_secs_f64())
            ),
        )),
    }
}

/// Answers one request whose head hyper has parsed.
async fn answer_request(
    model: &Model,
    limits: &ServeLimits,
    deadline: tokio::time::Instant,
    headed: &AtomicBool,
    req: Request<Incoming>,
) -> Result<hyper::Response<Full<Bytes>>, Infallible> {
    headed.store(true, Ordering::SeqCst);
    let method = req.method().as_str().to_string();
    let path = req.uri().path().to_string();
    let body = if req.method() == Method::POST {
        match read_body(req, limits, deadline).await {
            Ok(b) => b,
            Err(r) => return Ok(hyper_response(&r)),
        }
    } else {
        Vec::new()
    };
    Ok(hyper_response(&route(model, &method, &path, &body)))
}

/// Closes after the answer without a reset: the write side first, then what
/// the client still sends is read and dropped, briefly and boundedly
/// (closing on unread bytes makes the kernel reset the connection, and the
/// client may lose the answer).
async fn close_gently(mut stream: TcpStream, limits: &ServeLimits) {
    let _ = stream.shutdown().await;
    let until = tokio::time::Instant::now() + Duration::from_millis(200);
    let mut sink = [0u8; 4096];
    let mut drained = 0;
    while drained < 4 * (limits.max_head_bytes + limits.max_body_bytes) {
        match tokio::time::timeout_at(until, stream.read(&mut sink)).await {
            Ok(Ok(n)) if n > 0 => drained += n,
            _ => break,
        }
    }
}

/// Serves one connection: one request, answered by its deadline.
async fn answer_connection(
    model: &Model,
    mut stream: TcpStream,
    limits: &ServeLimits,
    accepted: Instant,
) {
    let deadline = tokio::time::Instant::from_std(accepted + limits.timeout);
    let headed = AtomicBool::new(false);
    let late_head = {
        let headed = &headed;
        let service = service_fn(move |req| answer_request(model, limits, deadline, headed, req));
        let mut builder = http1::Builder::new();
        builder
            .timer(TokioTimer::new())
            .header_read_timeout(None)
            .keep_alive(false)
            .max_header_size(limits.max_head_bytes)
            .max_buf_size(limits.max_head_bytes.max(MIN_HEAD_BYTES));
        let conn = builder.serve_connection(TokioIo::new(&mut stream), service);
        tokio::pin!(conn);
        match tokio::time::timeout_at(deadline, conn.as_mut()).await {
            Ok(_) => false,
            Err(_) if !headed.load(Ordering::SeqCst) => true,
            Err(_) => {
                // The body's own deadline has the answer written now; a
                // client that does not read it is not waited for long.
                let grace = limits.timeout.min(Duration::from_secs(1));
                let _ = tokio::time::timeout(grace, conn.as_mut()).await;
                false
            }
        }
    };
    if late_head {
        let r = error(
            408,
            format!(
                "request not received within its deadline of {} s",
                fmt_number(limits.timeout.as_secs_f64())
            ),
        );
        let grace = limits.timeout.min(Duration::from_secs(1));
        let _ = tokio::time::timeout(grace, stream.write_all(&raw_response(&r, ""))).await;
    }
    close_gently(stream, limits).await;
}

/// Tells a connection over the cap to come back later, without reading
/// its request.
async fn refuse_connection(mut stream: TcpStream, limits: &ServeLimits) {
    let r = error(
        503,
        format!(
            "busy: at most {} connections at once; retry after {RETRY_AFTER_S} s",
            limits.max_connections
        ),
    );
    let retry = format!("Retry-After: {RETRY_AFTER_S}\r\n");
    let grace = limits.timeout.min(Duration::from_secs(1));
    let _ = tokio::time::timeout(grace, stream.write_all(&raw_response(&r, &retry))).await;
    close_gently(stream, limits).await;
}

/// Serves `model` on `listener` until `limits.max_requests` or
/// `limits.max_uptime` (or forever). Limits that fail [`ServeLimits::check`]
/// are an `InvalidInput` error before anything is served.
pub fn serve(
    model: Arc<Model>,
    listener: std::net::TcpListener,
    limits: ServeLimits,
) -> io::Result<()> {
    limits
        .check()
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    listener.set_nonblocking(true)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()?;
    runtime.block_on(accept_loop(model, listener, limits))
}

async fn accept_loop(
    model: Arc<Model>,
    listener: std::net::TcpListener,
    limits: ServeLimits,
) -> io::Result<()> {
    let listener = tokio::net::TcpListener::from_std(listener)?;
    let stop_at = limits
        .max_uptime
        .and_then(|t| tokio::time::Instant::now().checked_add(t));
    // Connections being answered, and those being told 503: beyond both
    // caps a connection is closed at once, all the server can afford.
    let answering = Arc::new(Semaphore::new(limits.max_connections));
    let refusing = Arc::new(Semaphore::new(limits.max_connections));
    let mut tasks = JoinSet::new();
    let mut accepted = 0usize;
    while limits.max_requests.is_none_or(|m| accepted < m) {
        let next = match stop_at {
            Some(t) => match tokio::time::timeout_at(t, listener.accept()).await {
                Ok(r) => r,
                Err(_) => break,
            },
            None => listener.accept().await,
        };
        let stream = match next {
            Ok((stream, _)) => stream,
            Err(_) => {
                // Out of file descriptors or an aborted handshake: wait a
                // little rather than spin.
                tokio::time::sleep(Duration::from_millis(10)).await;
                continue;
            }
        };
        let now = Instant::now();
        accepted += 1;
        if let Ok(permit) = Arc::clone(&answering).try_acquire_owned() {
            let model = Arc::clone(&model);
            tasks.spawn(async move {
                answer_connection(&model, stream, &limits, now).await;
                drop(permit);
            });
        } else if let Ok(permit) = Arc::clone(&refusing).try_acquire_owned() {
            tasks.spawn(async move {
                refuse_connection(stream, &limits).await;
                drop(permit);
            });
        }
        while tasks.try_join_next().is_some() {}
    }
    while tasks.join_next().await.is_some() {}
    Ok(())
}
