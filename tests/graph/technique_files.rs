//! Adding a technique is one folder plus one table row: the Rust files that
//! name a technique's types are the ones the README's "Adding a technique"
//! lists, and the table file names each technique in its row alone.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Whether `text` holds `word` as a whole identifier.
fn names(text: &str, word: &str) -> bool {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        !before.is_some_and(is_ident) && !after.is_some_and(is_ident)
    })
}

/// The technique's type names: `Gtao`, `GtaoSettings`, `GtaoQuality`, `GtaoMode`.
fn type_names(technique: &str) -> Vec<String> {
    let mut upper = technique.to_owned();
    upper[..1].make_ascii_uppercase();
    ["", "Settings", "Quality", "Mode"]
        .iter()
        .map(|suffix| format!("{upper}{suffix}"))
        .collect()
}

/// The README's list, `xyz` replaced by `technique`: the paths between the
/// technique-files markers, a folder ending in `/`.
fn readme_list(technique: &str) -> BTreeSet<String> {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme
        .find("<!-- technique-files -->")
        .expect("README marks the list");
    let end = readme
        .find("<!-- /technique-files -->")
        .expect("README ends the list");
    readme[start..end]
        .lines()
        .filter_map(|l| l.strip_prefix("- `"))
        .map(|l| l.split('`').next().unwrap().replace("xyz", technique))
        .collect()
}

#[test]
fn adding_a_technique_touches_the_files_the_readme_lists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    files.retain(|f| !f.starts_with(root.join("src/shader/generated")));
    let texts: Vec<(String, String)> = files
        .iter()
        .map(|f| {
            let rel = f.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            (rel, std::fs::read_to_string(f).unwrap())
        })
        .collect();
    for technique in vkao::ao::Technique::ALL {
        let name = technique.name();
        let types = type_names(name);
        let own = format!("src/ao/{name}/");
        let mut touched: BTreeSet<String> = texts
            .iter()
            .filter(|(_, text)| types.iter().any(|t| names(text, t)))
            .map(|(rel, _)| {
                if rel.starts_with(&own) {
                    own.clone()
                } else {
                    rel.clone()
                }
            })
            .collect();
        let mut wanted = readme_list(name);
        // SSAO and HBAO share one conformance file.
        if name == "ssao" || name == "hbao" {
            let shared = "src/conformance/suite/ssao_hbao.rs".to_owned();
            wanted.remove(&format!("src/conformance/suite/{name}.rs"));
            wanted.insert(shared);
        }
        // A technique whose twin is a folder.
        if !root.join(format!("src/reference/{name}.rs")).exists() {
            let folder = format!("src/reference/{name}/");
            wanted.remove(&format!("src/reference/{name}.rs"));
            touched = touched
                .into_iter()
                .map(|t| {
                    if t.starts_with(&folder) {
                        folder.clone()
                    } else {
                        t
                    }
                })
                .collect();
            wanted.insert(folder);
        }
        assert_eq!(
            touched, wanted,
            "{name}: the files naming {types:?} are not the README's list"
        );
    }
}

#[test]
fn the_table_names_each_technique_in_its_row_alone() {
    let table =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/ao/technique.rs"))
            .unwrap();
    let start = table
        .find("\ntechnique_table! {")
        .expect("the table's invocation");
    let end = start + table[start..].find("\n}\n").expect("its end");
    // The `use super::{..};` that brings the types in, then the rows.
    let uses_end = table.find("};\n").expect("the use of the types") + 3;
    let outside = format!("{}{}", &table[uses_end..start], &table[end..]);
    for technique in vkao::ao::Technique::ALL {
        for t in type_names(technique.name()) {
            assert!(
                !names(&outside, &t),
                "src/ao/technique.rs names {t} outside its row of technique_table!"
            );
        }
    }
}
