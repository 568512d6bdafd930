//! The Robotat pose protocol (SPEC §3) on TCP 1883, both directions.
//!
//! A request is a JSON object `{"dst":1,"cmd":1,"pld":ID}` (or `"pld":[ID,…]`)
//! with no delimiter: objects back to back, any whitespace around or inside
//! them, or the bytes `EXIT` to end the session. [`RequestFramer`] finds where
//! each request ends in a receive buffer (brace matching, string-aware, so a
//! request may arrive split over many reads and several in one read) and
//! [`decode_request`] reads one. The firmware sends [`PoseRequest`].
//!
//! A reply holds 7 numbers per body, `[x, y, z, qw, qx, qy, qz]`, in request
//! order, in one of two framings ([`Framing`]): a bare array (MATLAB/Python
//! toolboxes) or `{"data":[…]}` (field firmware). [`encode_pose_reply`]
//! writes one, [`parse_poses`] and [`parse_first_pose`] read either.

use core::fmt::{self, Write as _};

use crate::json::{Fault, JsonError, Scanner, Syntax};
use crate::FixedText;

/// `dst` of the Robotat server.
pub const DST_ROBOTAT: i64 = 1;
/// `cmd` "get pose".
pub const CMD_GET_POSE: i64 = 1;
/// Most ids one request may name.
pub const MAX_IDS_PER_REQUEST: usize = 256;

const EXIT: &[u8] = b"EXIT";

/// Longest single-id request: `{"dst":1,"cmd":1,"pld":4294967295}`.
pub const POSE_REQUEST_CAPACITY: usize = 40;

/// A single-id pose request in a fixed buffer.
pub type PoseRequest = FixedText<POSE_REQUEST_CAPACITY>;

/// Exactly `{"dst":1,"cmd":1,"pld":ID}`.
pub fn encode_pose_request(id: u32) -> PoseRequest {
    let mut request = PoseRequest::new();
    // 34 bytes at the most.
    let _ = write!(
        request,
        r#"{{"dst":{DST_ROBOTAT},"cmd":{CMD_GET_POSE},"pld":{id}}}"#
    );
    request
}

/// The ids of one pose request, in order.
#[derive(Clone, PartialEq, Eq)]
pub struct PoseIds {
    ids: [u32; MAX_IDS_PER_REQUEST],
    len: usize,
}

impl PoseIds {
    fn new() -> PoseIds {
        PoseIds {
            ids: [0; MAX_IDS_PER_REQUEST],
            len: 0,
        }
    }

    pub fn as_slice(&self) -> &[u32] {
        &self.ids[..self.len]
    }
}

impl fmt::Debug for PoseIds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

/// One request read off the stream (held inline: no heap, 1 KiB).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Request {
    /// Get the poses of these ids, in this order.
    Pose(PoseIds),
    /// The client ends its session.
    Exit,
}

/// Input that is not a pose request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RequestError {
    /// A well-formed request for a `dst`/`cmd` the server does not serve; the stream goes
    /// on after it.
    UnknownCommand { dst: i64, cmd: i64 },
    /// Not a request: the stream cannot be followed any more.
    Malformed(Malformed),
    /// More than the cap is buffered without a complete request.
    Oversized { bytes: usize },
}

impl RequestError {
    /// Whether the connection must be closed.
    pub fn is_fatal(&self) -> bool {
        !matches!(self, RequestError::UnknownCommand { .. })
    }
}

/// Bytes of a bad start shown in its message.
const SHOWN: usize = 16;

/// Why input is not a request.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Malformed {
    /// Neither `{` nor `EXIT` where a request starts: the first bytes there.
    BadStart { head: [u8; SHOWN], len: usize },
    /// Not JSON: what broke, at which line and column of the request.
    Json {
        syntax: Syntax,
        line: usize,
        column: usize,
    },
    /// `dst` or `cmd` missing or not an integer.
    NotIntegers,
    /// `pld` missing, or not a non-negative 32-bit id or list of them.
    BadIds,
    /// `pld` names more than [`MAX_IDS_PER_REQUEST`] ids.
    TooManyIds(usize),
}

