//! A small JSON scanner that never allocates: just enough to read the 32U4's
//! odometry report, the Robotat pose request and reply and the telemetry
//! datagram straight from a receive buffer, as a microcontroller would. It
//! tells a truncated document ([`JsonError::Incomplete`], wait for more bytes)
//! from a broken one ([`JsonError::Invalid`], drop it), and remembers where
//! and why a broken one broke ([`Scanner::fault`]).

use core::fmt;

/// Why a document could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonError {
    /// The bytes end before the value does: more may follow.
    Incomplete,
    /// The bytes are not JSON of the expected shape.
    Invalid,
}

/// What was wrong where a document broke (the wording of the usual JSON parsers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    ExpectedValue,
    ExpectedColon,
    ExpectedCommaOrBrace,
    ExpectedCommaOrBracket,
    KeyMustBeAString,
    TrailingComma,
    InvalidNumber,
    ControlCharacter,
    /// Nesting deeper than the scanner follows.
    TooDeep,
    TrailingCharacters,
    /// A value of another kind than the reader asked for.
    UnexpectedValue,
    /// The document ends inside a value.
    UnexpectedEnd,
}

impl fmt::Display for Syntax {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Syntax::ExpectedValue => "expected value",
            Syntax::ExpectedColon => "expected `:`",
            Syntax::ExpectedCommaOrBrace => "expected `,` or `}`",
            Syntax::ExpectedCommaOrBracket => "expected `,` or `]`",
            Syntax::KeyMustBeAString => "key must be a string",
            Syntax::TrailingComma => "trailing comma",
            Syntax::InvalidNumber => "invalid number",
            Syntax::ControlCharacter => {
                "control character (\\u0000-\\u001F) found while parsing a string"
            }
            Syntax::TooDeep => "recursion limit exceeded",
            Syntax::TrailingCharacters => "trailing characters",
            Syntax::UnexpectedValue => "unexpected value",
            Syntax::UnexpectedEnd => "EOF while parsing a value",
        })
    }
}

/// Where a document broke: what, and the byte offset from its start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fault {
    pub syntax: Syntax,
    pub offset: usize,
}

impl Fault {
    /// Line and column (both from 1) of the offending byte in `document`.
    pub fn line_column(&self, document: &[u8]) -> (usize, usize) {
        let before = &document[..self.offset.min(document.len())];
        let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        (line, self.offset - line_start + 1)
    }
}

/// Nesting deeper than this is refused rather than recursed into.
const MAX_DEPTH: u8 = 16;
/// Longest number token accepted (digits, sign, point, exponent).
const MAX_NUMBER_LEN: usize = 40;

/// A cursor over one JSON document in a byte slice.
pub struct Scanner<'a> {
    bytes: &'a [u8],
    pos: usize,
    fault: Option<Fault>,
}

impl<'a> Scanner<'a> {
    pub fn new(bytes: &'a [u8]) -> Scanner<'a> {
        Scanner {
            bytes,
            pos: 0,
            fault: None,
        }
    }

    /// Bytes consumed so far.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Where and why the document broke, after a [`JsonError::Invalid`].
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Records the first fault at the current position.
    fn invalid(&mut self, syntax: Syntax) -> JsonError {
        self.fault.get_or_insert(Fault {
            syntax,
            offset: self.pos,
        });
        JsonError::Invalid
    }

    fn skip_whitespace(&mut self) {
        while let Some(b' ' | b'\t' | b'\r' | b'\n') = self.bytes.get(self.pos) {
            self.pos += 1;
        }
    }

    /// The next significant byte, not consumed.
    pub fn peek(&mut self) -> Result<u8, JsonError> {
        self.skip_whitespace();
        self.bytes
            .get(self.pos)
            .copied()
            .ok_or(JsonError::Incomplete)
    }

    fn expect(&mut self, byte: u8, otherwise: Syntax) -> Result<(), JsonError> {
        if self.peek()? == byte {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.invalid(otherwise))
        }
    }

