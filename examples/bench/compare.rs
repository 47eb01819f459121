//! `bench --compare BEFORE.json`: this run's ratios against an earlier
//! run's, per technique and per pass, so a change's effect is one command.
//! Ratios, not milliseconds: they are what holds still between runs.

use std::path::Path;

/// One technique and preset of a report.
pub struct Entry {
    pub technique: String,
    pub quality: String,
    pub ratio: f64,
    /// Each pass's median as a ratio to the same run's floor.
    pub passes: Vec<(String, f64)>,
}

/// What a comparison needs of a run.
pub struct Report {
    pub size: (u64, u64),
    pub entries: Vec<Entry>,
}

fn bad(path: &Path, problem: impl Into<String>) -> vkao::Error {
    vkao::Error::InvalidInput {
        what: "--compare report",
        problem: format!(
            "{}: {}; give a file written by `bench --json`",
            path.display(),
            problem.into()
        ),
    }
}

/// Reads a report `bench --json` wrote.
pub fn load(path: &Path) -> vkao::Result<Report> {
    // A report of every preset at every size is a few kilobytes.
    let bytes = vkao::fs::read_input(path, "reading the report to compare against", 16 << 20)?;
    let text = String::from_utf8(bytes).map_err(|_| bad(path, "not UTF-8 text"))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(path, format!("not JSON ({e})")))?;
    // The schema `bench --json` writes, field by field: anything else
    // (another tool's JSON, a hand-made stub) is refused, naming the field,
    // instead of comparing as "0x0" with every row new.
    let positive = |v: &serde_json::Value, field: &str| {
        v.as_f64()
            .filter(|f| f.is_finite() && *f >= 1e-9)
            .ok_or_else(|| {
                bad(
                    path,
                    format!("{field} is missing or not a positive finite number"),
                )
            })
    };
    let floor = positive(&json["floor_ms"], "floor_ms")?;
    let side = |i: usize| {
        json["size"][i]
            .as_u64()
            .filter(|&s| s >= 1)
            .ok_or_else(|| bad(path, "size is not [width, height] of positive integers"))
    };
    let size = (side(0)?, side(1)?);
    let results = json["results"]
        .as_array()
        .filter(|r| !r.is_empty())
        .ok_or_else(|| bad(path, "results is missing or empty"))?;
    let mut entries: Vec<Entry> = Vec::new();
    for (i, r) in results.iter().enumerate() {
        let text = |key: &str| {
            r[key]
                .as_str()
                .map(str::to_owned)
                .ok_or_else(|| bad(path, format!("results[{i}] has no {key}")))
        };
        let ms = positive(&r["median_ms"], &format!("results[{i}].median_ms"))?;
        // Reports since the floor was paired with each frame carry their own
        // ratio and floor; older ones divide by the run's floor_ms.
        let own_floor = match r.get("floor_ms") {
            Some(f) => positive(f, &format!("results[{i}].floor_ms"))?,
            None => floor,
        };
        let ratio = match r.get("ratio_to_floor") {
            Some(v) => positive(v, &format!("results[{i}].ratio_to_floor"))?,
            None => ms / own_floor,
        };
        let passes = r["passes"]
            .as_array()
            .map(|ps| {
                ps.iter()
                    .filter_map(|p| {
                        Some((
                            p["name"].as_str()?.to_owned(),
                            p["median_ms"]
                                .as_f64()
                                .filter(|m| m.is_finite() && *m >= 0.0)?
                                / own_floor,
                        ))
                    })
                    .collect()
            })
            .unwrap_or_default();
        let entry = Entry {
            technique: text("technique")?,
            quality: text("quality")?,
            ratio,
            passes,
        };
        if entries
            .iter()
            .any(|e| (&e.technique, &e.quality) == (&entry.technique, &entry.quality))
        {
            return Err(bad(
                path,
                format!("results[{i}] repeats {} {}", entry.technique, entry.quality),
            ));
        }
        entries.push(entry);
    }
    Ok(Report { size, entries })
}

impl Report {
    pub fn from_run(run: &super::Run) -> Report {
        Report {
            size: (u64::from(run.width), u64::from(run.height)),
            entries: run
                .rows
                .iter()
                .map(|r| Entry {
                    technique: r.technique.clone(),
                    quality: r.quality.clone(),
                    ratio: r.ratio,
                    passes: r
                        .passes
                        .iter()
                        .map(|(n, ms)| (n.clone(), ms / r.floor_ms))
                        .collect(),
                })
                .collect(),
        }
    }
}

fn change(before: f64, after: f64) -> String {
    format!("{:+.1}%", (after / before - 1.0) * 100.0)
}

/// The comparison as text, one line per technique and one per pass.
pub fn format(before: &Report, after: &Report) -> String {
    let mut out = String::new();
    if before.size != after.size {
        out.push_str(&format!(
            "note: the earlier run was {}x{}, this one {}x{}; ratios to the floor compare only roughly across sizes\n",
            before.size.0, before.size.1, after.size.0, after.size.1
        ));
    }
    out.push_str(&format!(
        "{:<8} {:<20} {:>12} {:>12} {:>8}\n",
        "tech", "quality / pass", "before ×fl", "after ×fl", "change"
    ));
    for a in &after.entries {
        let Some(b) = before
            .entries
            .iter()
            .find(|b| b.technique == a.technique && b.quality == a.quality)
        else {
            out.push_str(&format!(
                "{:<8} {:<20} {:>12} {:>12.2} {:>8}\n",
                a.technique, a.quality, "—", a.ratio, "new"
            ));
            continue;
        };
        out.push_str(&format!(
            "{:<8} {:<20} {:>12.2} {:>12.2} {:>8}\n",
            a.technique,
            a.quality,
            b.ratio,
            a.ratio,
            change(b.ratio, a.ratio)
        ));
        for (name, ratio) in &a.passes {
            match b.passes.iter().find(|(n, _)| n == name) {
                Some((_, was)) => out.push_str(&format!(
                    "{:<8}   {:<18} {:>12.2} {:>12.2} {:>8}\n",
                    "",
                    name,
                    was,
                    ratio,
                    change(*was, *ratio)
                )),
                None => out.push_str(&format!(
                    "{:<8}   {:<18} {:>12} {:>12.2} {:>8}\n",
                    "", name, "—", ratio, "new"
                )),
            }
        }
        for (name, was) in b
            .passes
            .iter()
            .filter(|(n, _)| !a.passes.iter().any(|(m, _)| m == n))
        {
            out.push_str(&format!(
                "{:<8}   {:<18} {:>12.2} {:>12} {:>8}\n",
                "", name, was, "—", "gone"
            ));
        }
    }
    for b in before.entries.iter().filter(|b| {
        !after
            .entries
            .iter()
            .any(|a| a.technique == b.technique && a.quality == b.quality)
    }) {
        out.push_str(&format!(
            "{:<8} {:<20} {:>12.2} {:>12} {:>8}\n",
            b.technique, b.quality, b.ratio, "—", "not run"
        ));
    }
    out
}
