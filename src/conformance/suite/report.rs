//! Running the cases and reporting them: per-case results, per-module
//! rows, the summary, report.json and junit.xml.

use super::*;

pub(super) fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panicked".into())
}

/// The name of a SPIR-V module's first entry point and its stage.
pub(super) fn entry_point(bytes: &[u8]) -> (String, &'static str) {
    let Ok(words) = crate::shader::reflect::words(bytes) else {
        return ("?".into(), "?");
    };
    let mut i = 5;
    while i < words.len() {
        let (op, len) = (words[i] & 0xffff, (words[i] >> 16) as usize);
        if len == 0 {
            break;
        }
        if op == 15 && i + 3 < words.len() {
            let stage = match words[i + 1] {
                0 => "vertex",
                4 => "fragment",
                5 => "compute",
                _ => "other",
            };
            let name: Vec<u8> = words[i + 3..i + len]
                .iter()
                .flat_map(|w| w.to_le_bytes())
                .take_while(|&b| b != 0)
                .collect();
            return (String::from_utf8_lossy(&name).into_owned(), stage);
        }
        i += len;
    }
    ("?".into(), "?")
}

/// JSON has no NaN or infinity: an error that is not finite is null.
pub(super) fn json_num(v: f32) -> Option<f32> {
    v.is_finite().then_some(v)
}

/// `s` as XML character data or a quoted attribute value: the five
/// markup characters escaped, and characters XML 1.0 cannot hold at all
/// (control characters other than tab, newline and return) replaced by
/// U+FFFD, so a panic message or a device name can never break the report.
pub(super) fn xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if c < ' ' || c == '\u{fffe}' || c == '\u{ffff}' => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}

pub(super) struct CaseResult {
    pub(super) name: &'static str,
    /// Everything the case dispatched.
    pub(super) used: Vec<ShaderUse>,
    pub(super) comparisons: Vec<Comparison>,
    /// A panic or validation messages: what went wrong besides the numbers.
    pub(super) problem: Option<String>,
}

impl CaseResult {
    pub(super) fn pass(&self) -> bool {
        self.problem.is_none()
            && !self.comparisons.is_empty()
            && self.comparisons.iter().all(Comparison::pass)
    }
}

pub(super) fn run_case(gpu: &Gpu, case: &Case) -> CaseResult {
    LAST_RUN.with(|r| r.borrow_mut().clear());
    let before = gpu.shaders().uses();
    // Counts, not the kept messages: the log keeps only the first few hundred.
    let loud = |r: &crate::gpu::ValidationReport| r.errors + r.warnings;
    let start = gpu.validation_log().report();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (case.run)(gpu)));
    end_run(gpu, &before);
    let mut problems = Vec::new();
    let comparisons = match outcome {
        Ok(c) => c,
        Err(p) => {
            problems.push(format!("panicked: {}", panic_text(p)));
            Vec::new()
        }
    };
    let report = gpu.validation_log().report();
    if loud(&report) > loud(&start) {
        problems.push(format!(
            "{} validation errors or warnings:\n{}",
            loud(&report) - loud(&start),
            report
                .messages
                .get(start.messages.len()..)
                .unwrap_or_default()
                .join("\n")
        ));
    }
    CaseResult {
        name: case.name,
        used: LAST_RUN.with(|r| r.borrow().clone()),
        comparisons,
        problem: (!problems.is_empty()).then(|| problems.join("; ")),
    }
}

/// One module's line in the report.
pub(super) struct ModuleRow<'a> {
    pub(super) module: &'static str,
    pub(super) entry: String,
    pub(super) stage: &'static str,
    pub(super) defines: String,
    pub(super) specializations: Vec<String>,
    /// The comparisons of runs that dispatched the module.
    pub(super) checks: Vec<(&'a CaseResult, &'a Comparison)>,
    /// Cases that dispatched it and then panicked or drew validation messages.
    pub(super) broken: Vec<&'a CaseResult>,
}