impl fmt::Display for Malformed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Malformed::BadStart { head, len } => {
                f.write_str("expected a JSON object or EXIT, got \"")?;
                for chunk in head[..*len].utf8_chunks() {
                    for c in chunk.valid().chars() {
                        match c {
                            '\'' => f.write_char(c)?,
                            c => write!(f, "{}", c.escape_debug())?,
                        }
                    }
                    if !chunk.invalid().is_empty() {
                        f.write_char(char::REPLACEMENT_CHARACTER)?;
                    }
                }
                f.write_char('"')
            }
            Malformed::Json {
                syntax,
                line,
                column,
            } => write!(f, "invalid JSON: {syntax} at line {line} column {column}"),
            Malformed::NotIntegers => f.write_str("`dst` and `cmd` must be integers"),
            Malformed::BadIds => {
                f.write_str("`pld` must be a non-negative integer id or a list of them")
            }
            Malformed::TooManyIds(n) => write!(
                f,
                "`pld` names {n} ids, at most {MAX_IDS_PER_REQUEST} allowed"
            ),
        }
    }
}

/// Reads one request object (the bytes [`RequestFramer`] delimited).
pub fn decode_request(object: &[u8]) -> Result<Request, RequestError> {
    let mut dst = None;
    let mut cmd = None;
    let mut ids = PoseIds::new();
    let mut pld = Pld::Missing;
    let mut scanner = Scanner::new(object);
    let read = scanner.object(|key, s| {
        match key {
            b"dst" => dst = integer_value(s)?,
            b"cmd" => cmd = integer_value(s)?,
            b"pld" => pld = read_ids(s, &mut ids)?,
            _ => s.skip_value()?,
        }
        Ok(())
    });
    let read = read.and_then(|()| scanner.end());
    if let Err(e) = read {
        let fault = match (e, scanner.fault()) {
            (JsonError::Invalid, Some(fault)) => fault,
            _ => Fault {
                syntax: Syntax::UnexpectedEnd,
                offset: object.len(),
            },
        };
        let (line, column) = fault.line_column(object);
        return Err(RequestError::Malformed(Malformed::Json {
            syntax: fault.syntax,
            line,
            column,
        }));
    }
    let (Some(dst), Some(cmd)) = (dst, cmd) else {
        return Err(RequestError::Malformed(Malformed::NotIntegers));
    };
    if (dst, cmd) != (DST_ROBOTAT, CMD_GET_POSE) {
        return Err(RequestError::UnknownCommand { dst, cmd });
    }
    match pld {
        Pld::Ids => Ok(Request::Pose(ids)),
        Pld::TooMany(n) => Err(RequestError::Malformed(Malformed::TooManyIds(n))),
        Pld::Missing | Pld::Bad => Err(RequestError::Malformed(Malformed::BadIds)),
    }
}

/// What `pld` held.
enum Pld {
    Missing,
    Ids,
    Bad,
    TooMany(usize),
}

/// An integer member's value; `None` for any other value (consumed).
fn integer_value(s: &mut Scanner<'_>) -> Result<Option<i64>, JsonError> {
    match s.peek()? {
        b'-' | b'0'..=b'9' => s.integer(),
        _ => s.skip_value().map(|()| None),
    }
}

/// A 32-bit id; `None` for any other value (consumed).
fn id_value(s: &mut Scanner<'_>) -> Result<Option<u32>, JsonError> {
    Ok(integer_value(s)?.and_then(|v| u32::try_from(v).ok()))
}

fn read_ids(s: &mut Scanner<'_>, ids: &mut PoseIds) -> Result<Pld, JsonError> {
    ids.len = 0;
    if s.peek()? != b'[' {
        return Ok(match id_value(s)? {
            Some(id) => {
                ids.ids[0] = id;
                ids.len = 1;
                Pld::Ids
            }
            None => Pld::Bad,
        });
    }
    let (mut count, mut all_ids) = (0, true);
    s.array(|item| {
        match id_value(item)? {
            Some(id) if count < MAX_IDS_PER_REQUEST => ids.ids[count] = id,
            Some(_) => {}
            None => all_ids = false,
        }
        count += 1;
        Ok(())
    })?;
    ids.len = count.min(MAX_IDS_PER_REQUEST);
    Ok(if count > MAX_IDS_PER_REQUEST {
        Pld::TooMany(count)
    } else if all_ids {
        Pld::Ids
    } else {
        Pld::Bad
    })
}

/// Brace-matching state of the object being received.
#[derive(Clone, Debug, Default)]
struct Scan {
    /// Bytes of the object already scanned.
    position: usize,
    depth: usize,
    in_string: bool,
    escaped: bool,
}

/// What the buffered bytes hold.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Framed {
    /// No complete request yet; the first `skip` bytes (whitespace) may be dropped.
    Incomplete { skip: usize },
    /// A request or a refusal that took the first `len` bytes.
    Done {
        len: usize,
        outcome: Result<Request, RequestError>,
    },
}

