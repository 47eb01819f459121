//! Embeds every module in spirv/ so the library needs no files at run time,
//! and generates each module's typed interface (`shader::interface`) from
//! its reflection, named from its GLSL source.
//!
//! The .spv files are stripped, so numbers (bindings, spec ids, offsets,
//! sizes) come from the SPIR-V and names from glsl/. Every number the
//! SPIR-V has must find its name, and the GLSL push block must agree with
//! the reflected one member by member, or the build fails: a generated
//! interface that silently disagreed with its shader would be worse than
//! the hand-typed one it replaces.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// The library's own reflection and manifest parser, so the generator reads
// the SPIR-V and modules.txt exactly as the run-time code does.
#[allow(dead_code)]
#[path = "src/shader/reflect/mod.rs"]
mod reflect;

#[allow(dead_code)]
#[path = "src/shader/manifest.rs"]
mod manifest;

use manifest::ManifestEntry;
use reflect::{DescriptorKind, Reflection, ScalarKind, SpecValue};

/// Defines that pick a module's output format; modules that differ only in
/// these form one family for `Module::with_output`.
const OUTPUT_DEFINES: [&str; 4] = ["OUT_R8", "OUT_R16F", "OUT_ALPHA", "OUT_PACKED"];

/// `OutputFormat` variants and the define that selects each.
const OUTPUT_FORMATS: [(&str, &str, &str); 3] = [
    ("R8", "OUT_R8", "single-channel UNORM8 (`r8`)"),
    ("R16f", "OUT_R16F", "single-channel half float (`r16f`)"),
    ("Alpha", "OUT_ALPHA", "RGBA8 with the AO in alpha"),
];

fn main() {
    println!("cargo:rerun-if-changed=spirv");
    println!("cargo:rerun-if-changed=glsl");
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let spirv_dir = root.join("spirv");
    let glsl_dir = root.join("glsl");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));

    let entries = manifest::manifest(
        &std::fs::read_to_string(glsl_dir.join("modules.txt")).expect("read glsl/modules.txt"),
    );
    let mut sources = BTreeMap::new();
    let modules: Vec<Described> = entries
        .iter()
        .map(|entry| {
            let glsl = sources
                .entry(entry.source.clone())
                .or_insert_with(|| parse_glsl(&glsl_dir, &entry.source));
            describe(entry, glsl, &spirv_dir)
        })
        .collect();

    write(
        &out_dir.join("spirv_modules.rs"),
        &embedded_modules(&modules, &spirv_dir),
    );
    write(&out_dir.join("shader_interface.rs"), &interface(&modules));
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

// ---------------------------------------------------------------------------
// GLSL: just enough of it to name what reflection found.

/// Declarations of one source with its includes, across every `#ifdef`
/// branch: which branch a module compiles is what its reflection says, so
/// the parser need not evaluate the preprocessor.
#[derive(Default)]
struct Glsl {
    /// (set, binding) → names declared with it, in source order, unique.
    bindings: BTreeMap<(u32, u32), Vec<Named>>,
    /// constant_id → (name, GLSL type).
    specs: BTreeMap<u32, Vec<(String, String)>>,
    /// Ids given to `local_size_*_id`: spec constants that size the
    /// workgroup and have no `constant_id` name of their own.
    local_size_ids: BTreeSet<u32>,
    /// Every `layout(push_constant)` block (one per `#ifdef` branch at most).
    push_blocks: Vec<Vec<Member>>,
}

#[derive(Clone, PartialEq)]
struct Named {
    name: String,
    comment: String,
}

#[derive(Clone)]
struct Member {
    ty: String,
    name: String,
    array: Option<u32>,
    comment: String,
}

/// `layout(...)` qualifiers: (key, value), value empty for a bare key.
type Layout = Vec<(String, String)>;

/// A `{ ... }` block whose closing `}` is still ahead, with its member
/// statements (text, trailing comment) so far. Only push-constant members
/// are parsed: other blocks need only a name, and their members (runtime
/// arrays, structs) are beyond what the generator reads.
struct OpenBlock {
    layout: Layout,
    name: String,
    members: Vec<(String, String)>,
}

/// One `;`-terminated statement, comments removed; `comment` is a `//`
/// comment that followed the `;` on the same line.
struct Statement {
    text: String,
    comment: String,
}

