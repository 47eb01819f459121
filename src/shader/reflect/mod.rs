//! Descriptor-layout reflection for compute shaders, read straight from SPIR-V.
//!
//! Pipeline layouts are derived from the shader binary instead of being written
//! by hand, so a module and the layout it is bound with cannot drift apart when
//! a shader is edited or hot-reloaded. Only the part of SPIR-V that decides a
//! compute pipeline's layout is understood; anything else that would change the
//! layout is reported as [`ReflectError::Unsupported`] rather than guessed.
//!
//! Binaries may come from disk at run time, so every read is bounds-checked and
//! malformed input yields an error, never a panic.

use std::collections::HashMap;

use ash::vk;

const MAGIC: u32 = 0x0723_0203;
const HEADER_WORDS: usize = 5;
/// SPIR-V 1.4 started listing every global a shader uses in its entry point.
const VERSION_1_4: u32 = 0x0001_0400;
const VERSION_1_6: u32 = 0x0001_0600;
/// Valid modules define types before use, but a corrupt one can make a type
/// contain itself; this bounds the recursion that would otherwise follow.
const MAX_TYPE_DEPTH: u32 = 32;

mod op {
    pub const NAME: u16 = 5;
    pub const ENTRY_POINT: u16 = 15;
    pub const EXECUTION_MODE: u16 = 16;
    pub const TYPE_BOOL: u16 = 20;
    pub const TYPE_INT: u16 = 21;
    pub const TYPE_FLOAT: u16 = 22;
    pub const TYPE_VECTOR: u16 = 23;
    pub const TYPE_MATRIX: u16 = 24;
    pub const TYPE_IMAGE: u16 = 25;
    pub const TYPE_SAMPLER: u16 = 26;
    pub const TYPE_SAMPLED_IMAGE: u16 = 27;
    pub const TYPE_ARRAY: u16 = 28;
    pub const TYPE_RUNTIME_ARRAY: u16 = 29;
    pub const TYPE_STRUCT: u16 = 30;
    pub const TYPE_POINTER: u16 = 32;
    pub const CONSTANT_TRUE: u16 = 41;
    pub const CONSTANT_FALSE: u16 = 42;
    pub const CONSTANT: u16 = 43;
    pub const CONSTANT_COMPOSITE: u16 = 44;
    pub const SPEC_CONSTANT_TRUE: u16 = 48;
    pub const SPEC_CONSTANT_FALSE: u16 = 49;
    pub const SPEC_CONSTANT: u16 = 50;
    pub const SPEC_CONSTANT_COMPOSITE: u16 = 51;
    pub const SPEC_CONSTANT_OP: u16 = 52;
    pub const VARIABLE: u16 = 59;
    pub const DECORATE: u16 = 71;
    pub const MEMBER_DECORATE: u16 = 72;
    pub const EXECUTION_MODE_ID: u16 = 331;
    pub const TYPE_ACCELERATION_STRUCTURE: u16 = 5341;
}

mod decoration {
    pub const SPEC_ID: u32 = 1;
    pub const BLOCK: u32 = 2;
    pub const BUFFER_BLOCK: u32 = 3;
    pub const ROW_MAJOR: u32 = 4;
    pub const ARRAY_STRIDE: u32 = 6;
    pub const MATRIX_STRIDE: u32 = 7;
    pub const BUILT_IN: u32 = 11;
    pub const BINDING: u32 = 33;
    pub const DESCRIPTOR_SET: u32 = 34;
    pub const OFFSET: u32 = 35;
    pub const BUILT_IN_WORKGROUP_SIZE: u32 = 25;
}

mod storage {
    pub const UNIFORM_CONSTANT: u32 = 0;
    pub const UNIFORM: u32 = 2;
    pub const PUSH_CONSTANT: u32 = 9;
    pub const STORAGE_BUFFER: u32 = 12;
}

const EXECUTION_MODEL_GL_COMPUTE: u32 = 5;
const MODE_LOCAL_SIZE: u32 = 17;
const MODE_LOCAL_SIZE_ID: u32 = 38;
const DIM_BUFFER: u32 = 5;
const DIM_SUBPASS_DATA: u32 = 6;

