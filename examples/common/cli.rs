//! Command-line plumbing shared by the examples, so that no user input and
//! no state of stdout makes one panic or report a result it did not deliver:
//! a stdout that is closed or full, and image files that must be written
//! whole or not at all. The command line itself is args.rs's.
//!
//! Exit statuses: 0 success, 1 the run failed, 2 the command line is wrong.
//! A stdout closed by its reader (`headless | head -1`) is not a failure of
//! the run: the reader chose to stop reading, so the lines it would have
//! read are dropped and the run goes on to write every file and make every
//! check, and its status says how those went. Ending at the closed pipe
//! instead would leave files unwritten and turn a failed check into a 0.
//! Rust ignores SIGPIPE, so the closed pipe arrives as an EPIPE write error.

// Each example uses a different part of this file.
#![allow(dead_code, unused_macros)]

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

pub use vkao::cli::line;

/// `println!` that returns `vkao::Result<()>` instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::cli::line(format_args!($($t)*))
    };
}

/// Writes to stderr without panicking: there is nowhere left to report a
/// failure to write the report.
pub fn complain(tool: &str, message: impl std::fmt::Display) {
    let _ = writeln!(std::io::stderr(), "{tool}: {message}");
}

/// Says a pipeline-cache problem the library kept (it prints nothing
/// itself): a cache that cannot be used costs start-up time, nothing more.
pub fn warn_about_cache(tool: &str, gpu: &vkao::Gpu) {
    if let Some(problem) = gpu.pipeline_cache_problem() {
        complain(tool, format_args!("warning: {problem}"));
    }
}

/// The exit status for a run's result, reporting its error.
pub fn exit(tool: &str, result: Result<(), impl std::fmt::Display>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            complain(tool, e);
            ExitCode::FAILURE
        }
    }
}

/// `v` as the JSON number that prints as `v` does (`0.1`, not the
/// `0.10000000149011612` of widening it to f64), and reads back as the same
/// f32; JSON has no infinity or NaN, so a non-finite `v` becomes null.
pub fn json_f32(v: f32) -> serde_json::Value {
    v.to_string()
        .parse::<f64>()
        .ok()
        .filter(|f| f.is_finite())
        .map_or(serde_json::Value::Null, Into::into)
}

/// Encodes `image` in the format its extension names and writes it through
/// [`vkao::fs::write_atomically`], so a failed write leaves no file behind.
pub fn save_image(path: &Path, image: impl Into<image::DynamicImage>) -> vkao::Result<()> {
    let failed = |e: image::ImageError| vkao::Error::Io {
        what: "writing",
        path: path.to_owned(),
        source: std::io::Error::other(e),
    };
    let format = image::ImageFormat::from_path(path).map_err(failed)?;
    // The EXR encoder seeks, so the file is encoded in memory first.
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.into().write_to(&mut bytes, format).map_err(failed)?;
    vkao::fs::write_bytes_atomically(path, bytes.get_ref())
}
