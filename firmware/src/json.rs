//! A small JSON scanner that never allocates: just enough to read the 32U4's
//! odometry report object and the Robotat pose reply straight from a receive
//! buffer, as a microcontroller would. It tells a truncated document
//! ([`JsonError::Incomplete`], wait for more bytes) from a broken one
//! ([`JsonError::Invalid`], drop it).

/// Why a document could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonError {
    /// The bytes end before the value does: more may follow.
    Incomplete,
    /// The bytes are not JSON of the expected shape.
    Invalid,
}

/// Nesting deeper than this is refused rather than recursed into.
const MAX_DEPTH: u8 = 16;
/// Longest number token accepted (digits, sign, point, exponent).
const MAX_NUMBER_LEN: usize = 40;

/// A cursor over one JSON document in a byte slice.
pub struct Scanner<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Scanner<'a> {
    pub fn new(bytes: &'a [u8]) -> Scanner<'a> {
        Scanner { bytes, pos: 0 }
    }

    /// Bytes consumed so far.
    pub fn position(&self) -> usize {
        self.pos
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

    fn expect(&mut self, byte: u8) -> Result<(), JsonError> {
        if self.peek()? == byte {
            self.pos += 1;
            Ok(())
        } else {
            Err(JsonError::Invalid)
        }
    }

    /// A string's raw content between the quotes (escapes left as they are).
    pub fn string(&mut self) -> Result<&'a [u8], JsonError> {
        self.expect(b'"')?;
        let start = self.pos;
        loop {
            match self.bytes.get(self.pos) {
                None => return Err(JsonError::Incomplete),
                Some(b'"') => break,
                Some(b'\\') => self.pos += 2,
                Some(b) if *b < 0x20 => return Err(JsonError::Invalid),
                Some(_) => self.pos += 1,
            }
        }
        let content = &self.bytes[start..self.pos];
        self.pos += 1;
        Ok(content)
    }

    /// A finite number.
    pub fn number(&mut self) -> Result<f64, JsonError> {
        self.skip_whitespace();
        let start = self.pos;
        while let Some(b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E') = self.bytes.get(self.pos) {
            self.pos += 1;
        }
        if self.pos == self.bytes.len() {
            return Err(JsonError::Incomplete);
        }
        let token = &self.bytes[start..self.pos];
        if token.is_empty() || token.len() > MAX_NUMBER_LEN {
            return Err(JsonError::Invalid);
        }
        let text = core::str::from_utf8(token).map_err(|_| JsonError::Invalid)?;
        match text.parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(value),
            _ => Err(JsonError::Invalid),
        }
    }

    /// Reads an object, handing each member's key to `member`, which must
    /// consume the value (read it or [`Scanner::skip_value`]).
    pub fn object(
        &mut self,
        mut member: impl FnMut(&[u8], &mut Scanner<'a>) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.expect(b'{')?;
        if self.peek()? == b'}' {
            self.pos += 1;
            return Ok(());
        }
        loop {
            let key = self.string()?;
            self.expect(b':')?;
            member(key, self)?;
            match self.peek()? {
                b',' => self.pos += 1,
                b'}' => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(JsonError::Invalid),
            }
        }
    }

    /// Reads an array, calling `item` for each element, which must consume it.
    pub fn array(
        &mut self,
        mut item: impl FnMut(&mut Scanner<'a>) -> Result<(), JsonError>,
    ) -> Result<(), JsonError> {
        self.expect(b'[')?;
        if self.peek()? == b']' {
            self.pos += 1;
            return Ok(());
        }
        loop {
            item(self)?;
            match self.peek()? {
                b',' => self.pos += 1,
                b']' => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(JsonError::Invalid),
            }
        }
    }

    /// Consumes one value of any kind.
    pub fn skip_value(&mut self) -> Result<(), JsonError> {
        self.skip_nested(0)
    }

    fn skip_nested(&mut self, depth: u8) -> Result<(), JsonError> {
        if depth >= MAX_DEPTH {
            return Err(JsonError::Invalid);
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
            return Err(JsonError::Invalid);
        }
        if n < word.len() {
            return Err(JsonError::Incomplete);
        }
        self.pos += word.len();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn refuses_deep_nesting() {
        let deep = [b'['; 64];
        let mut doc = br#"{"a":"#.to_vec();
        doc.extend_from_slice(&deep);
        assert_eq!(
            Scanner::new(&doc).object(|_, s| s.skip_value()),
            Err(JsonError::Invalid)
        );
    }
}