/// What a binding holds, at the granularity a descriptor-set layout needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DescriptorKind {
    /// `sampler2D` and friends (`OpTypeSampledImage`).
    CombinedImageSampler,
    /// `texture2D` and friends (`OpTypeImage`, Sampled = 1).
    SampledImage,
    /// `sampler` (`OpTypeSampler`).
    Sampler,
    /// `image2D` and friends (`OpTypeImage`, Sampled = 2).
    StorageImage,
    /// `uniform` block (Uniform storage class, `Block`).
    UniformBuffer,
    /// `buffer` block (StorageBuffer storage class, or Uniform + `BufferBlock`
    /// as SPIR-V 1.0-1.2 spell it).
    StorageBuffer,
}

impl DescriptorKind {
    /// The descriptor type to put in a `vk::DescriptorSetLayoutBinding`.
    pub fn vk_type(self) -> vk::DescriptorType {
        match self {
            Self::CombinedImageSampler => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            Self::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
            Self::Sampler => vk::DescriptorType::SAMPLER,
            Self::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
            Self::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
            Self::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        }
    }
}

/// One descriptor binding a shader declares.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReflectedBinding {
    /// `DescriptorSet` decoration.
    pub set: u32,
    /// `Binding` decoration.
    pub binding: u32,
    /// What kind of descriptor it takes.
    pub kind: DescriptorKind,
    /// Descriptor count: 1, the product of the array lengths for arrays of
    /// resources, or 0 for a runtime-sized array, whose bound only the caller
    /// knows (e.g. with `VARIABLE_DESCRIPTOR_COUNT`).
    pub count: u32,
    /// `OpName` of the variable; `""` when the compiler emitted none.
    pub name: String,
    /// Declared format of a storage image, so views can be checked against it;
    /// `None` for other kinds and for `Unknown` (format-less) images.
    pub storage_format: Option<vk::Format>,
    /// SPIR-V `Dim` of an image (0 = 1D, 1 = 2D, 2 = 3D, 3 = Cube, ...); `None`
    /// for non-images. An `Option` because 0 is itself a valid dimension.
    pub dim: Option<u32>,
    /// Whether the image is an array image (`sampler2DArray`, ...).
    pub arrayed: bool,
}

/// Everything needed to build a compute pipeline and its layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Reflection {
    /// Name of the first `GLCompute` entry point (or, from
    /// [`reflect_any_stage`], of the first entry point of any stage).
    pub entry_point: String,
    /// Its SPIR-V `ExecutionModel` (0 vertex, 4 fragment, 5 compute).
    pub execution_model: u32,
    /// Workgroup size, with specialization constants at their default values.
    pub local_size: [u32; 3],
    /// Sorted by `(set, binding)`; aliases of one binding appear once.
    pub bindings: Vec<ReflectedBinding>,
    /// Bytes of push-constant range the shader can read (0 if none).
    pub push_constant_size: u32,
    /// Members of the push-constant block, sorted by offset (empty if none).
    pub push_constants: Vec<PushMember>,
    /// Sorted by id.
    pub spec_constants: Vec<SpecConstant>,
}

/// A specialization constant a pipeline may override.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecConstant {
    /// The `constant_id`, i.e. `vk::SpecializationMapEntry::constant_id`.
    pub id: u32,
    /// `OpName` of the constant; `""` when none.
    pub name: String,
    /// Value used when the pipeline does not specialize it.
    pub default: SpecValue,
}

/// Default value of a specialization constant; each variant is 4 bytes of
/// specialization data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpecValue {
    /// `bool` constant.
    Bool(bool),
    /// 32-bit unsigned integer.
    U32(u32),
    /// 32-bit signed integer.
    I32(i32),
    /// 32-bit float.
    F32(f32),
}

/// One member of the push-constant block, as its layout decorations place it.
///
/// Stripped binaries carry no member names, so this is what code generated
/// from the GLSL sources checks its member list against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PushMember {
    /// `Offset` decoration: bytes from the start of the block.
    pub offset: u32,
    /// Bytes the member occupies, column or array padding included.
    pub size: u32,
    /// Type of its scalars.
    pub kind: ScalarKind,
    /// Scalars per element: 1 for a scalar, N for a vector, columns × rows
    /// for a matrix (16 for `mat4`); 0 for [`ScalarKind::Other`].
    pub components: u32,
    /// Set for an array of scalars, vectors or matrices.
    pub array: Option<ArrayLayout>,
}

