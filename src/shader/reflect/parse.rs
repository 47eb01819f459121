//! Decoding single instructions: entry points, constants, types, image
//! kinds, and the small tables (formats) reflection maps them through.

use super::*;

pub(super) fn entry_point(inst: &Inst) -> Result<EntryPoint> {
    let (name, name_words) = inst.string(2)?;
    Ok(EntryPoint {
        model: inst.word(0)?,
        id: inst.word(1)?,
        name,
        interface: inst.rest(2 + name_words).to_vec(),
    })
}

/// Parses a constant instruction; `None` for ones never needed as values.
pub(super) fn constant(inst: &Inst) -> Result<Option<Constant>> {
    let scalar = |value, spec| {
        Ok(Constant::Scalar {
            ty: inst.word(0)?,
            value,
            spec,
        })
    };
    let constant = match inst.opcode {
        op::CONSTANT_TRUE => scalar(1, false)?,
        op::CONSTANT_FALSE => scalar(0, false)?,
        op::CONSTANT => scalar(inst.word(2)?, false)?,
        op::SPEC_CONSTANT_TRUE => scalar(1, true)?,
        op::SPEC_CONSTANT_FALSE => scalar(0, true)?,
        op::SPEC_CONSTANT => scalar(inst.word(2)?, true)?,
        op::CONSTANT_COMPOSITE | op::SPEC_CONSTANT_COMPOSITE => {
            Constant::Composite(inst.rest(2).to_vec())
        }
        op::SPEC_CONSTANT_OP => Constant::Expression,
        _ => return Ok(None),
    };
    Ok(Some(constant))
}

/// Parses a type instruction; `None` for opcodes that declare no type of
/// interest here.
pub(super) fn parse_type(inst: &Inst) -> Result<Option<Type>> {
    let w = |i| inst.word(i);
    let ty = match inst.opcode {
        op::TYPE_BOOL => Type::Bool,
        op::TYPE_INT => Type::Int {
            width: w(1)?,
            signed: w(2)? != 0,
        },
        op::TYPE_FLOAT => Type::Float { width: w(1)? },
        op::TYPE_VECTOR => Type::Vector {
            component: w(1)?,
            count: w(2)?,
        },
        op::TYPE_MATRIX => Type::Matrix {
            column: w(1)?,
            count: w(2)?,
        },
        op::TYPE_IMAGE => Type::Image(ImageType {
            dim: w(2)?,
            arrayed: w(4)? != 0,
            sampled: w(6)?,
            format: w(7)?,
        }),
        op::TYPE_SAMPLER => Type::Sampler,
        op::TYPE_SAMPLED_IMAGE => Type::SampledImage { image: w(1)? },
        op::TYPE_ARRAY => Type::Array {
            element: w(1)?,
            length: w(2)?,
        },
        op::TYPE_RUNTIME_ARRAY => Type::RuntimeArray { element: w(1)? },
        op::TYPE_STRUCT => Type::Struct {
            members: inst.rest(1).to_vec(),
        },
        op::TYPE_POINTER => Type::Pointer { pointee: w(2)? },
        op::TYPE_ACCELERATION_STRUCTURE => Type::Opaque("acceleration structure"),
        _ => return Ok(None),
    };
    Ok(Some(ty))
}

/// Texel buffers and input attachments need descriptor kinds this module does
/// not offer; refusing them beats building a layout that fails validation.
pub(super) fn image_kind(image: &ImageType, kind: DescriptorKind) -> Result<DescriptorKind> {
    match image.dim {
        DIM_BUFFER => Err(ReflectError::Unsupported("texel buffer descriptors".into())),
        DIM_SUBPASS_DATA => Err(ReflectError::Unsupported(
            "input attachment descriptors".into(),
        )),
        _ => Ok(kind),
    }
}

/// Sorts bindings and folds variables that alias one binding into one entry,
/// since a set layout may list each binding only once.
pub(super) fn merge_aliases(mut bindings: Vec<ReflectedBinding>) -> Result<Vec<ReflectedBinding>> {
    bindings.sort_by_key(|b| (b.set, b.binding));
    let mut out: Vec<ReflectedBinding> = Vec::with_capacity(bindings.len());
    for b in bindings {
        match out.last() {
            Some(prev) if (prev.set, prev.binding) == (b.set, b.binding) => {
                if (prev.kind, prev.count) != (b.kind, b.count) {
                    return Err(ReflectError::Unsupported(format!(
                        "set {} binding {} is declared as both {:?}[{}] and {:?}[{}]",
                        b.set, b.binding, prev.kind, prev.count, b.kind, b.count
                    )));
                }
            }
            _ => out.push(b),
        }
    }
    Ok(out)
}

pub(super) fn overflow() -> ReflectError {
    ReflectError::Unsupported("size does not fit in 32 bits".into())
}

pub(super) fn too_deep() -> ReflectError {
    ReflectError::Unsupported(format!("types nested deeper than {MAX_TYPE_DEPTH} levels"))
}

/// Maps a SPIR-V `ImageFormat` to the Vulkan format with the same layout.
pub(super) fn vk_format(format: u32) -> Option<vk::Format> {
    use vk::Format as F;
    Some(match format {
        1 => F::R32G32B32A32_SFLOAT,
        2 => F::R16G16B16A16_SFLOAT,
        3 => F::R32_SFLOAT,
        4 => F::R8G8B8A8_UNORM,
        5 => F::R8G8B8A8_SNORM,
        6 => F::R32G32_SFLOAT,
        7 => F::R16G16_SFLOAT,
        8 => F::B10G11R11_UFLOAT_PACK32,
        9 => F::R16_SFLOAT,
        10 => F::R16G16B16A16_UNORM,
        11 => F::A2B10G10R10_UNORM_PACK32,
        12 => F::R16G16_UNORM,
        13 => F::R8G8_UNORM,
        14 => F::R16_UNORM,
        15 => F::R8_UNORM,
        16 => F::R16G16B16A16_SNORM,
        17 => F::R16G16_SNORM,
        18 => F::R8G8_SNORM,
        19 => F::R16_SNORM,
        20 => F::R8_SNORM,
        21 => F::R32G32B32A32_SINT,
        22 => F::R16G16B16A16_SINT,
        23 => F::R8G8B8A8_SINT,
        24 => F::R32_SINT,
        25 => F::R32G32_SINT,
        26 => F::R16G16_SINT,
        27 => F::R8G8_SINT,
        28 => F::R16_SINT,
        29 => F::R8_SINT,
        30 => F::R32G32B32A32_UINT,
        31 => F::R16G16B16A16_UINT,
        32 => F::R8G8B8A8_UINT,
        33 => F::R32_UINT,
        34 => F::A2B10G10R10_UINT_PACK32,
        35 => F::R32G32_UINT,
        36 => F::R16G16_UINT,
        37 => F::R8G8_UINT,
        38 => F::R16_UINT,
        39 => F::R8_UINT,
        40 => F::R64_UINT,
        41 => F::R64_SINT,
        _ => return None,
    })
}
