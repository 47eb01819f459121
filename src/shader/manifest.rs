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
}

/// Parses a manifest: `name source [NAME=VALUE ...]` per line, `#` comments.
pub fn manifest(text: &str) -> Vec<ManifestEntry> {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .filter_map(|l| {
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
            })
        })
        .collect()
}