/// Length and stride of an array member.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArrayLayout {
    /// Element count; 0 for a runtime-sized array.
    pub len: u32,
    /// Bytes from one element to the next (`ArrayStride`).
    pub stride: u32,
}

/// Scalar type of a [`PushMember`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarKind {
    /// 32-bit float.
    F32,
    /// 32-bit signed integer.
    I32,
    /// 32-bit unsigned integer; also a `bool`, which blocks store as 32 bits.
    U32,
    /// A struct, a nested array, a non-32-bit scalar or a pointer: only its
    /// offset and size are described.
    Other,
}

/// Why a binary could not be reflected; offsets count 32-bit words from the
/// start of the module, header included. The messages say what is wrong.
#[allow(missing_docs)]
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ReflectError {
    #[error("SPIR-V length {0} bytes is not a multiple of 4")]
    NotWordAligned(usize),
    #[error("not SPIR-V: missing magic number 0x07230203")]
    NotSpirv,
    #[error("unsupported SPIR-V version {major}.{minor}")]
    UnsupportedVersion { major: u32, minor: u32 },
    #[error("SPIR-V truncated at word {offset}")]
    Truncated { offset: usize },
    #[error("malformed SPIR-V instruction (opcode {opcode}) at word {offset}")]
    Malformed { offset: usize, opcode: u16 },
    #[error("SPIR-V id %{0} is used but never defined")]
    UndefinedId(u32),
    #[error("SPIR-V module has no GLCompute entry point")]
    NoComputeEntryPoint,
    #[error("SPIR-V module has no entry point")]
    NoEntryPoint,
    #[error("compute entry point declares no workgroup size")]
    NoLocalSize,
    #[error("unsupported SPIR-V: {0}")]
    Unsupported(String),
}

type Result<T> = std::result::Result<T, ReflectError>;

/// Reflects the first `GLCompute` entry point of a SPIR-V module.
pub fn reflect(bytes: &[u8]) -> Result<Reflection> {
    let words = words(bytes)?;
    let version = check_header(&words)?;
    let mut module = Module {
        interface_lists_globals: version >= VERSION_1_4,
        ..Module::default()
    };
    for inst in instructions(&words)? {
        module.record(&inst)?;
    }
    module.reflection(false)
}

/// Like [`reflect`], but a module without a compute entry point reflects its
/// first entry point of any stage (a vertex or fragment shader), with
/// `local_size` `[0, 0, 0]`: graphics stages have bindings, push constants
/// and specialization constants too, and generated interfaces need them.
pub fn reflect_any_stage(bytes: &[u8]) -> Result<Reflection> {
    let words = words(bytes)?;
    let version = check_header(&words)?;
    let mut module = Module {
        interface_lists_globals: version >= VERSION_1_4,
        ..Module::default()
    };
    for inst in instructions(&words)? {
        module.record(&inst)?;
    }
    module.reflection(true)
}

/// Splits a SPIR-V binary into words, undoing a big-endian byte order (which
/// the magic number reveals) so callers can load `.spv` files from anywhere.
pub fn words(bytes: &[u8]) -> Result<Vec<u32>> {
    if bytes.len() % 4 != 0 {
        return Err(ReflectError::NotWordAligned(bytes.len()));
    }
    let mut words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| c.iter().rev().fold(0, |w, &b| (w << 8) | u32::from(b)))
        .collect();
    match words.first() {
        Some(&MAGIC) => {}
        Some(w) if w.swap_bytes() == MAGIC => words.iter_mut().for_each(|w| *w = w.swap_bytes()),
        _ => return Err(ReflectError::NotSpirv),
    }
    Ok(words)
}

/// Returns the module's version word.
fn check_header(words: &[u32]) -> Result<u32> {
    if words.len() < HEADER_WORDS {
        return Err(ReflectError::Truncated {
            offset: words.len(),
        });
    }
    let version = words.get(1).copied().unwrap_or_default();
    let (major, minor) = ((version >> 16) & 0xff, (version >> 8) & 0xff);
    // The top and bottom bytes are reserved as 0.
    if version & 0xff00_00ff != 0 || major != 1 || version > VERSION_1_6 {
        return Err(ReflectError::UnsupportedVersion { major, minor });
    }
    Ok(version)
}

