//! Real-time adapters (pty, serial device, TCP agent port) around the sans-IO core.
