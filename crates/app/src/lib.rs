//! The application layer of alignlab: each analysis's run and its JSON document, the report
//! pages, the work estimates, the analysis-file loading and the CSV and text renderings.
//!
//! Everything a front end needs to run an analysis lives here; the `alignlab` binary only
//! parses its arguments, prints and writes what this crate returns. Nothing here prints:
//! messages, progress and the cancellation check go through [`observe::Observer`], which the
//! front end installs. Files are written only into folders the caller hands in (the report's
//! and the commands' staging folders, see `src/output.rs` of the binary, which stages,
//! commits and keeps the manifest).

#![deny(clippy::print_stdout, clippy::print_stderr)]

pub mod cmd;
pub mod csv;
pub mod fmt;
pub mod kinds;
pub mod load;
pub mod observe;
pub mod report;
pub mod schema;
pub mod work;

pub use kinds::{KINDS, Kind, Request, Response, RunOptions, run, run_as};
pub use observe::Observer;