fn parse_glsl(glsl_dir: &Path, source: &str) -> Glsl {
    let mut text = String::new();
    let mut seen = BTreeSet::new();
    expand(glsl_dir, &glsl_dir.join(source), &mut seen, &mut text);
    let mut glsl = Glsl::default();
    let mut block: Option<OpenBlock> = None;
    for stmt in statements(&text) {
        if let Some(open) = &mut block {
            if let Some(instance) = stmt.text.strip_prefix('}') {
                let instance = instance.trim().to_owned();
                if let Some(OpenBlock {
                    layout,
                    name,
                    members,
                }) = block.take()
                {
                    if qualifier(&layout, "push_constant").is_some() {
                        let members = members
                            .iter()
                            .flat_map(|(text, comment)| members_of(source, text, comment))
                            .collect();
                        glsl.push_blocks.push(members);
                    } else {
                        let name = if instance.is_empty() { name } else { instance };
                        glsl.declare(source, &layout, &name, "");
                    }
                }
            } else {
                open.members.push((stmt.text, stmt.comment));
            }
            continue;
        }
        let Some((layout, rest)) = split_layout(&stmt.text) else {
            continue;
        };
        if let Some((head, first)) = rest.split_once('{') {
            block = Some(OpenBlock {
                name: last_identifier(head).unwrap_or_default(),
                members: vec![(first.to_owned(), stmt.comment)],
                layout,
            });
        } else if let Some(id) = qualifier(&layout, "constant_id") {
            let id = literal(source, "constant_id", id);
            let (decl, _) = rest.split_once('=').unwrap_or((rest, ""));
            let words: Vec<&str> = decl.split_whitespace().collect();
            let (Some(name), Some(ty)) = (words.last(), words.iter().rev().nth(1)) else {
                panic!("glsl/{source}: cannot read the constant_id {id} declaration `{rest}`");
            };
            let names = glsl.specs.entry(id).or_default();
            let named = (name.to_string(), ty.to_string());
            if !names.contains(&named) {
                names.push(named);
            }
        } else {
            for axis in ["local_size_x_id", "local_size_y_id", "local_size_z_id"] {
                if let Some(id) = qualifier(&layout, axis) {
                    glsl.local_size_ids.insert(literal(source, axis, id));
                }
            }
            let name = last_identifier(rest.split('[').next().unwrap_or(rest));
            if let Some(name) = name {
                glsl.declare(source, &layout, &name, &stmt.comment);
            }
        }
    }
    glsl
}

impl Glsl {
    /// Records `name` if `layout` gives it a binding.
    fn declare(&mut self, source: &str, layout: &[(String, String)], name: &str, comment: &str) {
        let Some(binding) = qualifier(layout, "binding") else {
            return;
        };
        let binding = literal(source, "binding", binding);
        let set = qualifier(layout, "set").map_or(0, |s| literal(source, "set", s));
        let names = self.bindings.entry((set, binding)).or_default();
        match names.iter_mut().find(|n| n.name == name) {
            // `#ifdef` branches repeat a declaration; keep whichever
            // comment one of them has.
            Some(named) if named.comment.is_empty() => named.comment = comment.to_owned(),
            Some(_) => {}
            None => names.push(Named {
                name: name.to_owned(),
                comment: comment.to_owned(),
            }),
        }
    }
}

/// Appends `path` with its `#include`s expanded (each file once, as the
/// include guards would) and the other directives dropped.
fn expand(glsl_dir: &Path, path: &Path, seen: &mut BTreeSet<PathBuf>, out: &mut String) {
    if !seen.insert(path.to_owned()) {
        return;
    }
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("shader interface: read {}: {e}", path.display()));
    let mut continued = false;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if continued || trimmed.starts_with('#') {
            continued = trimmed.ends_with('\\');
            if let Some(include) = trimmed.strip_prefix("#include") {
                let name = include
                    .trim()
                    .trim_matches(|c| c == '"' || c == '<' || c == '>');
                // glslang looks beside the including file first, then in
                // the include directory (glsl/).
                let beside = path.parent().unwrap_or(glsl_dir).join(name);
                let found = if beside.is_file() {
                    beside
                } else {
                    glsl_dir.join(name)
                };
                expand(glsl_dir, &found, seen, out);
            }
            // Keeps line structure so a trailing comment stays on its line.
            out.push('\n');
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
}

