//! End-to-end tests across the rig's crates live in tests/tests/.
