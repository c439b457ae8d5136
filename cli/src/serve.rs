//! `hoogoven serve MODEL [--addr 127.0.0.1:8077]`: a surrogate model as JSON
//! over HTTP for plant software (`POST /query`, `GET /health`, `GET /model`).
//!
//! Owns: arguments, the loopback-by-default rule, start-up messages. Must
//! not: parse HTTP or evaluate anything itself (that is
//! `hoogoven_rom::serve`).

use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;

use hoogoven_rom::json::read_model;
use hoogoven_rom::serve::{ServeLimits, serve, timeout_from_secs};

/// Arguments of `hoogoven serve`.
#[derive(clap::Args)]
#[command(
    long_about = "Serve a surrogate model (from `hoogoven fit`) as JSON over HTTP.\n\n\
Endpoints:\n  POST /query   body {\"params\": {\"name\": value, ...}} -> outputs with held-out errors and \
out-of-box flags (as `hoogoven query`)\n  GET /health   -> {\"status\": \"ok\", ...}\n  GET /model    -> \
parameters with the training box, outputs, held-out errors, provenance\n\n\
Binds loopback (127.0.0.1) unless --allow-remote is given. One request per connection; requests over \
--max-body bytes get 413, a request not received whole within --timeout seconds 408, a connection over \
--max-connections 503 with Retry-After, ambiguous requests (a JSON key twice, an unknown key, \
conflicting Content-Length) 400, bad parameters 422 with the reason.",
    after_help = "Example:\n  hoogoven serve models/ebf.hgm --addr 127.0.0.1:8077 &\n  \
curl -s -X POST localhost:8077/query -d '{\"params\": {\"raceway_rate\": 0.0015, \"ore_coke\": 3}}'"
)]
pub struct ServeArgs {
    /// Model file (from `hoogoven fit`).
    pub model: PathBuf,
    /// Address to listen on (port 0 picks a free port, printed at start).
    #[arg(long, default_value = "127.0.0.1:8077")]
    pub addr: SocketAddr,
    /// Allow a non-loopback address (the server has no authentication).
    #[arg(long)]
    pub allow_remote: bool,
    /// Largest request body [bytes].
    #[arg(long, default_value_t = 16 * 1024)]
    pub max_body: usize,
    /// Deadline of a whole request, from connecting to its last byte [s]
    /// (0.001 to 3600).
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
    /// Most connections handled at once.
    #[arg(long, default_value_t = 256)]
    pub max_connections: usize,
    /// Stop after this many requests (for scripts and tests).
    #[arg(long)]
    pub max_requests: Option<usize>,
}

/// Loopback unless `--allow-remote`: the server has no authentication.
fn check_addr(addr: SocketAddr, allow_remote: bool) -> Result<(), String> {
    if !addr.ip().is_loopback() && !allow_remote {
        return Err(format!(
            "--addr {addr}: not a loopback address; the server has no authentication, so pass \
             --allow-remote to expose it beyond this machine"
        ));
    }
    Ok(())
}

pub fn run(args: &ServeArgs) -> Result<(), String> {
    check_addr(args.addr, args.allow_remote)?;
    // NOTE: every limit is checked before anything is read or bound, so a
    // bad one never follows a "serving" line.
    let timeout = timeout_from_secs(args.timeout).map_err(|e| format!("--timeout {e}"))?;
    let limits = ServeLimits {
        max_body_bytes: args.max_body,
        timeout,
        max_connections: args.max_connections.max(1),
        max_requests: args.max_requests,
        ..ServeLimits::default()
    };
    limits.check()?;
    let model = read_model(&args.model)?;
    let listener = TcpListener::bind(args.addr)
        .map_err(|e| format!("--addr {}: cannot listen: {e}", args.addr))?;
    let local = listener.local_addr().map_err(|e| e.to_string())?;
    eprintln!(
        "serving {} on http://{local} (POST /query, GET /health, GET /model)",
        args.model.display()
    );
    serve(Arc::new(model), listener, limits).map_err(|e| format!("server stopped: {e}"))
}

#[cfg(test)]
mod tests {
    use super::check_addr;

    /// The server binds beyond this machine only when told to.
    #[test]
    fn non_loopback_addresses_need_allow_remote() {
        for ok in ["127.0.0.1:8077", "[::1]:8077", "127.0.0.2:0"] {
            assert_eq!(check_addr(ok.parse().unwrap(), false), Ok(()), "{ok}");
        }
        for remote in ["0.0.0.0:8077", "[::]:8077", "192.0.2.7:8077"] {
            let e = check_addr(remote.parse().unwrap(), false).unwrap_err();
            assert!(e.contains("--allow-remote"), "{e}");
            assert_eq!(check_addr(remote.parse().unwrap(), true), Ok(()));
        }
    }
}
