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

// The command-line convention the examples follow too.
use vkao::cli as args;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Runs the SPIR-V conformance suite on a device and writes report.json and junit.xml.
#[derive(clap::Parser, Debug)]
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

/// One line to stdout. A closed stdout loses the summary, not the reports
/// or the status; any other failure (a full disk, /dev/full) fails the
/// run, as in every tool.
fn say(text: std::fmt::Arguments) -> vkao::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(vkao::Error::Io {
            what: "writing",
            path: "standard output".into(),
            source: e,
        }),
        _ => Ok(()),
    }
}

fn run(args: Args, options: &vkao::conformance::Options) -> vkao::Result<bool> {
    // The reports' place first: an unwritable --out is found before the run.
    vkao::fs::prepare_output_folder(&args.out, &["report.json", "junit.xml"])?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig {
        device: args.device,
        ..vkao::GpuConfig::validated()
    })?;
    let report = vkao::conformance::run(&gpu, options)?;
    if !args.quiet {
        say(format_args!("{}", report.summary.trim_end()))?;
    }
    report.write(&args.out)?;
    say(format_args!(
        "{}/{} modules pass on {}; reports: {} and {}",
        report.modules_passed,
        report.modules_total,
        report.device,
        args.out.join("report.json").display(),
        args.out.join("junit.xml").display()
    ))?;
    Ok(report.passed())
}

fn main() -> ExitCode {
    let mut args = match args::parse::<Args>("vkao-conformance") {
        Ok(a) => a,
        Err(status) => return status,
    };
    let options = vkao::conformance::Options {
        filter: args.filter.take(),
    };
    if let Err(e) = options.check() {
        return args::usage_error("vkao-conformance", format_args!("--filter: {e}"));
    }
    match run(args, &options) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "vkao-conformance: {e}");
            ExitCode::FAILURE
        }
    }
}
