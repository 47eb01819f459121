//! Progress bars (indicatif) for the long runs: drawn on stderr while it is
//! a terminal, so a person watching sees how far the run is, and absent
//! when stderr goes to a file or a pipe, so logs hold no bar frames.

use std::io::IsTerminal;

/// A bar of `total` steps named `prefix`, or a hidden one off a terminal.
pub fn bar(prefix: &'static str, total: u64, unit: &str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}}) {{msg}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix);
    bar
}
