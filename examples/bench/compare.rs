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
    let text = std::fs::read_to_string(path).map_err(|source| vkao::Error::Io {
        what: "reading the report to compare against",
        path: path.to_path_buf(),
        source,
    })?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(path, format!("not JSON ({e})")))?;
    let floor = json["floor_ms"]
        .as_f64()
        .filter(|f| *f > 0.0)
        .ok_or_else(|| bad(path, "no positive floor_ms"))?;
    let size = (
        json["size"][0].as_u64().unwrap_or(0),
        json["size"][1].as_u64().unwrap_or(0),
    );
    let results = json["results"]
        .as_array()
        .ok_or_else(|| bad(path, "no results array"))?;
    let mut entries = Vec::new();
    for r in results {
        let text = |key: &str| {
            r[key]
                .as_str()
                .map(str::to_owned)
                .ok_or_else(|| bad(path, format!("a result without {key}")))
        };
        let ms = r["median_ms"]
            .as_f64()
            .ok_or_else(|| bad(path, "a result without median_ms"))?;
        // Reports since the floor was paired with each frame carry their own
        // ratio and floor; older ones divide by the run's floor_ms.
        let own_floor = r["floor_ms"].as_f64().filter(|f| *f > 0.0).unwrap_or(floor);
        let ratio = r["ratio_to_floor"].as_f64().unwrap_or(ms / own_floor);
        let passes = r["passes"]
            .as_array()
            .map(|ps| {
                ps.iter()
                    .filter_map(|p| {
                        Some((
                            p["name"].as_str()?.to_owned(),
                            p["median_ms"].as_f64()? / own_floor,
                        ))
                    })
                    .collect()
            })
            .unwrap_or_default();
        entries.push(Entry {
            technique: text("technique")?,
            quality: text("quality")?,
            ratio,
            passes,
        });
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
