//! The embedded-module table and the `shader::interface` source.

use super::*;

// Generated code. Writing to a String cannot fail, hence the `let _ =`.

/// `MODULES` for src/shader/mod.rs: the manifest's modules (harness ones
/// behind the feature) and, with a warning, any .spv the manifest does not
/// list, so the test that compares spirv/ with the manifest still sees it.
pub(crate) fn embedded_modules(modules: &[Described], spirv_dir: &Path) -> String {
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
        if !rows.contains_key(stem) {
            // Embedded without an interface, so the test that compares
            // spirv/ with the manifest still sees it.
            let row = format!("    ({stem:?}, {}),\n", embed(&file));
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

/// Embeds spirv/`file` by a path relative to the crate root, so the
/// generated file reads the same wherever the crate is checked out.
fn embed(file: &str) -> String {
    format!("include_bytes!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/spirv/{file}\"))")
}

pub(crate) fn interface(modules: &[Described]) -> String {
    let mut w = String::new();
    module_enum(&mut w, modules);
    module_impl(&mut w, modules);
    // One interface per source, in the manifest's order of first mention.
    let mut sources: Vec<&str> = Vec::new();
    for m in modules {
        if !sources.contains(&m.entry.source.as_str()) {
            sources.push(&m.entry.source);
        }
    }
    for source in sources {
        let variants: Vec<&Described> = modules
            .iter()
            .filter(|m| m.entry.source == source)
            .collect();
        source_interface(&mut w, source, &variants);
    }
    w
}

pub(crate) fn module_enum(w: &mut String, modules: &[Described]) {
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
pub(crate) fn per_module(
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
pub(crate) fn slice(items: impl Iterator<Item = String>) -> String {
    format!("&[{}]", items.collect::<Vec<_>>().join(", "))
}

pub(crate) fn module_impl(w: &mut String, modules: &[Described]) {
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
        |m| embed(&format!("{}.spv", m.entry.name)),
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
            Some(_) => format!("{}::PUSH_FIELDS", source_module_name(&m.entry.source)),
            None => "&[]".to_owned(),
        },
    );
    per_module(
        w,
        modules,
        "The modules compiled from this one's GLSL source, which share its\ninterface module (`interface::<source>`).",
        "siblings(self) -> &'static [Module]",
        |m| format!("{}::MODULES", source_module_name(&m.entry.source)),
    );
    w.push_str("}\n\n");
}

pub(crate) fn family_key(entry: &ManifestEntry) -> (String, Vec<(String, String)>) {
    let mut defines: Vec<_> = entry
        .defines
        .iter()
        .filter(|(k, _)| !OUTPUT_DEFINES.contains(&k.as_str()))
        .cloned()
        .collect();
    defines.sort();
    (entry.source.clone(), defines)
}

pub(crate) fn output_of(entry: &ManifestEntry) -> Option<&'static str> {
    OUTPUT_FORMATS
        .iter()
        .find(|(_, define, _)| entry.defines.iter().any(|(k, v)| k == define && v != "0"))
        .map(|(variant, _, _)| *variant)
}

pub(crate) fn with_output(w: &mut String, modules: &[Described]) {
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

/// The name of `source`'s interface module: its path in glsl/ without the
/// extension, `/` as `_`, and a graphics stage's extension kept
/// (`gbuffer.vert` → `gbuffer_vert`, `test/affine.comp` → `test_affine`).
pub(crate) fn source_module_name(source: &str) -> String {
    let (stem, ext) = source.rsplit_once('.').unwrap_or((source, ""));
    let stem = stem.replace('/', "_");
    match ext {
        "comp" | "" => stem,
        stage => format!("{stem}_{stage}"),
    }
}

/// One interface per GLSL source: the union of its variants' bindings and
/// constants (each marked with the variants that have it, when not all
/// do) and the push block every variant shares.
pub(crate) fn source_interface(w: &mut String, source: &str, variants: &[&Described]) {
    let name = source_module_name(source);
    let all_harness = variants.iter().all(|m| m.entry.harness);
    let context = format!("shader interface of glsl/{source}");
    let listed: Vec<String> = variants
        .iter()
        .map(|m| format!("`{}`", m.entry.name))
        .collect();
    let _ = write!(
        w,
        "/// Interface of glsl/{source}, shared by its variants {}.
{cfg}pub mod {name} {{
    /// The modules compiled from this source.
    pub const MODULES: &[super::Module] = &[{}];

    /// Descriptor bindings the source declares, named from the GLSL.
    pub mod binding {{
",
        listed.join(", "),
        variants
            .iter()
            .map(|m| format!(
                "{}super::Module::{}",
                cfg(m.entry.harness && !all_harness),
                m.variant
            ))
            .collect::<Vec<_>>()
            .join(", "),
        cfg = cfg_line(all_harness, ""),
    );
    // Only in some variants: say which, so a caller knows when it applies.
    let only_in = |has: &dyn Fn(&Described) -> bool| -> String {
        let with: Vec<&str> = variants
            .iter()
            .filter(|m| has(m))
            .map(|m| m.entry.name.as_str())
            .collect();
        if with.len() == variants.len() {
            String::new()
        } else {
            format!(
                " Only in {}.",
                with.iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    };
    let mut seen: BTreeMap<String, (u32, u32)> = BTreeMap::new();
    for m in variants {
        for b in &m.bindings {
            if let Some(&(set, binding)) = seen.get(&b.constant) {
                if (set, binding) != (b.set, b.binding) {
                    panic!("{context}: `{}` is binding {} in one variant and {} in `{}`; give each its own name", b.glsl, binding, b.binding, m.entry.name);
                }
                continue;
            }
            seen.insert(b.constant.clone(), (b.set, b.binding));
            let comment = match b.comment.as_str() {
                "" => String::new(),
                c => format!(": {}", doc_text(c)),
            };
            let constant = b.constant.clone();
            let only = only_in(&|v: &Described| v.bindings.iter().any(|x| x.constant == constant));
            let _ = write!(
                w,
                "        /// Binding of `{}` ({}){comment}.{only}\n        pub const {}: u32 = {};\n",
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
    }
    w.push_str(
        "    }

    /// Specialization constant ids the source declares, named from the GLSL.
    pub mod spec {
",
    );
    let mut seen: BTreeMap<String, u32> = BTreeMap::new();
    for m in variants {
        for s in &m.specs {
            let constant = screaming(&s.glsl);
            if let Some(&id) = seen.get(&constant) {
                if id != s.id {
                    panic!(
                        "{context}: `{}` is constant_id {id} in one variant and {} in `{}`",
                        s.glsl, s.id, m.entry.name
                    );
                }
                continue;
            }
            seen.insert(constant.clone(), s.id);
            let glsl = s.glsl.clone();
            let only = only_in(&|v: &Described| v.specs.iter().any(|x| x.glsl == glsl));
            let _ = write!(
                w,
                "        /// `constant_id` of `{} {}` (default {}).{only}\n        pub const {}: u32 = {};\n",
                s.ty,
                s.glsl,
                spec_default(s.default),
                constant,
                s.id
            );
        }
    }
    w.push_str("    }\n");
    // Every variant that pushes pushes the same block.
    let pushes: Vec<(&str, &Push)> = variants
        .iter()
        .filter_map(|m| m.push.as_ref().map(|p| (m.entry.name.as_str(), p)))
        .collect();
    if let Some(&(first, push)) = pushes.first() {
        let layout = |p: &Push| -> Vec<(String, u32, u32)> {
            p.fields
                .iter()
                .map(|f| (f.name.clone(), f.offset, f.size))
                .collect()
        };
        for &(other, p) in &pushes[1..] {
            if layout(p) != layout(push) || p.size != push.size {
                panic!("{context}: the push block of `{other}` differs from `{first}`'s; one source has one push block, so declare it outside every #ifdef");
            }
        }
        push_struct(w, source, push);
    }
    w.push_str("}\n\n");
}

pub(crate) fn push_struct(w: &mut String, source: &str, push: &Push) {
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

        /// The GLSL source this block is declared in.
        pub const SOURCE: &'static str = {source:?};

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

    impl super::PushConstants for Push {{
        fn push_bytes(&self) -> &[u8] {{
            self.as_bytes()
        }}
        fn source(&self) -> Option<&'static str> {{
            Some(Self::SOURCE)
        }}
    }}

    /// `Push`'s fields: (name, offset, size), padding included.
    pub const PUSH_FIELDS: &[(&str, usize, usize)] = &[
",
        size = push.size,
        source = source,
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