/// The request parser of one connection: its receive buffer (the one allocation here, so
/// only with `std`), cut into requests by a [`RequestFramer`].
#[cfg(feature = "std")]
#[derive(Clone, Debug)]
pub struct RequestParser {
    buffer: std::vec::Vec<u8>,
    framer: RequestFramer,
    failed: bool,
}

#[cfg(feature = "std")]
impl RequestParser {
    /// A parser that buffers at most `max_bytes` of one request.
    pub fn new(max_bytes: usize) -> RequestParser {
        RequestParser {
            buffer: std::vec::Vec::new(),
            framer: RequestFramer::new(max_bytes),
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
        match self.framer.next(&self.buffer) {
            Framed::Incomplete { skip } => {
                self.buffer.drain(..skip);
                None
            }
            Framed::Done { len, outcome } => {
                self.buffer.drain(..len);
                if matches!(&outcome, Err(e) if e.is_fatal()) {
                    self.failed = true;
                    self.buffer = std::vec::Vec::new();
                }
                Some(outcome)
            }
        }
    }
}

/// Finds the requests in one connection's receive buffer. The buffer is the
/// caller's: it appends what arrives and drops what [`RequestFramer::next`]
/// says was used; the framer scans each byte once.
#[derive(Clone, Debug)]
pub struct RequestFramer {
    scan: Scan,
    max_bytes: usize,
}

impl RequestFramer {
    /// A framer for requests of at most `max_bytes`.
    pub fn new(max_bytes: usize) -> RequestFramer {
        RequestFramer {
            scan: Scan::default(),
            max_bytes,
        }
    }

    /// The next request at the start of `buffered`.
    pub fn next(&mut self, buffered: &[u8]) -> Framed {
        let Some(start) = buffered.iter().position(|b| !b.is_ascii_whitespace()) else {
            return Framed::Incomplete {
                skip: buffered.len(),
            };
        };
        let rest = &buffered[start..];
        let done = |len: usize, outcome| Framed::Done {
            len: start + len,
            outcome,
        };
        match rest[0] {
            b'{' => {
                let Some(end) = self.object_end(rest) else {
                    return if rest.len() > self.max_bytes {
                        done(0, Err(RequestError::Oversized { bytes: rest.len() }))
                    } else {
                        Framed::Incomplete { skip: start }
                    };
                };
                self.scan = Scan::default();
                if end > self.max_bytes {
                    return done(0, Err(RequestError::Oversized { bytes: end }));
                }
                done(end, decode_request(&rest[..end]))
            }
            b'E' => {
                let n = rest.len().min(EXIT.len());
                if rest[..n] != EXIT[..n] {
                    done(0, Err(bad_start(rest)))
                } else if n == EXIT.len() {
                    done(n, Ok(Request::Exit))
                } else {
                    Framed::Incomplete { skip: start }
                }
            }
            _ => done(0, Err(bad_start(rest))),
        }
    }

