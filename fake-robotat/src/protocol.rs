//! The Robotat pose protocol on the wire (SPEC §3): a streaming request parser for one
//! connection and the reply encoder for both framings.
//!
//! Requests are JSON objects with no delimiter (`{"dst":1,"cmd":1,"pld":[1,2]}`), any
//! whitespace around or inside them, or the bytes `EXIT`. The parser finds each object's
//! end by brace matching (string-aware), so an object may arrive split over many reads
//! and several may arrive in one read.

use serde_json::Value;

use crate::config::Framing;

/// `dst` of the Robotat server.
pub const DST_ROBOTAT: i64 = 1;
/// `cmd` "get pose".
pub const CMD_GET_POSE: i64 = 1;
/// Most ids one request may name.
pub const MAX_IDS_PER_REQUEST: usize = 256;

const EXIT: &[u8] = b"EXIT";

/// One parsed request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Request {
    /// Get the poses of these ids, in this order.
    Pose { ids: Vec<u32> },
    /// The client ends its session.
    Exit,
}

/// Input that is not a pose request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RequestError {
    /// A well-formed request for a `dst`/`cmd` this server does not serve; the stream
    /// goes on after it.
    UnknownCommand { dst: i64, cmd: i64 },
    /// Not a request: the stream cannot be followed any more.
    Malformed(String),
    /// More than the per-connection cap is buffered without a complete request.
    Oversized { bytes: usize },
}

impl RequestError {
    /// Whether the connection must be closed.
    pub fn is_fatal(&self) -> bool {
        !matches!(self, RequestError::UnknownCommand { .. })
    }
}

/// Brace-matching state of the object being received.
#[derive(Clone, Debug, Default)]
struct Scan {
    /// Bytes of `buffer` already scanned.
    position: usize,
    depth: usize,
    in_string: bool,
    escaped: bool,
}

/// The request parser of one connection.
#[derive(Clone, Debug)]
pub struct RequestParser {
    buffer: Vec<u8>,
    scan: Scan,
    max_bytes: usize,
    failed: bool,
}

impl RequestParser {
    /// A parser that buffers at most `max_bytes` of one request.
    pub fn new(max_bytes: usize) -> RequestParser {
        RequestParser {
            buffer: Vec::new(),
            scan: Scan::default(),
            max_bytes,
            failed: false,
        }
    }

    /// Appends received bytes (call [`next_request`](Self::next_request) until `None` after
    /// each read, so the buffer never holds more than the cap plus one read). After a fatal
    /// error, input is ignored.
    pub fn feed(&mut self, bytes: &[u8]) {
        if !self.failed {
            self.buffer.extend_from_slice(bytes);
        }
    }