fn statements(text: &str) -> Vec<Statement> {
    let mut out: Vec<Statement> = Vec::new();
    let mut current = String::new();
    let mut just_ended = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if let Some(comment) = rest.strip_prefix("//") {
            let end = comment.find('\n').unwrap_or(comment.len());
            if just_ended && current.trim().is_empty() {
                if let Some(last) = out.last_mut() {
                    last.comment = comment[..end].trim().to_owned();
                }
            }
            rest = &comment[end..];
            continue;
        }
        if let Some(comment) = rest.strip_prefix("/*") {
            let end = comment.find("*/").map_or(comment.len(), |e| e + 2);
            current.push(' ');
            rest = &comment[end..];
            continue;
        }
        match c {
            ';' => {
                out.push(Statement {
                    text: current.trim().to_owned(),
                    comment: String::new(),
                });
                current.clear();
                just_ended = true;
            }
            '\n' => {
                just_ended = false;
                current.push(c);
            }
            _ => current.push(c),
        }
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// Splits `... layout(a = 1, b) rest` into the qualifiers and `rest`.
fn split_layout(text: &str) -> Option<(Layout, &str)> {
    let mut from = 0;
    let open = loop {
        let at = from + text[from..].find("layout")?;
        let before = text[..at].chars().next_back();
        let after = text[at + 6..].trim_start();
        if !before.is_some_and(is_ident_char) && after.starts_with('(') {
            break at + 6 + (text[at + 6..].len() - after.len());
        }
        from = at + 6;
    };
    let close = open + text[open..].find(')')?;
    let qualifiers = text[open + 1..close]
        .split(',')
        .map(|q| match q.split_once('=') {
            Some((k, v)) => (k.trim().to_owned(), v.trim().to_owned()),
            None => (q.trim().to_owned(), String::new()),
        })
        .collect();
    Some((qualifiers, &text[close + 1..]))
}

fn qualifier<'a>(layout: &'a [(String, String)], key: &str) -> Option<&'a str> {
    layout
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn literal(source: &str, key: &str, value: &str) -> u32 {
    value.parse().unwrap_or_else(|_| {
        panic!("glsl/{source}: `{key} = {value}` is not an integer literal; the interface generator reads numbers only")
    })
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn last_identifier(text: &str) -> Option<String> {
    let trimmed = text.trim_end();
    let start = trimmed
        .rfind(|c: char| !is_ident_char(c))
        .map_or(0, |i| i + 1);
    let ident = &trimmed[start..];
    (!ident.is_empty() && !ident.starts_with(|c: char| c.is_ascii_digit()))
        .then(|| ident.to_owned())
}

/// Members declared by one statement inside a block: `type a, b[2]`.
fn members_of(source: &str, text: &str, comment: &str) -> Vec<Member> {
    let text = match split_layout(text) {
        Some((_, rest)) => rest,
        None => text,
    };
    const QUALIFIERS: [&str; 10] = [
        "highp",
        "mediump",
        "lowp",
        "precise",
        "readonly",
        "writeonly",
        "coherent",
        "volatile",
        "restrict",
        "flat",
    ];
    let text = text.trim();
    if text.is_empty() {
        return Vec::new();
    }
    let mut words = text
        .split_whitespace()
        .skip_while(|w| QUALIFIERS.contains(w));
    let ty = words.next().unwrap_or_default().to_owned();
    let declarators = words.collect::<Vec<_>>().join(" ");
    if ty.contains('[') || declarators.is_empty() {
        panic!("glsl/{source}: cannot read the block member `{text}`; write it as `type name;` or `type name[N];`");
    }
    declarators
        .split(',')
        .map(|d| {
            let d = d.replace(' ', "");
            let (name, array) = match d.split_once('[') {
                None => (d.clone(), None),
                Some((name, dims)) => {
                    let len = dims.strip_suffix(']').unwrap_or(dims);
                    let len = len.parse().unwrap_or_else(|_| {
                        panic!("glsl/{source}: member `{d}`: only one literal array length is supported")
                    });
                    (name.to_owned(), Some(len))
                }
            };
            Member {
                ty: ty.clone(),
                name,
                array,
                comment: comment.to_owned(),
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Modules: reflection joined with the names.

struct Described {
    entry: ManifestEntry,
    /// CamelCase variant of `Module`.
    variant: String,
    bytes_path: PathBuf,
    bindings: Vec<BindingName>,
    specs: Vec<SpecName>,
    push: Option<Push>,
}

struct BindingName {
    /// GLSL name; several joined by `_or_` (see `joined`).
    glsl: String,
    constant: String,
    set: u32,
    binding: u32,
    kind: DescriptorKind,
    comment: String,
}

struct SpecName {
    glsl: String,
    ty: String,
    id: u32,
    default: SpecValue,
}

struct Push {
    size: u32,
    fields: Vec<Field>,
}

#[derive(Clone)]
struct Field {
    /// Rust field name; `_padN` for the gaps std430 leaves.
    name: String,
    rust_ty: String,
    offset: u32,
    size: u32,
    /// The GLSL declaration, `None` for padding.
    glsl: Option<Member>,
}

fn describe(entry: &ManifestEntry, glsl: &Glsl, spirv_dir: &Path) -> Described {
    let stem = &entry.name;
    let context = format!("shader interface of `{stem}` (glsl/{})", entry.source);
    check_stem(stem);
    let bytes_path = spirv_dir.join(format!("{stem}.spv"));
    let bytes = std::fs::read(&bytes_path).unwrap_or_else(|e| {
        panic!(
            "{context}: cannot read {}: {e}; run `cargo run --features shaderc --bin vkao-shaders`",
            bytes_path.display()
        )
    });
    let reflection = reflect::reflect_any_stage(&bytes)
        .unwrap_or_else(|e| panic!("{context}: spirv/{stem}.spv does not reflect: {e}"));

    let mut bindings: Vec<BindingName> = reflection
        .bindings
        .iter()
        .map(|b| {
            let names = glsl.bindings.get(&(b.set, b.binding)).unwrap_or_else(|| {
                panic!("{context}: the SPIR-V has set {} binding {}, but no `layout(... binding = {} ...)` in the source names it", b.set, b.binding, b.binding)
            });
            let glsl_name = joined(names.iter().map(|n| n.name.as_str()));
            let comment = names
                .iter()
                .map(|n| n.comment.as_str())
                .find(|c| !c.is_empty())
                .unwrap_or_default()
                .to_owned();
            BindingName {
                constant: screaming(&glsl_name),
                glsl: glsl_name,
                set: b.set,
                binding: b.binding,
                kind: b.kind,
                comment,
            }
        })
        .collect();
    bindings.sort_by_key(|b| (b.set, b.binding));
    unique(
        &context,
        "binding",
        bindings.iter().map(|b| b.constant.as_str()),
    );

    let specs: Vec<SpecName> = reflection
        .spec_constants
        .iter()
        .filter_map(|s| {
            let Some(names) = glsl.specs.get(&s.id) else {
                if glsl.local_size_ids.contains(&s.id) {
                    return None;
                }
                panic!("{context}: the SPIR-V has specialization constant {}, but no `layout(constant_id = {}) const ...` in the source names it", s.id, s.id);
            };
            for (name, ty) in names {
                let matches = matches!(
                    (ty.as_str(), s.default),
                    ("bool", SpecValue::Bool(_))
                        | ("int", SpecValue::I32(_))
                        | ("uint", SpecValue::U32(_))
                        | ("float", SpecValue::F32(_))
                );
                if !matches {
                    panic!("{context}: constant_id {} `{name}` is `{ty}` in GLSL but {:?} in the SPIR-V", s.id, s.default);
                }
            }
            // Same rule as for bindings (see `joined`).
            let glsl_name = joined(names.iter().map(|(n, _)| n.as_str()));
            let ty = names.first().map(|(_, t)| t.clone()).unwrap_or_default();
            Some(SpecName {
                glsl: glsl_name,
                ty,
                id: s.id,
                default: s.default,
            })
        })
        .collect();
    let spec_constants: Vec<String> = specs.iter().map(|s| screaming(&s.glsl)).collect();
    unique(&context, "spec", spec_constants.iter().map(String::as_str));

    let push = push_layout(&context, &reflection, glsl);
    Described {
        entry: entry.clone(),
        variant: camel(stem),
        bytes_path,
        bindings,
        specs,
        push,
    }
}

/// The name of a binding or spec id that one source declares under several
/// names (in different `#ifdef` branches): all of them joined by `_or_` in
/// source order. Which branch a module compiled is not known without a
/// preprocessor, and picking one name would be silently wrong for the
/// other modules of that source.
fn joined<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join("_or_")
}

fn check_stem(stem: &str) {
    let valid = stem.starts_with(|c: char| c.is_ascii_lowercase())
        && stem
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !stem.contains("__")
        && !stem.ends_with('_');
    if !valid || RUST_KEYWORDS.contains(&stem) {
        panic!("shader interface: module name `{stem}` in glsl/modules.txt must be lower_snake_case and not a Rust keyword: it names a Rust module and a `Module` variant");
    }
}

fn unique<'a>(context: &str, what: &str, names: impl Iterator<Item = &'a str>) {
    let mut seen = BTreeSet::new();
    for name in names {
        if !seen.insert(name) {
            panic!("{context}: two {what} names become `{name}` in Rust; rename one in the GLSL");
        }
    }
}

/// GLSL type → (scalar kind, scalars, Rust type, bytes in std430).
/// `bool` is 32 bits in a block (SPIR-V has no sized bool), hence `u32`.
fn rust_type(ty: &str) -> Option<(ScalarKind, u32, String, u32)> {
    let (kind, scalar) = match ty.chars().next()? {
        'i' => (ScalarKind::I32, "i32"),
        'u' | 'b' => (ScalarKind::U32, "u32"),
        _ => (ScalarKind::F32, "f32"),
    };
    let vector = |n: u32| (kind, n, format!("[{scalar}; {n}]"), 4 * n);
    Some(match ty {
        "float" | "int" | "uint" | "bool" => (kind, 1, scalar.to_owned(), 4),
        "vec2" | "ivec2" | "uvec2" | "bvec2" => vector(2),
        "vec3" | "ivec3" | "uvec3" | "bvec3" => vector(3),
        "vec4" | "ivec4" | "uvec4" | "bvec4" => vector(4),
        // std430 pads matrix columns to vec4 only for 3-row matrices,
        // which have no padding-free Rust type and are left out.
        "mat2" | "mat2x2" => (kind, 4, "[[f32; 2]; 2]".to_owned(), 16),
        "mat4" | "mat4x4" => (kind, 16, "[[f32; 4]; 4]".to_owned(), 64),
        _ => return None,
    })
}

fn push_layout(context: &str, reflection: &Reflection, glsl: &Glsl) -> Option<Push> {
    if reflection.push_constants.is_empty() && reflection.push_constant_size == 0 {
        return None;
    }
    if glsl.push_blocks.is_empty() {
        panic!("{context}: the SPIR-V has a push-constant block, but the source declares no `layout(push_constant) uniform ... {{ ... }}`");
    }
    // With several blocks (different `#ifdef` branches) the one whose layout
    // matches is the one compiled; report against the first otherwise.
    let attempts: Vec<Result<Vec<Field>, String>> = glsl
        .push_blocks
        .iter()
        .map(|block| push_fields(block, reflection))
        .collect();
    let fields = match attempts.iter().find_map(|a| a.as_ref().ok()) {
        Some(fields) => fields.clone(),
        None => {
            let why = attempts
                .into_iter()
                .find_map(Result::err)
                .unwrap_or_default();
            panic!("{context}: the GLSL push-constant block does not match the SPIR-V: {why}");
        }
    };
    unique(
        context,
        "push member",
        fields.iter().map(|f| f.name.as_str()),
    );
    Some(Push {
        size: reflection.push_constant_size,
        fields,
    })
}

fn push_fields(block: &[Member], reflection: &Reflection) -> Result<Vec<Field>, String> {
    let reflected = &reflection.push_constants;
    if block.len() != reflected.len() {
        return Err(format!(
            "{} member(s) in GLSL ({}), {} in the SPIR-V",
            block.len(),
            block
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            reflected.len()
        ));
    }
    let mut fields: Vec<Field> = Vec::new();
    let mut end = 0;
    for (index, (member, r)) in block.iter().zip(reflected).enumerate() {
        let what = format!("member {index} `{} {}`", member.ty, member.name);
        let (kind, components, element, element_size) = rust_type(&member.ty).ok_or_else(|| {
            format!(
                "{what}: the generator has no Rust type for `{}` (scalars, vectors, mat2 and mat4 only)",
                member.ty
            )
        })?;
        if (kind, components) != (r.kind, r.components) {
            return Err(format!(
                "{what} is {kind:?}×{components} in GLSL but {:?}×{} in the SPIR-V",
                r.kind, r.components
            ));
        }
        let (rust_ty, size) = match (member.array, r.array) {
            (None, None) => (element, element_size),
            (Some(len), Some(a)) if a.len == len && a.stride == element_size => {
                if len > 32 {
                    return Err(format!(
                        "{what}: arrays longer than 32 have no `Default`; split the member"
                    ));
                }
                (format!("[{element}; {len}]"), element_size * len)
            }
            (Some(_), Some(a)) => {
                return Err(format!(
                "{what}: the SPIR-V has {} element(s) {} bytes apart; a Rust array of `{element}` would put them {element_size} apart",
                a.len, a.stride
            ))
            }
            (Some(len), None) => {
                return Err(format!(
                    "{what} is an array of {len} in GLSL but not in the SPIR-V"
                ))
            }
            (None, Some(a)) => {
                return Err(format!(
                    "{what} is not an array in GLSL but one of {} in the SPIR-V",
                    a.len
                ))
            }
        };
        if size != r.size {
            return Err(format!(
                "{what} is {size} bytes in GLSL but {} in the SPIR-V",
                r.size
            ));
        }
        if r.offset < end || (r.offset - end) % 4 != 0 {
            return Err(format!(
                "{what} at byte {} overlaps or misaligns the member before (ending at {end})",
                r.offset
            ));
        }
        if r.offset > end {
            fields.push(Field {
                name: format!("_pad{}", fields.iter().filter(|f| f.glsl.is_none()).count()),
                rust_ty: format!("[u32; {}]", (r.offset - end) / 4),
                offset: end,
                size: r.offset - end,
                glsl: None,
            });
        }
        fields.push(Field {
            name: rust_field(&member.name),
            rust_ty,
            offset: r.offset,
            size,
            glsl: Some(member.clone()),
        });
        end = r.offset + size;
    }
    if end != reflection.push_constant_size {
        return Err(format!(
            "members end at byte {end}, the push range is {} bytes",
            reflection.push_constant_size
        ));
    }
    Ok(fields)
}

// ---------------------------------------------------------------------------
// Names.

const RUST_KEYWORDS: [&str; 51] = [
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// Words of an identifier: `_` separates, and so does a lower-to-upper or
/// digit-to-upper step (`depthTex`, `LoadCounter`).
fn words(name: &str) -> Vec<String> {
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

fn screaming(name: &str) -> String {
    words(name).join("_").to_ascii_uppercase()
}

/// snake_case, with a `_` appended to Rust keywords (`type` → `type_`):
/// raw identifiers cannot spell `self` or `crate`.
fn rust_field(name: &str) -> String {
    let snake = words(name).join("_").to_ascii_lowercase();
    if RUST_KEYWORDS.contains(&snake.as_str()) {
        format!("{snake}_")
    } else {
        snake
    }
}

fn camel(stem: &str) -> String {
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
fn doc_text(text: &str) -> String {
    text.chars()
        .flat_map(|c| match c {
            '[' | ']' | '<' | '>' | '`' | '*' | '\\' => vec!['\\', c],
            c => vec![c],
        })
        .collect()
}

fn kind_doc(kind: DescriptorKind) -> &'static str {
    match kind {
        DescriptorKind::CombinedImageSampler => "combined image sampler",
        DescriptorKind::SampledImage => "sampled image",
        DescriptorKind::Sampler => "sampler",
        DescriptorKind::StorageImage => "storage image",
        DescriptorKind::UniformBuffer => "uniform buffer",
        DescriptorKind::StorageBuffer => "storage buffer",
    }
}

fn spec_default(value: SpecValue) -> String {
    match value {
        SpecValue::Bool(b) => b.to_string(),
        SpecValue::U32(v) => v.to_string(),
        SpecValue::I32(v) => v.to_string(),
        SpecValue::F32(v) => format!("{v:?}"),
    }
}

fn defines_doc(entry: &ManifestEntry) -> String {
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
fn cfg(harness: bool) -> &'static str {
    if harness {
        "#[cfg(feature = \"harness\")] "
    } else {
        ""
    }
}

/// [`cfg`] on a line of its own, for items.
fn cfg_line(harness: bool, indent: &str) -> String {
    match cfg(harness) {
        "" => String::new(),
        c => format!("{indent}{}\n", c.trim_end()),
    }
}

// ---------------------------------------------------------------------------
// Generated code. Writing to a String cannot fail, hence the `let _ =`.

/// `MODULES` for src/shader/mod.rs: the manifest's modules (harness ones
/// behind the feature) and, with a warning, any .spv the manifest does not
/// list, so the test that compares spirv/ with the manifest still sees it.
fn embedded_modules(modules: &[Described], spirv_dir: &Path) -> String {
    let mut rows: BTreeMap<String, String> = modules
        .iter()
        .map(|m| {
            let row = format!(
                "    {}({:?}, interface::Module::{}.spirv()),\n",
                cfg(m.entry.harness),
                m.entry.name,
                m.variant
            );
            (m.entry.name.clone(), row)
        })
        .collect();
    let on_disk = std::fs::read_dir(spirv_dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".spv"))
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    for file in on_disk {
        let stem = file.trim_end_matches(".spv");
        let path = spirv_dir.join(&file);
        println!("cargo:rerun-if-changed={}", path.display());
        if !rows.contains_key(stem) {
            println!("cargo:warning=spirv/{file} is not listed in glsl/modules.txt; it is embedded without an interface");
            let row = format!(
                "    ({stem:?}, include_bytes!({:?})),\n",
                path.display().to_string()
            );
            rows.insert(stem.to_owned(), row);
        }
    }
    let mut out = String::from(
        "/// Every module in spirv/, by file stem (test and benchmark shaders only
/// with feature `harness`).
pub static MODULES: &[(&str, &[u8])] = &[
",
    );
    out.extend(rows.into_values());
    out.push_str("];\n");
    out
}

fn interface(modules: &[Described]) -> String {
    let mut w =
        String::from("// Generated by build.rs from spirv/ (reflection) and glsl/ (names).\n\n");
    module_enum(&mut w, modules);
    module_impl(&mut w, modules);
    for m in modules {
        module_interface(&mut w, m);
    }
    w
}

fn module_enum(w: &mut String, modules: &[Described]) {
    w.push_str(
        "/// A SPIR-V module of glsl/modules.txt; test and benchmark shaders only
/// with feature `harness`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Module {
",
    );
    for m in modules {
        let _ = write!(
            w,
            "    /// `{}`: glsl/{}, {}.\n{}    {},\n",
            m.entry.name,
            m.entry.source,
            defines_doc(&m.entry),
            cfg_line(m.entry.harness, "    "),
            m.variant
        );
    }
    w.push_str(
        "}

/// The output formats a family of modules offers as variants (the
/// `OUT_*` defines of glsl/modules.txt).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutputFormat {
",
    );
    for (variant, define, doc) in OUTPUT_FORMATS {
        let _ = write!(w, "    /// {doc}: `{define}=1`.\n    {variant},\n");
    }
    w.push_str("}\n\n");
}

/// Writes a method of `Module` that is one `match self` over all modules.
fn per_module(
    w: &mut String,
    modules: &[Described],
    doc: &str,
    signature: &str,
    value: impl Fn(&Described) -> String,
) {
    w.push('\n');
    for line in doc.lines() {
        let _ = writeln!(w, "    /// {line}");
    }
    let _ = writeln!(w, "    pub const fn {signature} {{\n        match self {{");
    for m in modules {
        let _ = writeln!(
            w,
            "            {}Module::{} => {},",
            cfg(m.entry.harness),
            m.variant,
            value(m)
        );
    }
    w.push_str("        }\n    }\n");
}

/// `&[(a, b), ...]` from pairs already formatted as Rust expressions.
fn slice(items: impl Iterator<Item = String>) -> String {
    format!("&[{}]", items.collect::<Vec<_>>().join(", "))
}

fn module_impl(w: &mut String, modules: &[Described]) {
    w.push_str("impl Module {\n    /// Every module, in manifest order.\n    pub const ALL: &[Module] = &[\n");
    for m in modules {
        let _ = writeln!(w, "        {}Module::{},", cfg(m.entry.harness), m.variant);
    }
    w.push_str(
        "    ];

    /// The module named `name` (a file stem in spirv/).
    pub fn from_name(name: &str) -> Option<Module> {
        Self::ALL.iter().copied().find(|m| m.name() == name)
    }
",
    );
    per_module(
        w,
        modules,
        "File stem in spirv/ (the name `shader::module` takes).",
        "name(self) -> &'static str",
        |m| format!("{:?}", m.entry.name),
    );
    per_module(
        w,
        modules,
        "The embedded SPIR-V.",
        "spirv(self) -> &'static [u8]",
        |m| format!("include_bytes!({:?})", m.bytes_path.display().to_string()),
    );
    per_module(
        w,
        modules,
        "GLSL source, relative to glsl/.",
        "source(self) -> &'static str",
        |m| format!("{:?}", m.entry.source),
    );
    per_module(
        w,
        modules,
        "Preprocessor definitions it is compiled with (name, value).",
        "defines(self) -> &'static [(&'static str, &'static str)]",
        |m| {
            slice(
                m.entry
                    .defines
                    .iter()
                    .map(|(k, v)| format!("({k:?}, {v:?})")),
            )
        },
    );
    with_output(w, modules);
    per_module(
        w,
        modules,
        "Descriptor bindings the SPIR-V declares: (GLSL name, binding), by
binding. A binding one source declares under several names (in
different `#ifdef` branches) has them joined by `_or_`.",
        "bindings(self) -> &'static [(&'static str, u32)]",
        |m| {
            slice(
                m.bindings
                    .iter()
                    .map(|b| format!("({:?}, {})", b.glsl, b.binding)),
            )
        },
    );
    per_module(
        w,
        modules,
        "Specialization constants the SPIR-V declares: (GLSL name,
`constant_id`), by id, names joined like those of `bindings`;
workgroup-size (`local_size_*_id`) ids are left out.",
        "spec_ids(self) -> &'static [(&'static str, u32)]",
        |m| slice(m.specs.iter().map(|s| format!("({:?}, {})", s.glsl, s.id))),
    );
    per_module(
        w,
        modules,
        "Bytes of push constants the SPIR-V reads (0 if none).",
        "push_size(self) -> usize",
        |m| m.push.as_ref().map_or(0, |p| p.size).to_string(),
    );
    per_module(
        w,
        modules,
        "Fields of the module's `Push` as Rust lays them out: (name, offset,
size), padding included; empty without push constants.",
        "push_fields(self) -> &'static [(&'static str, usize, usize)]",
        |m| match m.push {
            Some(_) => format!("{}::PUSH_FIELDS", m.entry.name),
            None => "&[]".to_owned(),
        },
    );
    w.push_str("}\n\n");
}

fn family_key(entry: &ManifestEntry) -> (String, Vec<(String, String)>) {
    let mut defines: Vec<_> = entry
        .defines
        .iter()
        .filter(|(k, _)| !OUTPUT_DEFINES.contains(&k.as_str()))
        .cloned()
        .collect();
    defines.sort();
    (entry.source.clone(), defines)
}

fn output_of(entry: &ManifestEntry) -> Option<&'static str> {
    OUTPUT_FORMATS
        .iter()
        .find(|(_, define, _)| entry.defines.iter().any(|(k, v)| k == define && v != "0"))
        .map(|(variant, _, _)| *variant)
}

fn with_output(w: &mut String, modules: &[Described]) {
    w.push_str(
        "
    /// The module of the same family (same source and defines, the output
    /// defines `OUT_R8`, `OUT_R16F`, `OUT_ALPHA` and `OUT_PACKED` aside)
    /// that writes `out`; `None` if the family has no such variant.
    pub const fn with_output(self, out: OutputFormat) -> Option<Module> {
        match (self, out) {
",
    );
    for m in modules {
        let key = family_key(&m.entry);
        for (format, _, _) in OUTPUT_FORMATS {
            let targets: Vec<&Described> = modules
                .iter()
                .filter(|t| family_key(&t.entry) == key && output_of(&t.entry) == Some(format))
                .collect();
            let target = match targets.as_slice() {
                [] => continue,
                [t] => t,
                several => panic!(
                    "shader interface: modules {} share source and defines and all write {format}; `with_output` cannot choose",
                    several.iter().map(|t| t.entry.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            };
            let _ = writeln!(
                w,
                "            {}(Module::{}, OutputFormat::{format}) => Some(Module::{}),",
                cfg(m.entry.harness || target.entry.harness),
                m.variant,
                target.variant
            );
        }
    }
    w.push_str("            _ => None,\n        }\n    }\n");
}

fn module_interface(w: &mut String, m: &Described) {
    let _ = write!(
        w,
        "/// Interface of `{stem}`: glsl/{source}, {defines}.
{cfg}pub mod {stem} {{
    /// The module this interface describes.
    pub const MODULE: super::Module = super::Module::{variant};

    /// Descriptor bindings the SPIR-V declares, named from the GLSL.
    pub mod binding {{
",
        stem = m.entry.name,
        source = m.entry.source,
        defines = defines_doc(&m.entry),
        cfg = cfg_line(m.entry.harness, ""),
        variant = m.variant,
    );
    for b in &m.bindings {
        let comment = match b.comment.as_str() {
            "" => String::new(),
            c => format!(": {}", doc_text(c)),
        };
        let _ = write!(
            w,
            "        /// Binding of `{}` ({}){comment}.\n        pub const {}: u32 = {};\n",
            b.glsl,
            kind_doc(b.kind),
            b.constant,
            b.binding
        );
        if b.set != 0 {
            let _ = write!(
                w,
                "        /// Descriptor set of `{}`.\n        pub const {}_SET: u32 = {};\n",
                b.glsl, b.constant, b.set
            );
        }
    }
    w.push_str(
        "    }

    /// Specialization constant ids the SPIR-V declares, named from the GLSL.
    pub mod spec {
",
    );
    for s in &m.specs {
        let _ = write!(
            w,
            "        /// `constant_id` of `{} {}` (default {}).\n        pub const {}: u32 = {};\n",
            s.ty,
            s.glsl,
            spec_default(s.default),
            screaming(&s.glsl),
            s.id
        );
    }
    w.push_str("    }\n");
    if let Some(push) = &m.push {
        push_struct(w, &m.entry.source, push);
    }
    w.push_str("}\n\n");
}

fn push_struct(w: &mut String, source: &str, push: &Push) {
    let _ = write!(
        w,
        "
    /// Push constants of {source} as std430 lays them out.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, PartialEq)]
    pub struct Push {{
"
    );
    for f in &push.fields {
        match &f.glsl {
            Some(g) => {
                let array = g.array.map(|n| format!("[{n}]")).unwrap_or_default();
                let comment = match g.comment.as_str() {
                    "" => String::new(),
                    c => format!(": {}", doc_text(c)),
                };
                let _ = writeln!(
                    w,
                    "        /// `{} {}{array}` at byte {}{comment}.",
                    g.ty, g.name, f.offset
                );
            }
            None => {
                let _ = writeln!(
                    w,
                    "        /// The {} bytes std430 leaves before the next member; keep them zero.",
                    f.size
                );
            }
        }
        let _ = writeln!(w, "        pub {}: {},", f.name, f.rust_ty);
    }
    let _ = write!(
        w,
        "    }}

    impl Push {{
        /// Bytes of the push-constant range, as reflected.
        pub const SIZE: usize = {size};

        /// The bytes to hand `vkCmdPushConstants`.
        pub fn as_bytes(&self) -> &[u8] {{
            // SAFETY: `Push` is `repr(C)` and holds only f32, i32 and u32
            // (alone or in arrays), all 4-byte aligned; the gaps std430
            // leaves are explicit `_pad` fields, so no byte of its SIZE
            // (checked below) is padding and all are initialised.
            unsafe {{
                core::slice::from_raw_parts(core::ptr::from_ref(self).cast::<u8>(), Self::SIZE)
            }}
        }}
    }}

    /// `Push`'s fields: (name, offset, size), padding included.
    pub const PUSH_FIELDS: &[(&str, usize, usize)] = &[
",
        size = push.size
    );
    for f in &push.fields {
        let _ = writeln!(
            w,
            "        ({:?}, core::mem::offset_of!(Push, {}), core::mem::size_of::<{}>()),",
            f.name, f.name, f.rust_ty
        );
    }
    w.push_str(
        "    ];

    // The reflected offsets and size, as literals: a Rust layout that
    // drifts from the SPIR-V's fails to compile here.
    const _: () = {
",
    );
    for f in &push.fields {
        let _ = writeln!(
            w,
            "        assert!(core::mem::offset_of!(Push, {}) == {});",
            f.name, f.offset
        );
    }
    let _ = writeln!(
        w,
        "        assert!(core::mem::size_of::<Push>() == {});\n    }};",
        push.size
    );
}
