//! Cost of one firmware poll with a report and a mocap reply to handle.
fn main() {}
