//! The SPIR-V conformance suite (`vkao::conformance`) on the selected
//! device (`VKAO_DEVICE`, lavapipe in CI), with its reports written to
//! `conformance/report.json` and `conformance/junit.xml` under cargo's
//! `CARGO_TARGET_TMPDIR` (or the directory `VKAO_CONFORMANCE_DIR` names),
//! and every comparison's errors pinned in a per-device snapshot.
//!
//! Run it: `cargo test --features harness --test conformance`. The same
//! suite without a checkout: the `vkao-conformance` binary.

mod common;

use common::*;

fn main() {
    let gpu = gpu();
    let report = match vkao::conformance::run(&gpu, &Default::default()) {
        Ok(r) => r,
        Err(e) => panic!("the conformance suite could not run: {e}"),
    };
    print!("{}", report.summary);
    let dir = std::env::var_os("VKAO_CONFORMANCE_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("conformance"));
    if let Err(e) = report.write(&dir) {
        panic!("{e}");
    }
    assert_snapshot(
        &format!("conformance-{}.txt", device_slug(&gpu)),
        &report.snapshot,
    );
    println!(
        "\n{}/{} modules pass on {}; reports: {} and junit.xml",
        report.modules_passed,
        report.modules_total,
        report.device,
        dir.join("report.json").display()
    );
    if !report.passed() {
        std::process::exit(1);
    }
}
