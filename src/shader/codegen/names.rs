//! Rust names and doc text for what the generator emits.

use super::*;

// Names.

pub(crate) const RUST_KEYWORDS: [&str; 51] = [
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// Words of an identifier: `_` separates, and so does a lower-to-upper or
/// digit-to-upper step (`depthTex`, `LoadCounter`).
pub(crate) fn words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut prev: Option<char> = None;
    for c in name.chars() {
        let step = c.is_ascii_uppercase()
            && prev.is_some_and(|p| p.is_ascii_lowercase() || p.is_ascii_digit());
        if (c == '_' || step) && !word.is_empty() {
            words.push(std::mem::take(&mut word));
        }
        if c != '_' {
            word.push(c);
        }
        prev = Some(c);
    }
    if !word.is_empty() {
        words.push(word);
    }
    words
}

pub(crate) fn screaming(name: &str) -> String {
    words(name).join("_").to_ascii_uppercase()
}

/// snake_case, with a `_` appended to Rust keywords (`type` → `type_`):
/// raw identifiers cannot spell `self` or `crate`.
pub(crate) fn rust_field(name: &str) -> String {
    let snake = words(name).join("_").to_ascii_lowercase();
    if RUST_KEYWORDS.contains(&snake.as_str()) {
        format!("{snake}_")
    } else {
        snake
    }
}

pub(crate) fn camel(stem: &str) -> String {
    stem.split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// Makes GLSL comment text safe as Markdown in a doc comment: brackets
/// would be taken for links, `<` for HTML, backticks and `*` for code and
/// emphasis.
pub(crate) fn doc_text(text: &str) -> String {
    text.chars()
        .flat_map(|c| match c {
            '[' | ']' | '<' | '>' | '`' | '*' | '\\' => vec!['\\', c],
            c => vec![c],
        })
        .collect()
}

pub(crate) fn kind_doc(kind: DescriptorKind) -> &'static str {
    match kind {
        DescriptorKind::CombinedImageSampler => "combined image sampler",
        DescriptorKind::SampledImage => "sampled image",
        DescriptorKind::Sampler => "sampler",
        DescriptorKind::StorageImage => "storage image",
        DescriptorKind::UniformBuffer => "uniform buffer",
        DescriptorKind::StorageBuffer => "storage buffer",
    }
}

pub(crate) fn spec_default(value: SpecValue) -> String {
    match value {
        SpecValue::Bool(b) => b.to_string(),
        SpecValue::U32(v) => v.to_string(),
        SpecValue::I32(v) => v.to_string(),
        SpecValue::F32(v) => format!("{v:?}"),
    }
}

pub(crate) fn defines_doc(entry: &ManifestEntry) -> String {
    if entry.defines.is_empty() {
        "no defines".to_owned()
    } else {
        entry
            .defines
            .iter()
            .map(|(k, v)| format!("`{k}={v}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// `#[cfg(feature = "harness")] ` before an item or arm that names a
/// harness module, so a build without the feature never mentions it.
pub(crate) fn cfg(harness: bool) -> &'static str {
    if harness {
        "#[cfg(feature = \"harness\")] "
    } else {
        ""
    }
}

/// [`cfg`] on a line of its own, for items.
pub(crate) fn cfg_line(harness: bool, indent: &str) -> String {
    match cfg(harness) {
        "" => String::new(),
        c => format!("{indent}{}\n", c.trim_end()),
    }
}