impl ModuleRow<'_> {
    pub(super) fn pass(&self) -> bool {
        !self.checks.is_empty()
            && self.broken.is_empty()
            && self.checks.iter().all(|(_, c)| c.pass())
    }
    pub(super) fn worst(&self, f: impl Fn(&Comparison) -> f32) -> f32 {
        self.checks.iter().map(|(_, c)| f(c)).fold(0.0, f32::max)
    }
}

pub(super) fn module_rows(results: &[CaseResult]) -> Vec<ModuleRow<'_>> {
    let manifest = crate::shader::manifest(crate::shader::MANIFEST);
    crate::shader::module_names()
        .map(|module| {
            let (entry, stage) = entry_point(crate::shader::module(module).unwrap());
            let defines = manifest
                .iter()
                .find(|e| e.name == module)
                .map(|e| {
                    e.defines
                        .iter()
                        .map(|(k, v)| format!("{k}={v}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                })
                .unwrap_or_default();
            let mut specializations: Vec<String> = results
                .iter()
                .flat_map(|r| r.used.iter())
                .filter(|u| u.module == module)
                .map(|u| u.specialization.clone())
                .collect();
            specializations.sort();
            specializations.dedup();
            let ran = |uses: &[ShaderUse]| uses.iter().any(|u| u.module == module);
            ModuleRow {
                module,
                entry,
                stage,
                defines,
                specializations,
                checks: results
                    .iter()
                    .flat_map(|r| r.comparisons.iter().map(move |c| (r, c)))
                    .filter(|(_, c)| ran(&c.modules))
                    .collect(),
                broken: results
                    .iter()
                    .filter(|r| r.problem.is_some() && ran(&r.used))
                    .collect(),
            }
        })
        .collect()
}

pub(super) fn summary(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "conformance on {} ({} modules, {} cases)",
        gpu.info().name,
        rows.len(),
        results.len()
    );
    for r in results {
        let _ = writeln!(
            out,
            "\n[{}] {}",
            if r.pass() { "pass" } else { "FAIL" },
            r.name
        );
        for c in &r.comparisons {
            let _ = writeln!(
                out,
                "  {} {:<70} max {:>10.3e} mean {:>10.3e} (≤ {:.3e}), {}",
                if c.pass() { "ok  " } else { "FAIL" },
                c.compared,
                c.max,
                c.mean,
                c.tol_mean,
                c.bound_text()
            );
        }
        if let Some(p) = &r.problem {
            let _ = writeln!(out, "  {p}");
        }
    }
    out.push('\n');
    for m in rows {
        let _ = writeln!(
            out,
            "{:<24} {:<4} {:>2} comparisons  max {:>10.3e}  mean {:>10.3e}{}",
            m.module,
            if m.pass() { "pass" } else { "FAIL" },
            m.checks.len(),
            m.worst(|c| c.max),
            m.worst(|c| c.mean),
            if m.checks.is_empty() {
                "  NOT RUN by any case"
            } else {
                ""
            }
        );
    }
    out
}

pub(super) fn comparison_json(case: &str, k: &Comparison) -> serde_json::Value {
    json!({
        "case": case,
        "compared": k.compared,
        "max_error": json_num(k.max),
        "mean_error": json_num(k.mean),
        "tolerance_mean": json_num(k.tol_mean),
        "bound": k.bound_json(),
        "pass": k.pass(),
    })
}

pub(super) fn report_json(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let info = gpu.info();
    let cases: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            let mut modules: Vec<&str> = r.used.iter().map(|u| u.module.as_str()).collect();
            modules.dedup();
            json!({
                "case": r.name,
                "pass": r.pass(),
                "problem": r.problem,
                "comparisons": r.comparisons.len(),
                "modules": modules,
            })
        })
        .collect();
    let modules: Vec<serde_json::Value> = rows
        .iter()
        .map(|m| {
            json!({
                "module": m.module,
                "entry_point": m.entry,
                "stage": m.stage,
                "defines": m.defines,
                "specializations": m.specializations,
                "max_error": json_num(m.worst(|c| c.max)),
                "mean_error": json_num(m.worst(|c| c.mean)),
                "pass": m.pass(),
                "problems": m
                    .broken
                    .iter()
                    .map(|r| format!("{}: {}", r.name, r.problem.as_deref().unwrap_or("")))
                    .collect::<Vec<_>>(),
                "comparisons": m
                    .checks
                    .iter()
                    .map(|(r, c)| comparison_json(r.name, c))
                    .collect::<Vec<_>>(),
            })
        })
        .collect();
    let report = json!({
        "device": info.name,
        "api_version": format!(
            "{}.{}.{}",
            vk::api_version_major(info.api_version),
            vk::api_version_minor(info.api_version),
            vk::api_version_patch(info.api_version)
        ),
        "modules_total": rows.len(),
        "modules_passed": rows.iter().filter(|m| m.pass()).count(),
        "cases": cases,
        "modules": modules,
    });
    // Serialising a Value cannot fail.
    let mut text = serde_json::to_string_pretty(&report).unwrap_or_default();
    text.push('\n');
    text
}