    /// Length of the complete object at the start of `object`, scanning only new bytes.
    fn object_end(&mut self, object: &[u8]) -> Option<usize> {
        let scan = &mut self.scan;
        while scan.position < object.len() {
            let byte = object[scan.position];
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

fn bad_start(rest: &[u8]) -> RequestError {
    let len = rest.len().min(SHOWN);
    let mut head = [0; SHOWN];
    head[..len].copy_from_slice(&rest[..len]);
    RequestError::Malformed(Malformed::BadStart { head, len })
}

/// Reply framing: a bare array (MATLAB/Python toolboxes) or `{"data":[…]}` (field firmware).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Framing {
    #[default]
    Array,
    Object,
}

/// Writes one reply: 7 numbers per body, in order, in the given framing;
/// six decimals (µm, 1e-6 of a quaternion unit), trailing zeros trimmed, a
/// non-finite value as 0. A negative zero is written `-0`, as the lab's server writes
/// the never-tracked row `[0,-0,0,1,0,-0,0]` (SPEC §3a); a negative value that rounds to
/// zero at six decimals is written `0` (its sign is rounded away with its digits).
pub fn encode_pose_reply(
    framing: Framing,
    poses: &[[f64; 7]],
    out: &mut impl fmt::Write,
) -> fmt::Result {
    if framing == Framing::Object {
        out.write_str("{\"data\":")?;
    }
    out.write_char('[')?;
    for (i, &value) in poses.iter().flatten().enumerate() {
        if i > 0 {
            out.write_char(',')?;
        }
        write_number(out, value)?;
    }
    out.write_char(']')?;
    if framing == Framing::Object {
        out.write_char('}')?;
    }
    Ok(())
}

/// Room for any finite f64 with six decimals (f64::MAX has 309 digits).
type NumberText = FixedText<330>;

fn write_number(out: &mut impl fmt::Write, value: f64) -> fmt::Result {
    let value = if value.is_finite() { value } else { 0.0 };
    if value == 0.0 && value.is_sign_negative() {
        return out.write_str("-0");
    }
    let mut text = NumberText::new();
    match micro_units(value) {
        Some(micro) => write_micro_units(&mut text, micro)?,
        None => write!(text, "{value:.6}")?,
    }
    let text = text.as_str().trim_end_matches('0').trim_end_matches('.');
    out.write_str(if text == "-0" { "0" } else { text })
}

/// `value` in millionths, rounded as `{:.6}` rounds it, when that is certain without the exact
/// decimal expansion: `|value| < 1e6` (so the product `value · 1e6`, below 2^40, is off the
/// exact one by at most half its ulp, 2^-14) and the product not within 1e-3 of a half, the
/// only place where the two could round apart. `None` otherwise (the formatter decides).
fn micro_units(value: f64) -> Option<i64> {
    if value.abs() >= 1e6 {
        return None;
    }
    let scaled = value * 1e6;
    let fraction = (scaled - scaled.trunc()).abs();
    if (fraction - 0.5).abs() < 1e-3 {
        return None;
    }
    Some(scaled.round() as i64)
}

/// Writes `micro` millionths as `{:.6}` would: sign, integer part, point, six digits.
fn write_micro_units(out: &mut impl fmt::Write, micro: i64) -> fmt::Result {
    let sign = if micro < 0 { "-" } else { "" };
    let magnitude = micro.unsigned_abs();
    write!(
        out,
        "{sign}{}.{:06}",
        magnitude / 1_000_000,
        magnitude % 1_000_000
    )
}

/// Why a reply could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseReplyError {
    Incomplete,
    Malformed,
    WrongLength,
}

impl fmt::Display for PoseReplyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PoseReplyError::Incomplete => "pose reply is truncated",
            PoseReplyError::Malformed => {
                "pose reply is not a JSON number array or an object with a data array"
            }
            PoseReplyError::WrongLength => {
                "pose reply holds fewer than 7 numbers or not a multiple of 7"
            }
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for PoseReplyError {}

impl From<JsonError> for PoseReplyError {
    fn from(e: JsonError) -> PoseReplyError {
        match e {
            JsonError::Incomplete => PoseReplyError::Incomplete,
            JsonError::Invalid => PoseReplyError::Malformed,
        }
    }
}

/// Walks the numbers of a reply in either framing, calling `number(index, value)`;
/// returns how many there were and how many bytes the reply took.
fn scan_reply(
    bytes: &[u8],
    mut number: impl FnMut(usize, f64),
) -> Result<(usize, usize), PoseReplyError> {
    let mut scanner = Scanner::new(bytes);
    let mut count = 0;
    let mut data_seen = false;
    let mut read_array = |s: &mut Scanner| {
        s.array(|item| {
            number(count, item.number()?);
            count += 1;
            Ok(())
        })
    };
    match scanner.peek()? {
        b'[' => read_array(&mut scanner)?,
        b'{' => scanner.object(|key, s| {
            if key == b"data" && !data_seen {
                data_seen = true;
                read_array(s)
            } else {
                s.skip_value()
            }
        })?,
        _ => return Err(PoseReplyError::Malformed),
    }
    if count < 7 || count % 7 != 0 {
        return Err(PoseReplyError::WrongLength);
    }
    Ok((count, scanner.position()))
}

/// A read reply: how many bodies it held and how many bytes it took.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplyExtent {
    pub bodies: usize,
    pub len: usize,
}

/// Every body's `[x, y, z, qw, qx, qy, qz]`, in request order, into `poses`
/// (bodies beyond its length are counted, not kept).
pub fn parse_poses(bytes: &[u8], poses: &mut [[f64; 7]]) -> Result<ReplyExtent, PoseReplyError> {
    let (count, len) = scan_reply(bytes, |i, v| {
        if let Some(body) = poses.get_mut(i / 7) {
            body[i % 7] = v;
        }
    })?;
    Ok(ReplyExtent {
        bodies: count / 7,
        len,
    })
}

/// The first body's `[x, y, z, qw, qx, qy, qz]` and the reply's length in bytes.
pub fn parse_first_pose(bytes: &[u8]) -> Result<([f64; 7], usize), PoseReplyError> {
    let mut pose = [[0.0; 7]];
    let extent = parse_poses(bytes, &mut pose)?;
    Ok((pose[0], extent.len))
}
