//! The command-line convention of vkao's binaries and examples (feature
//! `cli`): clap derive for the flags; `-h`/`--help` prints to stdout and
//! exits 0; a usage error is one line on stderr that names the flag,
//! `TOOL: PROBLEM; see --help`, and exits 2.

use clap::error::ErrorKind;
use std::io::Write;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Parses the process's command line into `T`. `Err` carries the exit
/// status to end with: 0 after printing help or the version to stdout, 2
/// after one line on stderr naming what was wrong.
pub fn parse<T: clap::Parser>(tool: &'static str) -> Result<T, ExitCode> {
    let command = T::command().name(tool).color(clap::ColorChoice::Never);
    let parsed = command
        .try_get_matches()
        .and_then(|m| T::from_arg_matches(&m));
    parsed.map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            // Help that cannot be printed has no one to read it.
            let _ = write!(std::io::stdout(), "{}", e.render());
            ExitCode::SUCCESS
        }
        _ => usage_error(tool, first_line(&e.render().to_string())),
    })
}

/// clap's message without its "error: " prefix and the tip and usage
/// paragraphs that follow, so every usage error is one line. A newline
/// inside a value the user gave is written as `\n`, so the reason after
/// it is not lost with the rest of the paragraph.
fn first_line(rendered: &str) -> String {
    let message = rendered
        .split("\n\n")
        .next()
        .unwrap_or("")
        .trim_end()
        .replace('\n', "\\n");
    let message = if message.is_empty() {
        "invalid command line".to_owned()
    } else {
        message
    };
    message
        .strip_prefix("error: ")
        .map(str::to_owned)
        .unwrap_or(message)
}

/// Ends a run whose command line was refused after parsing (a flag that
/// does not apply, values that contradict each other): the same one-line
/// form and status as clap's own refusals.
pub fn usage_error(tool: &str, problem: impl std::fmt::Display) -> ExitCode {
    let _ = writeln!(std::io::stderr(), "{tool}: {problem}; see --help");
    ExitCode::from(2)
}

/// Set when a write to stdout found the reader gone; later lines have no
/// one to go to.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// One line to stdout. `println!` panics when stdout is full or closed;
/// this returns the error, so the run can stop and say so. A reader that
/// has gone is the exception: the reader chose to stop reading, so the
/// line is dropped and the run goes on to write its files and make its
/// checks (Rust ignores SIGPIPE, so the closed pipe is an EPIPE error).
pub fn line(text: std::fmt::Arguments) -> crate::Result<()> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    // Flushing each line puts a full disk's error on the line that hit it,
    // not on the exit-time flush, whose error Rust drops.
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        result => result.map_err(|source| crate::Error::Io {
            what: "writing",
            path: "standard output".into(),
            source,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::first_line;

    #[test]
    fn a_usage_error_is_one_line_whatever_the_value_holds() {
        let rendered = "error: invalid value 'gtao\n:x' for '--technique <SPEC>': no such preset\n\nFor more information, try '--help'.\n";
        assert_eq!(
            first_line(rendered),
            "invalid value 'gtao\\n:x' for '--technique <SPEC>': no such preset"
        );
        assert_eq!(first_line(""), "invalid command line");
    }
}