    /// A string's raw content between the quotes (escapes left as they are).
    pub fn string(&mut self) -> Result<&'a [u8], JsonError> {
        self.expect(b'"', Syntax::UnexpectedValue)?;
        self.string_body()
    }

    fn string_body(&mut self) -> Result<&'a [u8], JsonError> {
        let start = self.pos;
        loop {
            match self.bytes.get(self.pos) {
                None => return Err(JsonError::Incomplete),
                Some(b'"') => break,
                Some(b'\\') => self.pos += 2,
                Some(b) if *b < 0x20 => return Err(self.invalid(Syntax::ControlCharacter)),
                Some(_) => self.pos += 1,
            }
        }
        let content = &self.bytes[start..self.pos];
        self.pos += 1;
        Ok(content)
    }

    /// The characters of a number token, which must not run to the end of
    /// the bytes (more digits may follow).
    fn number_token(&mut self) -> Result<&'a [u8], JsonError> {
        self.skip_whitespace();
        let start = self.pos;
        while let Some(b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E') = self.bytes.get(self.pos) {
            self.pos += 1;
        }
        if self.pos == self.bytes.len() {
            return Err(JsonError::Incomplete);
        }
        let token = &self.bytes[start..self.pos];
        if token.is_empty() {
            return Err(self.invalid(Syntax::ExpectedValue));
        }
        if token.len() > MAX_NUMBER_LEN {
            self.pos = start;
            return Err(self.invalid(Syntax::InvalidNumber));
        }
        Ok(token)
    }

    /// A finite number.
    pub fn number(&mut self) -> Result<f64, JsonError> {
        let start = self.pos;
        let token = self.number_token()?;
        let parsed = core::str::from_utf8(token)
            .ok()
            .and_then(|text| text.parse::<f64>().ok());
        match parsed {
            Some(value) if value.is_finite() => Ok(value),
            _ => {
                self.pos = start;
                self.skip_whitespace();
                Err(self.invalid(Syntax::InvalidNumber))
            }
        }
    }

    /// A number that may be an integer: `Some` for `-?digits` within `i64`
    /// (no leading zeros), `None` for any other valid number (a fraction, an
    /// exponent, out of range).
    pub fn integer(&mut self) -> Result<Option<i64>, JsonError> {
        self.skip_whitespace();
        let start = self.pos;
        let token = self.number_token()?;
        let digits = token.strip_prefix(b"-").unwrap_or(token);
        let integral = !digits.is_empty()
            && digits.iter().all(u8::is_ascii_digit)
            && !(digits.len() > 1 && digits[0] == b'0');
        if integral {
            let text = core::str::from_utf8(token).map_err(|_| JsonError::Invalid)?;
            return Ok(text.parse::<i64>().ok());
        }
        self.pos = start;
        self.number().map(|_| None)
    }

    /// Reads an object, handing each member's key to `member`, which must
    /// consume the value (read it or [`Scanner::skip_value`]).
    pub fn object(
        &mut self,
        mut member: impl FnMut(&[u8], &mut Scanner<'a>) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.expect(b'{', Syntax::UnexpectedValue)?;
        if self.peek()? == b'}' {
            self.pos += 1;
            return Ok(());
        }
        loop {
            let key = match self.peek()? {
                b'"' => {
                    self.pos += 1;
                    self.string_body()?
                }
                _ => return Err(self.invalid(Syntax::KeyMustBeAString)),
            };
            self.expect(b':', Syntax::ExpectedColon)?;
            member(key, self)?;
            match self.peek()? {
                b',' => {
                    self.pos += 1;
                    if self.peek()? == b'}' {
                        return Err(self.invalid(Syntax::TrailingComma));
                    }
                }
                b'}' => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(self.invalid(Syntax::ExpectedCommaOrBrace)),
            }
        }
    }

    /// Reads an array, calling `item` for each element, which must consume it.
    pub fn array(
        &mut self,
        mut item: impl FnMut(&mut Scanner<'a>) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.expect(b'[', Syntax::UnexpectedValue)?;
        if self.peek()? == b']' {
            self.pos += 1;
            return Ok(());
        }
        loop {
            item(self)?;
            match self.peek()? {
                b',' => {
                    self.pos += 1;
                    if self.peek()? == b']' {
                        return Err(self.invalid(Syntax::TrailingComma));
                    }
                }
                b']' => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(self.invalid(Syntax::ExpectedCommaOrBracket)),
            }
        }
    }

    /// Consumes one value of any kind.
    pub fn skip_value(&mut self) -> Result<(), JsonError> {
        self.skip_nested(0)
    }

    fn skip_nested(&mut self, depth: u8) -> Result<(), JsonError> {
        if depth >= MAX_DEPTH {
            return Err(self.invalid(Syntax::TooDeep));
        }
        match self.peek()? {
            b'{' => self.object(|_, inner| inner.skip_nested(depth + 1)),
            b'[' => self.array(|inner| inner.skip_nested(depth + 1)),
            b'"' => self.string().map(|_| ()),
            b't' => self.literal(b"true"),
            b'f' => self.literal(b"false"),
            b'n' => self.literal(b"null"),
            _ => self.number().map(|_| ()),
        }
    }

    fn literal(&mut self, word: &[u8]) -> Result<(), JsonError> {
        let rest = &self.bytes[self.pos..];
        let n = rest.len().min(word.len());
        if rest[..n] != word[..n] {
            return Err(self.invalid(Syntax::ExpectedValue));
        }
        if n < word.len() {
            return Err(JsonError::Incomplete);
        }
        self.pos += word.len();
        Ok(())
    }

    /// Only whitespace is left after the document.
    pub fn end(&mut self) -> Result<(), JsonError> {
        self.skip_whitespace();
        if self.pos == self.bytes.len() {
            Ok(())
        } else {
            Err(self.invalid(Syntax::TrailingCharacters))
        }
    }
}

/// The number members of one object named in `keys` (other members are
/// skipped), and whether any of them appeared twice (the last one counts).
pub fn named_numbers<const N: usize>(
    scanner: &mut Scanner<'_>,
    keys: [&[u8]; N],
) -> Result<([Option<f64>; N], bool), JsonError> {
    let mut values = [None; N];
    let mut repeated = false;
    scanner.object(|key, s| match keys.iter().position(|k| *k == key) {
        Some(slot) => {
            repeated |= values[slot].is_some();
            values[slot] = Some(s.number()?);
            Ok(())
        }
        None => s.skip_value(),
    })?;
    Ok((values, repeated))
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;
    use std::string::String;

    #[test]
    fn reads_an_object_with_nested_values() {
        let doc = br#"{"a": 1.5, "skip": [1, {"b": null}, "x\"y"], "c": -2e1 }"#;
        let mut scanner = Scanner::new(doc);
        let (mut a, mut c) = (0.0, 0.0);
        scanner
            .object(|key, s| match key {
                b"a" => s.number().map(|v| a = v),
                b"c" => s.number().map(|v| c = v),
                _ => s.skip_value(),
            })
            .unwrap();
        assert_eq!((a, c), (1.5, -20.0));
        assert_eq!(scanner.position(), doc.len());
    }

    #[test]
    fn tells_truncated_from_broken() {
        let full = br#"{"a":[1,2,3],"b":true}"#;
        for cut in 0..full.len() {
            let mut scanner = Scanner::new(&full[..cut]);
            let result = scanner.object(|_, s| s.skip_value());
            assert_eq!(result, Err(JsonError::Incomplete), "cut at {cut}");
        }
        for broken in [
            &br#"{"a":1,}"#[..],
            br#"{"a" 1}"#,
            br#"{"a":1e999}"#,
            br#"[1]"#,
            b"{\"a\":tru}",
        ] {
            assert_eq!(
                Scanner::new(broken).object(|_, s| s.skip_value()),
                Err(JsonError::Invalid)
            );
        }
    }

    #[test]
    fn a_fault_says_what_and_where() {
        let cases: [(&[u8], Syntax, (usize, usize)); 6] = [
            (br#"{"a":1,}"#, Syntax::TrailingComma, (1, 8)),
            (b"{\n \"a\" 1}", Syntax::ExpectedColon, (2, 6)),
            (br#"{"a":1e999}"#, Syntax::InvalidNumber, (1, 6)),
            (br#"{1:2}"#, Syntax::KeyMustBeAString, (1, 2)),
            (br#"{"a":[1 2]}"#, Syntax::ExpectedCommaOrBracket, (1, 9)),
            (br#"{"a":nul}"#, Syntax::ExpectedValue, (1, 6)),
        ];
        for (doc, syntax, at) in cases {
            let mut scanner = Scanner::new(doc);
            assert_eq!(
                scanner.object(|_, s| s.skip_value()),
                Err(JsonError::Invalid)
            );
            let fault = scanner.fault().expect("a fault");
            assert_eq!(fault.syntax, syntax, "{}", String::from_utf8_lossy(doc));
            assert_eq!(
                fault.line_column(doc),
                at,
                "{}",
                String::from_utf8_lossy(doc)
            );
        }
    }

    #[test]
    fn integers_are_told_from_other_numbers() {
        let read = |doc: &[u8]| Scanner::new(doc).integer();
        assert_eq!(read(b"125 "), Ok(Some(125)));
        assert_eq!(read(b"-3,"), Ok(Some(-3)));
        assert_eq!(read(b"1.0]"), Ok(None));
        assert_eq!(read(b"1e2}"), Ok(None));
        assert_eq!(read(b"99999999999999999999 "), Ok(None));
        assert_eq!(read(b"01 "), Ok(None));
        assert_eq!(read(b"12"), Err(JsonError::Incomplete));
        assert_eq!(read(b"- "), Err(JsonError::Invalid));
    }

    #[test]
    fn refuses_deep_nesting() {
        let deep = [b'['; 64];
        let mut doc = br#"{"a":"#.to_vec();
        doc.extend_from_slice(&deep);
        let mut scanner = Scanner::new(&doc);
        assert_eq!(
            scanner.object(|_, s| s.skip_value()),
            Err(JsonError::Invalid)
        );
        assert_eq!(scanner.fault().map(|f| f.syntax), Some(Syntax::TooDeep));
    }
}
