//! glsl/modules.txt: which SPIR-V module is built from which source with
//! which defines. One list drives the generator, the staleness test and the
//! conformance runs, so a variant cannot be forgotten in one of them.

/// The manifest text, embedded so tests see the list without reading files.
pub const MANIFEST: &str = include_str!("../../glsl/modules.txt");

/// One line of the manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ManifestEntry {
    /// Output file stem in spirv/.
    pub name: String,
    /// Source path relative to glsl/.
    pub source: String,
    /// Preprocessor definitions (name, value).
    pub defines: Vec<(String, String)>,
    /// Listed after the `[harness]` marker: a test or benchmark shader, which
    /// the library embeds only with feature `harness`.
    pub harness: bool,
}

/// Parses a manifest: `name source [NAME=VALUE ...]` per line, `#` comments.
/// A line `[harness]` marks every later entry as [`ManifestEntry::harness`];
/// any other `[section]` line marks the entries after it as the library's
/// again, so a new section cannot hide modules from the library by accident.
pub fn manifest(text: &str) -> Vec<ManifestEntry> {
    let mut harness = false;
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .filter_map(|l| {
            if let Some(section) = l.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                harness = section.trim() == "harness";
                return None;
            }
            let mut parts = l.split_whitespace();
            let name = parts.next()?.to_owned();
            let source = parts.next()?.to_owned();
            let defines = parts
                .map(|d| match d.split_once('=') {
                    Some((k, v)) => (k.to_owned(), v.to_owned()),
                    None => (d.to_owned(), "1".to_owned()),
                })
                .collect();
            Some(ManifestEntry {
                name,
                source,
                defines,
                harness,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harness_marker_flags_the_entries_after_it() {
        let entries =
            manifest("a a.comp X=2 Y # comment\n\n[harness]\nb test/b.comp\n[ other ]\nc c.comp\n");
        let flags: Vec<_> = entries
            .iter()
            .map(|e| (e.name.as_str(), e.source.as_str(), e.harness))
            .collect();
        assert_eq!(
            flags,
            [
                ("a", "a.comp", false),
                ("b", "test/b.comp", true),
                ("c", "c.comp", false)
            ]
        );
        let defines = [("X".into(), "2".into()), ("Y".into(), "1".into())];
        assert_eq!(entries[0].defines, defines);
    }

    #[test]
    fn the_crate_manifest_lists_harness_modules_last() {
        let entries = manifest(MANIFEST);
        let first_harness = entries.iter().position(|e| e.harness).unwrap();
        assert!(entries[first_harness..].iter().all(|e| e.harness));
        let harness: Vec<_> = entries[first_harness..]
            .iter()
            .map(|e| e.name.as_str())
            .collect();
        assert_eq!(
            harness,
            [
                "gbuffer_vert",
                "gbuffer_frag",
                "test_affine",
                "test_combine",
                "floor",
                "engine_lighting"
            ]
        );
    }
}
