//! The output layer: what a run and a search leave for people and machines — a run's files
//! ([`files`]), the plots ([`plots`], their lines thinned by [`decimate`]), report.html ([`report_html`]), the summary in words
//! ([`report`]), JUnit ([`junit`]), `hil-runner compare`'s compare.json and compare.html ([`compare`],
//! [`compare_html`]), the reproducer of a search ([`reproducer`]), the files of shards and their merge ([`shards`]), a rerun's
//! trace compared ([`determinism`]), what a GitHub Actions job shows ([`github`]) and the live
//! and replay views in the browser (`view`, feature `cli`). It imports the model and the
//! errors below it, never the I/O layer beside it.

pub mod compare;
pub mod compare_html;
pub mod decimate;
pub mod determinism;
pub mod files;
pub mod github;
pub mod junit;
pub mod plots;
pub mod report;
pub mod report_html;
pub mod reproducer;
pub mod shards;
#[cfg(feature = "cli")]
pub mod view;
