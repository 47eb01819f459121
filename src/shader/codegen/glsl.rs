//! Reading the names of bindings, specialization constants and push-block
//! members out of a GLSL source and its includes.

use super::*;

// GLSL: just enough of it to name what reflection found.

/// Declarations of one source with its includes, across every `#ifdef`
/// branch: which branch a module compiles is what its reflection says, so
/// the parser need not evaluate the preprocessor.
#[derive(Default)]
pub(crate) struct Glsl {
    /// (set, binding) → names declared with it, in source order, unique.
    pub(crate) bindings: BTreeMap<(u32, u32), Vec<Named>>,
    /// constant_id → (name, GLSL type).
    pub(crate) specs: BTreeMap<u32, Vec<(String, String)>>,
    /// Ids given to `local_size_*_id`: spec constants that size the
    /// workgroup and have no `constant_id` name of their own.
    pub(crate) local_size_ids: BTreeSet<u32>,
    /// Every `layout(push_constant)` block (one per `#ifdef` branch at most).
    pub(crate) push_blocks: Vec<Vec<Member>>,
}

#[derive(Clone, PartialEq)]
pub(crate) struct Named {
    pub(crate) name: String,
    pub(crate) comment: String,
}

#[derive(Clone)]
pub(crate) struct Member {
    pub(crate) ty: String,
    pub(crate) name: String,
    pub(crate) array: Option<u32>,
    pub(crate) comment: String,
}

/// `layout(...)` qualifiers: (key, value), value empty for a bare key.
type Layout = Vec<(String, String)>;

/// A `{ ... }` block whose closing `}` is still ahead, with its member
/// statements (text, trailing comment) so far. Only push-constant members
/// are parsed: other blocks need only a name, and their members (runtime
/// arrays, structs) are beyond what the generator reads.
pub(crate) struct OpenBlock {
    pub(crate) layout: Layout,
    pub(crate) name: String,
    pub(crate) members: Vec<(String, String)>,
}

/// One `;`-terminated statement, comments removed; `comment` is a `//`
/// comment that followed the `;` on the same line.
pub(crate) struct Statement {
    pub(crate) text: String,
    pub(crate) comment: String,
}

pub(crate) fn parse_glsl(glsl_dir: &Path, source: &str) -> Glsl {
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
pub(crate) fn expand(glsl_dir: &Path, path: &Path, seen: &mut BTreeSet<PathBuf>, out: &mut String) {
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

pub(crate) fn statements(text: &str) -> Vec<Statement> {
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
pub(crate) fn split_layout(text: &str) -> Option<(Layout, &str)> {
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

pub(crate) fn qualifier<'a>(layout: &'a [(String, String)], key: &str) -> Option<&'a str> {
    layout
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

pub(crate) fn literal(source: &str, key: &str, value: &str) -> u32 {
    value.parse().unwrap_or_else(|_| {
        panic!("glsl/{source}: `{key} = {value}` is not an integer literal; the interface generator reads numbers only")
    })
}

pub(crate) fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

pub(crate) fn last_identifier(text: &str) -> Option<String> {
    let trimmed = text.trim_end();
    let start = trimmed
        .rfind(|c: char| !is_ident_char(c))
        .map_or(0, |i| i + 1);
    let ident = &trimmed[start..];
    (!ident.is_empty() && !ident.starts_with(|c: char| c.is_ascii_digit()))
        .then(|| ident.to_owned())
}

/// Members declared by one statement inside a block: `type a, b[2]`.
pub(crate) fn members_of(source: &str, text: &str, comment: &str) -> Vec<Member> {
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
