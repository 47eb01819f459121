//! Runs vkao's SPIR-V conformance suite on a chosen device and writes its
//! JSON and JUnit reports: every embedded module, seeded inputs, outputs
//! compared with the CPU reference, validation and synchronization
//! validation on. Needs no checkout and no shader compiler: the modules
//! and the reference are in the binary.
//!
//!     cargo install --path .
//!     vkao-conformance --device llvmpipe --out conformance
//!
//! Exit status: 0 every module passed, 1 some did not or the run failed,
//! 2 the command line was wrong.

use clap::Parser;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Runs the SPIR-V conformance suite on a device and writes report.json and junit.xml.
#[derive(Parser, Debug)]
#[command(name = "vkao-conformance", version)]
struct Args {
    /// Run on the device whose name contains NAME (case-insensitive);
    /// default: VKAO_DEVICE, else a discrete GPU, else any GPU, else lavapipe.
    #[arg(long, value_name = "NAME")]
    device: Option<String>,
    /// Folder for report.json and junit.xml.
    #[arg(long, value_name = "DIR", default_value = "conformance")]
    out: PathBuf,
    /// Only modules whose name contains MODULE, and the cases that dispatch them.
    #[arg(long, value_name = "MODULE")]
    filter: Option<String>,
    /// Print only the last line, not every case and module.
    #[arg(long)]
    quiet: bool,
}

fn say(text: std::fmt::Arguments) {
    // A closed stdout loses the summary, not the reports or the status.
    let _ = writeln!(std::io::stdout(), "{text}");
}

fn run(args: Args) -> vkao::Result<bool> {
    let gpu = vkao::Gpu::new(&vkao::GpuConfig {
        device: args.device,
        ..vkao::GpuConfig::validated()
    })?;
    let options = vkao::conformance::Options {
        filter: args.filter,
    };
    let report = vkao::conformance::run(&gpu, &options)?;
    if !args.quiet {
        say(format_args!("{}", report.summary.trim_end()));
    }
    report.write(&args.out)?;
    say(format_args!(
        "{}/{} modules pass on {}; reports: {} and {}",
        report.modules_passed,
        report.modules_total,
        report.device,
        args.out.join("report.json").display(),
        args.out.join("junit.xml").display()
    ));
    Ok(report.passed())
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) if e.use_stderr() => {
            let text = e.render().to_string();
            let line = text.lines().next().unwrap_or("invalid command line");
            let _ = writeln!(
                std::io::stderr(),
                "vkao-conformance: {}; see --help",
                line.strip_prefix("error: ").unwrap_or(line)
            );
            return ExitCode::from(2);
        }
        Err(e) => {
            let _ = write!(std::io::stdout(), "{}", e.render());
            return ExitCode::SUCCESS;
        }
    };
    if let Some(f) = &args.filter {
        if !vkao::shader::module_names().any(|m| m.contains(f.as_str())) {
            let _ = writeln!(
                std::io::stderr(),
                "vkao-conformance: --filter '{f}' matches no module (the modules: {}); see --help",
                vkao::shader::module_names().collect::<Vec<_>>().join(", ")
            );
            return ExitCode::from(2);
        }
    }
    match run(args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "vkao-conformance: {e}");
            ExitCode::FAILURE
        }
    }
}
