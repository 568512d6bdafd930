//! The `robotat-firmware` host binary.
fn main() {}
