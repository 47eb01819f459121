//! One module's interface: its reflected numbers joined to the GLSL names,
//! with the checks that stop generation when they disagree.

use super::*;

// Modules: reflection joined with the names.

pub(crate) struct Described {
    pub(crate) entry: ManifestEntry,
    /// CamelCase variant of `Module`.
    pub(crate) variant: String,
    pub(crate) bindings: Vec<BindingName>,
    pub(crate) specs: Vec<SpecName>,
    pub(crate) push: Option<Push>,
}

pub(crate) struct BindingName {
    /// GLSL name; several joined by `_or_` (see `joined`).
    pub(crate) glsl: String,
    pub(crate) constant: String,
    pub(crate) set: u32,
    pub(crate) binding: u32,
    pub(crate) kind: DescriptorKind,
    pub(crate) comment: String,
}

pub(crate) struct SpecName {
    pub(crate) glsl: String,
    pub(crate) ty: String,
    pub(crate) id: u32,
    pub(crate) default: SpecValue,
}

pub(crate) struct Push {
    pub(crate) size: u32,
    pub(crate) fields: Vec<Field>,
}

#[derive(Clone)]
pub(crate) struct Field {
    /// Rust field name; `_padN` for the gaps std430 leaves.
    pub(crate) name: String,
    pub(crate) rust_ty: String,
    pub(crate) offset: u32,
    pub(crate) size: u32,
    /// The GLSL declaration, `None` for padding.
    pub(crate) glsl: Option<Member>,
}

pub(crate) fn describe(entry: &ManifestEntry, glsl: &Glsl, spirv_dir: &Path) -> Described {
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
pub(crate) fn joined<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join("_or_")
}

pub(crate) fn check_stem(stem: &str) {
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

pub(crate) fn unique<'a>(context: &str, what: &str, names: impl Iterator<Item = &'a str>) {
    let mut seen = BTreeSet::new();
    for name in names {
        if !seen.insert(name) {
            panic!("{context}: two {what} names become `{name}` in Rust; rename one in the GLSL");
        }
    }
}

/// GLSL type → (scalar kind, scalars, Rust type, bytes in std430).
/// `bool` is 32 bits in a block (SPIR-V has no sized bool), hence `u32`.
pub(crate) fn rust_type(ty: &str) -> Option<(ScalarKind, u32, String, u32)> {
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

pub(crate) fn push_layout(context: &str, reflection: &Reflection, glsl: &Glsl) -> Option<Push> {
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

pub(crate) fn push_fields(block: &[Member], reflection: &Reflection) -> Result<Vec<Field>, String> {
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