pub(super) fn report_junit(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let mut junit = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"vkao SPIR-V conformance on {}\" tests=\"{}\" failures=\"{}\">\n",
        xml(&gpu.info().name),
        rows.len() + results.len(),
        rows.iter().filter(|m| !m.pass()).count() + results.iter().filter(|r| !r.pass()).count()
    );
    for m in rows {
        let _ = writeln!(
            junit,
            "  <testcase classname=\"{}\" name=\"{} entry '{}' defines '{}' specializations [{}]\">",
            xml(m.module),
            m.stage,
            xml(&m.entry),
            xml(&m.defines),
            xml(&m.specializations.join("; "))
        );
        if !m.pass() {
            let mut why: Vec<String> = m
                .broken
                .iter()
                .map(|r| format!("{}: {}", r.name, r.problem.as_deref().unwrap_or("")))
                .collect();
            why.extend(
                m.checks
                    .iter()
                    .filter(|(_, c)| !c.pass())
                    .map(|(r, c)| format!("{}: {} over tolerance", r.name, c.compared)),
            );
            if m.checks.is_empty() {
                why.push("no case dispatched this module".into());
            }
            let _ = writeln!(junit, "    <failure message=\"{}\"/>", xml(&why.join("; ")));
        }
        let out: Vec<String> = m
            .checks
            .iter()
            .map(|(r, c)| {
                format!(
                    "{}: {}: max {:e} mean {:e}, {} ({})",
                    r.name,
                    c.compared,
                    c.max,
                    c.mean,
                    c.bound_text(),
                    if c.pass() { "pass" } else { "FAIL" }
                )
            })
            .collect();
        let _ = writeln!(
            junit,
            "    <system-out>{}</system-out>\n  </testcase>",
            xml(&out.join("\n"))
        );
    }
    // Every case is a test case too, so a failure no module row shows is
    // still in the report.
    for r in results {
        let _ = writeln!(
            junit,
            "  <testcase classname=\"case\" name=\"{}\">",
            xml(r.name)
        );
        if !r.pass() {
            let _ = writeln!(
                junit,
                "    <failure message=\"{}\"/>",
                xml(r
                    .problem
                    .as_deref()
                    .unwrap_or("a comparison is over its bound, or it compared nothing"))
            );
        }
        let _ = writeln!(junit, "  </testcase>");
    }
    junit.push_str("</testsuite>\n");
    junit
}

#[cfg(test)]
mod tests {
    use super::xml;

    #[test]
    fn xml_escapes_markup_and_replaces_what_xml_cannot_hold() {
        assert_eq!(xml("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&apos;");
        assert_eq!(xml("tab\tline\nreturn\r"), "tab\tline\nreturn\r");
        assert_eq!(
            xml("bell\u{7}nul\u{0}\u{ffff}"),
            "bell\u{fffd}nul\u{fffd}\u{fffd}"
        );
        assert_eq!(
            xml("lavapipe (LLVM 15.0.6, 256 bits)"),
            "lavapipe (LLVM 15.0.6, 256 bits)"
        );
    }
}
