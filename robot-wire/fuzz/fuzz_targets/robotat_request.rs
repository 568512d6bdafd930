//! Fuzz target for the Robotat request framer and decoder: arbitrary bytes, split into reads at
//! arbitrary points, give the same requests and refusals as the whole stream; nothing panics,
//! and the buffer a caller keeps stays within the cap plus one read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robot_wire::robotat::{Request, RequestError, RequestParser};

const CAP: usize = 1024;

fuzz_target!(|data: &[u8]| {
    let Some((&split, bytes)) = data.split_first() else { return };
    let chunk = usize::from(split % 64) + 1;
    let whole = requests(&[bytes], CAP + bytes.len());
    let reads: Vec<&[u8]> = bytes.chunks(chunk).collect();
    assert_eq!(requests(&reads, CAP + chunk), whole);
});

/// The outcomes of a stream fed in `reads`, up to the first fatal one.
fn requests(reads: &[&[u8]], bound: usize) -> Vec<Result<Request, RequestError>> {
    let mut parser = RequestParser::new(CAP);
    let mut out = Vec::new();
    for read in reads {
        parser.feed(read);
        while let Some(outcome) = parser.next_request() {
            out.push(outcome);
        }
        assert!(parser.buffered() <= bound, "{} bytes held", parser.buffered());
    }
    out
}
