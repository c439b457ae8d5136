//! A small JSON-over-HTTP server for one model (std, feature `serve`), used
//! by `hoogoven serve`: `POST /query`, `GET /health`, `GET /model`.
//!
//! Built on `std::net` only: HTTP/1.1 with one request per connection
//! (`Connection: close`), a limit on the request size (head and body), read
//! and write timeouts, and a cap on connections handled at once. Plant
//! software on the same machine talks to it over loopback; the caller decides
//! the address (the CLI binds loopback unless told otherwise).
//!
//! Owns: request parsing and validation, routing, responses.
//! Must not: panic on any request, evaluate anything but `Model::query`, or
//! read more than the limits allow.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::string::{String, ToString};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use std::vec::Vec;
use std::{format, thread};

use serde_json::{Value, json};

use crate::json::{answer_json, model_summary_json, params_from_json};
use crate::model::{Answer, Model};

/// Limits of the server.
#[derive(Clone, Copy, Debug)]
pub struct ServeLimits {
    /// Largest request head (request line + headers) [bytes].
    pub max_head_bytes: usize,
    /// Largest request body [bytes].
    pub max_body_bytes: usize,
    /// Read and write timeout per connection.
    pub timeout: Duration,
    /// Most connections handled at once (more get 503).
    pub max_connections: usize,
    /// Stop after this many requests (None: serve forever). For tests.
    pub max_requests: Option<usize>,
}

impl Default for ServeLimits {
    fn default() -> Self {
        ServeLimits {
            max_head_bytes: 8 * 1024,
            max_body_bytes: 16 * 1024,
            timeout: Duration::from_secs(5),
            max_connections: 32,
            max_requests: None,
        }
    }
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
            let value: Value = match serde_json::from_slice(body) {
                Ok(v) => v,
                Err(e) => return error(400, format!("body is not JSON: {e}")),
            };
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

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Payload Too Large",
        422 => "Unprocessable Entity",
        431 => "Request Header Fields Too Large",
        503 => "Service Unavailable",
        _ => "Error",
    }
}

fn write_response(stream: &mut TcpStream, r: &Response) {
    let body = serde_json::to_string(&r.body).unwrap_or_else(|_| "{}".into());
    let head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        r.status,
        reason(r.status),
        body.len() + 1
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.write_all(b"\n");
    let _ = stream.flush();
}

/// Reads one request within the limits and answers it.
pub fn handle_connection(model: &Model, mut stream: TcpStream, limits: &ServeLimits) {
    let _ = stream.set_read_timeout(Some(limits.timeout));
    let _ = stream.set_write_timeout(Some(limits.timeout));
    let response = match read_request(&stream, limits) {
        Ok((method, path, body)) => route(model, &method, &path, &body),
        Err(r) => r,
    };
    write_response(&mut stream, &response);
    // NOTE: a refused request may leave unread bytes; closing on them makes
    // the kernel reset the connection before the client reads the answer.
    // Drain a bounded amount, briefly, after saying our piece.
    let _ = stream.shutdown(std::net::Shutdown::Write);
    let _ = stream.set_read_timeout(Some(Duration::from_millis(200)));
    let mut sink = [0u8; 4096];
    let mut drained = 0;
    while drained < 4 * (limits.max_head_bytes + limits.max_body_bytes) {
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(n) => drained += n,
        }
    }
}

fn read_request(
    stream: &TcpStream,
    limits: &ServeLimits,
) -> Result<(String, String, Vec<u8>), Response> {
    let mut reader =
        BufReader::new(stream.take((limits.max_head_bytes + limits.max_body_bytes + 1) as u64));
    let mut head_bytes = 0usize;
    let mut lines = Vec::new();
    loop {
        let mut line = Vec::new();
        let n = (&mut reader)
            .take((limits.max_head_bytes - head_bytes.min(limits.max_head_bytes) + 1) as u64)
            .read_until(b'\n', &mut line)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut => {
                    error(408, "request not received in time")
                }
                _ => error(400, format!("cannot read the request: {e}")),
            })?;
        head_bytes += n;
        if head_bytes > limits.max_head_bytes {
            return Err(error(
                431,
                format!("request head over {} bytes", limits.max_head_bytes),
            ));
        }
        if n == 0 || !line.ends_with(b"\n") {
            return Err(error(400, "request ended before its head did"));
        }
        let text = String::from_utf8(line).map_err(|_| error(400, "request head is not UTF-8"))?;
        let text = text.trim_end_matches(['\r', '\n']).to_string();
        if text.is_empty() {
            break;
        }
        lines.push(text);
    }
    let Some(request_line) = lines.first() else {
        return Err(error(400, "empty request"));
    };
    let mut parts = request_line.split(' ');
    let (Some(method), Some(target), Some(version)) = (parts.next(), parts.next(), parts.next())
    else {
        return Err(error(
            400,
            format!("malformed request line {request_line:?}"),
        ));
    };
    if !version.starts_with("HTTP/1.") {
        return Err(error(400, format!("{version}: only HTTP/1.x is served")));
    }
    let path = target.split('?').next().unwrap_or("").to_string();
    let mut content_length: Option<usize> = None;
    for h in &lines[1..] {
        let Some((name, value)) = h.split_once(':') else {
            return Err(error(400, format!("malformed header {h:?}")));
        };
        let name = name.trim().to_ascii_lowercase();
        if name == "content-length" {
            let n: usize = value.trim().parse().map_err(|_| {
                error(
                    400,
                    format!("Content-Length {:?} is not a number", value.trim()),
                )
            })?;
            content_length = Some(n);
        } else if name == "transfer-encoding" {
            return Err(error(
                411,
                "chunked bodies are not accepted; send Content-Length",
            ));
        }
    }
    let mut body = Vec::new();
    if method == "POST" {
        let Some(n) = content_length else {
            return Err(error(411, "POST needs a Content-Length"));
        };
        if n > limits.max_body_bytes {
            return Err(error(
                413,
                format!(
                    "body of {n} bytes; at most {} accepted",
                    limits.max_body_bytes
                ),
            ));
        }
        body.resize(n, 0);
        reader.read_exact(&mut body).map_err(|e| match e.kind() {
            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut => {
                error(408, "body not received in time")
            }
            _ => error(400, format!("body shorter than Content-Length {n}: {e}")),
        })?;
    }
    Ok((method.to_string(), path, body))
}

/// Serves `model` on `listener` until `limits.max_requests` (or forever).
pub fn serve(model: Arc<Model>, listener: TcpListener, limits: ServeLimits) -> std::io::Result<()> {
    let active = Arc::new(AtomicUsize::new(0));
    let mut served = 0usize;
    let mut handles = Vec::new();
    for stream in listener.incoming() {
        let mut stream = match stream {
            Ok(s) => s,
            Err(_) => continue,
        };
        served += 1;
        if active.load(Ordering::SeqCst) >= limits.max_connections {
            let _ = stream.set_write_timeout(Some(limits.timeout));
            write_response(&mut stream, &error(503, "too many connections; retry"));
        } else {
            active.fetch_add(1, Ordering::SeqCst);
            let model = Arc::clone(&model);
            let active = Arc::clone(&active);
            let handle = thread::spawn(move || {
                handle_connection(&model, stream, &limits);
                active.fetch_sub(1, Ordering::SeqCst);
            });
            if limits.max_requests.is_some() {
                handles.push(handle);
            }
        }
        if limits.max_requests.is_some_and(|m| served >= m) {
            break;
        }
    }
    for h in handles {
        let _ = h.join();
    }
    Ok(())
}
