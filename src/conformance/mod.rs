//! The SPIR-V conformance suite: every module vkao embeds runs on a device
//! with seeded inputs, under validation with synchronization validation,
//! and its output is compared with the CPU reference in
//! [`crate::reference`]. The result is a machine-readable report for
//! drivers and shader compilers: JSON and JUnit.
//!
//! Which modules a comparison covers is not declared by hand: it is read
//! from the device's dispatch counts (`Gpu::shader_uses`) over the run that
//! produced the compared image, and every embedded module must be
//! dispatched by some case, so a module cannot be left out. A comparison is
//! credited to every module its run dispatched, upstream nodes included.
//! Every case also appears in the report on its own, so a failing case that
//! no module row shows is still visible.
//!
//! Three callers share this code: the `vkao-conformance` binary (any
//! device, no checkout or shader compiler needed), the test harness
//! (`cargo test --test conformance`, which also pins every error in a
//! snapshot), and engines that want the suite in their own CI.

mod suite;
pub mod support;

pub use suite::run;

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Only modules whose name contains this, and the cases that dispatch
    /// them; `None` runs and reports everything.
    pub filter: Option<String>,
}

impl Options {
    /// Refuses a filter that matches no module, naming the modules, before
    /// any device work.
    pub fn check(&self) -> crate::Result<()> {
        let filter = self.filter.as_deref().unwrap_or("");
        if crate::shader::module_names().any(|m| m.contains(filter)) {
            return Ok(());
        }
        Err(crate::Error::InvalidInput {
            what: "conformance filter",
            problem: format!(
                "no module's name contains '{filter}'; the modules are {}",
                crate::shader::module_names().collect::<Vec<_>>().join(", ")
            ),
        })
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Report {
    /// The device's name, driver and compiler versions included.
    pub device: String,
    /// The human-readable result: every case, its comparisons, every module.
    pub summary: String,
    /// The same as JSON (schema in the README).
    pub json: String,
    /// The same as JUnit XML, a test case per module.
    pub junit: String,
    /// Every comparison's errors, exactly, one per line.
    pub snapshot: String,
    /// Modules reported.
    pub modules_total: usize,
    /// Modules whose every comparison passed, with no panic or validation message.
    pub modules_passed: usize,
    /// Cases that failed a comparison, panicked or drew validation messages.
    pub cases_failed: usize,
}

impl Report {
    /// Whether every module and every case passed.
    pub fn passed(&self) -> bool {
        self.modules_passed == self.modules_total && self.cases_failed == 0
    }

    /// Writes `report.json` and `junit.xml` into `dir` (created if need
    /// be), each whole or not at all.
    pub fn write(&self, dir: &std::path::Path) -> crate::Result<()> {
        std::fs::create_dir_all(dir).map_err(|source| crate::Error::Io {
            what: "creating",
            path: dir.to_owned(),
            source,
        })?;
        crate::fs::write_bytes_atomically(&dir.join("report.json"), self.json.as_bytes())?;
        crate::fs::write_bytes_atomically(&dir.join("junit.xml"), self.junit.as_bytes())
    }
}
