//! Fuzz target for the Robotat request framer and decoder: arbitrary bytes, split into reads at
//! arbitrary points, give the same requests and refusals as the whole stream; nothing panics,
//! and the buffer a caller keeps stays within the cap plus one read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robot_wire::robotat::{Framed, Request, RequestError, RequestFramer};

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
    let mut framer = RequestFramer::new(CAP);
    let mut buffer = Vec::new();
    let mut out = Vec::new();
    for read in reads {
        buffer.extend_from_slice(read);
        loop {
            match framer.next(&buffer) {
                Framed::Incomplete { skip } => {
                    buffer.drain(..skip);
                    break;
                }
                Framed::Done { len, outcome } => {
                    buffer.drain(..len);
                    let fatal = matches!(&outcome, Err(e) if e.is_fatal());
                    out.push(outcome);
                    if fatal {
                        return out;
                    }
                }
            }
        }
        assert!(buffer.len() <= bound, "{} bytes held", buffer.len());
    }
    out
}