    /// Bytes buffered and not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buffer.len()
    }

    /// The next complete request, or `None` when more bytes are needed.
    pub fn next_request(&mut self) -> Option<Result<Request, RequestError>> {
        if self.failed {
            return None;
        }
        let result = self.next_inner();
        if matches!(&result, Some(Err(e)) if e.is_fatal()) {
            self.failed = true;
            self.buffer = Vec::new();
        }
        result
    }

    fn next_inner(&mut self) -> Option<Result<Request, RequestError>> {
        let start = self.buffer.iter().position(|b| !b.is_ascii_whitespace());
        let Some(start) = start else {
            self.buffer.clear();
            return None;
        };
        if start > 0 {
            self.buffer.drain(..start);
            self.scan = Scan::default();
        }
        match self.buffer[0] {
            b'{' => self.next_object(),
            b'E' => {
                let n = self.buffer.len().min(EXIT.len());
                if self.buffer[..n] != EXIT[..n] {
                    Some(Err(self.malformed_start()))
                } else if n == EXIT.len() {
                    self.buffer.drain(..n);
                    Some(Ok(Request::Exit))
                } else {
                    None
                }
            }
            _ => Some(Err(self.malformed_start())),
        }
    }

    fn malformed_start(&self) -> RequestError {
        let shown: String =
            String::from_utf8_lossy(&self.buffer[..self.buffer.len().min(16)]).into_owned();
        RequestError::Malformed(format!("expected a JSON object or EXIT, got {shown:?}"))
    }

    fn next_object(&mut self) -> Option<Result<Request, RequestError>> {
        let Some(end) = self.find_object_end() else {
            let bytes = self.buffer.len();
            return (bytes > self.max_bytes).then_some(Err(RequestError::Oversized { bytes }));
        };
        if end > self.max_bytes {
            return Some(Err(RequestError::Oversized { bytes: end }));
        }
        let parsed = serde_json::from_slice::<Value>(&self.buffer[..end]);
        self.buffer.drain(..end);
        self.scan = Scan::default();
        Some(match parsed {
            Ok(value) => interpret(&value),
            Err(e) => Err(RequestError::Malformed(format!("invalid JSON: {e}"))),
        })
    }

    /// Length of the complete object at the buffer's start, scanning only new bytes.
    fn find_object_end(&mut self) -> Option<usize> {
        let scan = &mut self.scan;
        while scan.position < self.buffer.len() {
            let byte = self.buffer[scan.position];
            scan.position += 1;
            if scan.in_string {
                match byte {
                    _ if scan.escaped => scan.escaped = false,
                    b'\\' => scan.escaped = true,
                    b'"' => scan.in_string = false,
                    _ => {}
                }
                continue;
            }
            match byte {
                b'"' => scan.in_string = true,
                b'{' | b'[' => scan.depth += 1,
                b'}' | b']' => {
                    scan.depth = scan.depth.saturating_sub(1);
                    if scan.depth == 0 {
                        return Some(scan.position);
                    }
                }
                _ => {}
            }
        }
        None
    }
}

/// Reads `dst`, `cmd` and `pld` of a request object.
fn interpret(value: &Value) -> Result<Request, RequestError> {
    let malformed = |m: &str| Err(RequestError::Malformed(m.to_string()));
    let Some(object) = value.as_object() else {
        return malformed("not a JSON object");
    };
    let integer = |key: &str| object.get(key).and_then(Value::as_i64);
    let (Some(dst), Some(cmd)) = (integer("dst"), integer("cmd")) else {
        return malformed("`dst` and `cmd` must be integers");
    };
    if (dst, cmd) != (DST_ROBOTAT, CMD_GET_POSE) {
        return Err(RequestError::UnknownCommand { dst, cmd });
    }
    let as_id = |v: &Value| v.as_u64().and_then(|id| u32::try_from(id).ok());
    let ids = match object.get("pld") {
        Some(Value::Array(items)) => {
            if items.len() > MAX_IDS_PER_REQUEST {
                return Err(RequestError::Malformed(format!(
                    "`pld` names {} ids, at most {MAX_IDS_PER_REQUEST} allowed",
                    items.len()
                )));
            }
            items.iter().map(as_id).collect::<Option<Vec<u32>>>()
        }
        Some(single) => as_id(single).map(|id| vec![id]),
        None => None,
    };
    match ids {
        Some(ids) => Ok(Request::Pose { ids }),
        None => malformed("`pld` must be a non-negative integer id or a list of them"),
    }
}

/// Encodes one reply: 7 numbers per body, in order, in the given framing.
pub fn encode_reply(framing: Framing, poses: &[[f64; 7]]) -> Vec<u8> {
    let mut out = String::with_capacity(16 + poses.len() * 72);
    if framing == Framing::Object {
        out.push_str("{\"data\":");
    }
    out.push('[');
    for (i, value) in poses.iter().flatten().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_number(&mut out, *value);
    }
    out.push(']');
    if framing == Framing::Object {
        out.push('}');
    }
    out.into_bytes()
}

/// Six decimals (µm, 1e-6 of a quaternion unit), trailing zeros trimmed, no `-0`.
fn push_number(out: &mut String, value: f64) {
    let value = if value.is_finite() { value } else { 0.0 };
    let text = format!("{value:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    out.push_str(if text == "-0" { "0" } else { text });
}