/// One instruction of the stream; `offset` is its word index in the module.
struct Inst<'a> {
    opcode: u16,
    offset: usize,
    operands: &'a [u32],
}

impl Inst<'_> {
    fn malformed(&self) -> ReflectError {
        ReflectError::Malformed {
            offset: self.offset,
            opcode: self.opcode,
        }
    }

    fn word(&self, index: usize) -> Result<u32> {
        self.operands
            .get(index)
            .copied()
            .ok_or_else(|| self.malformed())
    }

    fn rest(&self, index: usize) -> &[u32] {
        self.operands.get(index..).unwrap_or_default()
    }

    /// Decodes a nul-terminated literal string; also returns how many words it
    /// occupied so operands after it can be found.
    fn string(&self, index: usize) -> Result<(String, usize)> {
        let bytes: Vec<u8> = self
            .rest(index)
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .collect();
        let len = bytes
            .iter()
            .position(|&b| b == 0)
            .ok_or_else(|| self.malformed())?;
        let text = String::from_utf8_lossy(bytes.get(..len).unwrap_or_default());
        Ok((text.into_owned(), len / 4 + 1))
    }
}

fn instructions(words: &[u32]) -> Result<Vec<Inst<'_>>> {
    let mut out = Vec::new();
    let mut offset = HEADER_WORDS;
    while let Some(&first) = words.get(offset) {
        let (count, opcode) = ((first >> 16) as usize, (first & 0xffff) as u16);
        if count == 0 {
            return Err(ReflectError::Malformed { offset, opcode });
        }
        let operands = words
            .get(offset + 1..offset + count)
            .ok_or(ReflectError::Truncated { offset })?;
        out.push(Inst {
            opcode,
            offset,
            operands,
        });
        offset += count;
    }
    Ok(out)
}

#[derive(Default)]
struct Decorations {
    set: Option<u32>,
    binding: Option<u32>,
    spec_id: Option<u32>,
    block: bool,
    buffer_block: bool,
    array_stride: Option<u32>,
    workgroup_size: bool,
}

/// Layout decorations of a struct member, which size its matrices.
#[derive(Default, Clone, Copy)]
struct MemberLayout {
    offset: Option<u32>,
    matrix_stride: Option<u32>,
    row_major: bool,
}

struct ImageType {
    dim: u32,
    arrayed: bool,
    sampled: u32,
    format: u32,
}

enum Type {
    Bool,
    Int {
        width: u32,
        signed: bool,
    },
    Float {
        width: u32,
    },
    Vector {
        component: u32,
        count: u32,
    },
    Matrix {
        column: u32,
        count: u32,
    },
    Image(ImageType),
    Sampler,
    SampledImage {
        image: u32,
    },
    Array {
        element: u32,
        length: u32,
    },
    RuntimeArray {
        element: u32,
    },
    Struct {
        members: Vec<u32>,
    },
    Pointer {
        pointee: u32,
    },
    /// Recognised only to name it in an error.
    Opaque(&'static str),
}

enum Constant {
    Scalar {
        ty: u32,
        value: u32,
        spec: bool,
    },
    Composite(Vec<u32>),
    /// `OpSpecConstantOp`: its value needs an evaluator this module lacks.
    Expression,
}

struct Variable {
    id: u32,
    ty: u32,
    storage: u32,
}

struct EntryPoint {
    model: u32,
    id: u32,
    name: String,
    interface: Vec<u32>,
}

enum LocalSize {
    Literal([u32; 3]),
    Ids([u32; 3]),
}

/// The module-level declarations, indexed by id.
mod module;
mod parse;

use parse::*;

#[derive(Default)]
struct Module {
    interface_lists_globals: bool,
    names: HashMap<u32, String>,
    decorations: HashMap<u32, Decorations>,
    members: HashMap<(u32, u32), MemberLayout>,
    types: HashMap<u32, Type>,
    constants: HashMap<u32, Constant>,
    variables: Vec<Variable>,
    entry_points: Vec<EntryPoint>,
    local_sizes: HashMap<u32, LocalSize>,
}

#[cfg(test)]
mod tests;
