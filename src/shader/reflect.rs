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
    /// Name of the first `GLCompute` entry point.
    pub entry_point: String,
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

impl Module {
    fn record(&mut self, inst: &Inst) -> Result<()> {
        match inst.opcode {
            op::NAME => {
                self.names.insert(inst.word(0)?, inst.string(1)?.0);
            }
            op::ENTRY_POINT => self.entry_points.push(entry_point(inst)?),
            op::EXECUTION_MODE | op::EXECUTION_MODE_ID => self.execution_mode(inst)?,
            op::DECORATE => self.decorate(inst)?,
            op::MEMBER_DECORATE => self.decorate_member(inst)?,
            op::VARIABLE => self.variables.push(Variable {
                ty: inst.word(0)?,
                id: inst.word(1)?,
                storage: inst.word(2)?,
            }),
            op::CONSTANT_TRUE..=op::SPEC_CONSTANT_OP => {
                if let Some(constant) = constant(inst)? {
                    self.constants.insert(inst.word(1)?, constant);
                }
            }
            _ => {
                if let Some(ty) = parse_type(inst)? {
                    self.types.insert(inst.word(0)?, ty);
                }
            }
        }
        Ok(())
    }

    fn execution_mode(&mut self, inst: &Inst) -> Result<()> {
        let vec3 = || Ok::<_, ReflectError>([inst.word(2)?, inst.word(3)?, inst.word(4)?]);
        let size = match inst.word(1)? {
            MODE_LOCAL_SIZE => LocalSize::Literal(vec3()?),
            MODE_LOCAL_SIZE_ID => LocalSize::Ids(vec3()?),
            _ => return Ok(()),
        };
        self.local_sizes.insert(inst.word(0)?, size);
        Ok(())
    }

    fn decorate(&mut self, inst: &Inst) -> Result<()> {
        let target = self.decorations.entry(inst.word(0)?).or_default();
        match inst.word(1)? {
            decoration::SPEC_ID => target.spec_id = Some(inst.word(2)?),
            decoration::BLOCK => target.block = true,
            decoration::BUFFER_BLOCK => target.buffer_block = true,
            decoration::ARRAY_STRIDE => target.array_stride = Some(inst.word(2)?),
            decoration::BINDING => target.binding = Some(inst.word(2)?),
            decoration::DESCRIPTOR_SET => target.set = Some(inst.word(2)?),
            decoration::BUILT_IN => {
                target.workgroup_size |= inst.word(2)? == decoration::BUILT_IN_WORKGROUP_SIZE;
            }
            _ => {}
        }
        Ok(())
    }

    fn decorate_member(&mut self, inst: &Inst) -> Result<()> {
        let member = self
            .members
            .entry((inst.word(0)?, inst.word(1)?))
            .or_default();
        match inst.word(2)? {
            decoration::OFFSET => member.offset = Some(inst.word(3)?),
            decoration::MATRIX_STRIDE => member.matrix_stride = Some(inst.word(3)?),
            decoration::ROW_MAJOR => member.row_major = true,
            _ => {}
        }
        Ok(())
    }

    fn reflection(&self, any_stage: bool) -> Result<Reflection> {
        let compute = self
            .entry_points
            .iter()
            .find(|e| e.model == EXECUTION_MODEL_GL_COMPUTE);
        let entry = match compute {
            Some(entry) => entry,
            None if any_stage => self
                .entry_points
                .first()
                .ok_or(ReflectError::NoComputeEntryPoint)?,
            None => return Err(ReflectError::NoComputeEntryPoint),
        };
        // Before 1.4 the interface lists only Input/Output variables, so every
        // resource in the module has to be assumed used.
        let used = |v: &&Variable| !self.interface_lists_globals || entry.interface.contains(&v.id);
        let bindings = self
            .variables
            .iter()
            .filter(used)
            .filter_map(|v| self.binding(v).transpose())
            .collect::<Result<Vec<_>>>()?;
        let push_constant_size = self
            .variables
            .iter()
            .filter(used)
            .filter(|v| v.storage == storage::PUSH_CONSTANT)
            .try_fold(0, |size, v| {
                Ok(size.max(self.size_of(self.pointee(v.ty)?, MemberLayout::default(), 0)?))
            })?;
        let mut push_constants = Vec::new();
        for v in self.variables.iter().filter(used) {
            if v.storage == storage::PUSH_CONSTANT {
                push_constants.extend(self.push_members(self.pointee(v.ty)?)?);
            }
        }
        // A module with several entry points may declare one block per entry
        // point; before 1.4 all of them count as used, and members they share
        // must be listed once.
        push_constants.sort_by_key(|m| (m.offset, m.size));
        push_constants.dedup();
        let local_size = match entry.model {
            EXECUTION_MODEL_GL_COMPUTE => self.local_size(entry.id)?,
            _ => [0; 3],
        };
        Ok(Reflection {
            entry_point: entry.name.clone(),
            local_size,
            bindings: merge_aliases(bindings)?,
            push_constant_size,
            push_constants,
            spec_constants: self.spec_constants()?,
        })
    }

    /// Members of push-constant block `block`; `push_constant_size` has
    /// already checked that each has an `Offset` and a computable size.
    fn push_members(&self, block: u32) -> Result<Vec<PushMember>> {
        let Type::Struct { members } = self.ty(block)? else {
            return Ok(Vec::new());
        };
        members
            .iter()
            .zip(0u32..)
            .map(|(&member, index)| {
                let layout = self
                    .members
                    .get(&(block, index))
                    .copied()
                    .unwrap_or_default();
                let offset = layout.offset.ok_or_else(|| {
                    ReflectError::Unsupported(format!(
                        "member {index} of block %{block} has no Offset"
                    ))
                })?;
                let size = self.size_of(member, layout, 1)?;
                let (kind, components, array) = match self.ty(member)? {
                    Type::Array { element, length } => {
                        let stride =
                            match self.decorations.get(&member).and_then(|d| d.array_stride) {
                                Some(stride) => stride,
                                None => self.size_of(*element, layout, 1)?,
                            };
                        let array = ArrayLayout {
                            len: self.constant_u32(*length)?,
                            stride,
                        };
                        let (kind, components) = self.element_kind(*element)?;
                        (kind, components, Some(array))
                    }
                    Type::RuntimeArray { element } => {
                        let stride = self
                            .decorations
                            .get(&member)
                            .and_then(|d| d.array_stride)
                            .unwrap_or(0);
                        let (kind, components) = self.element_kind(*element)?;
                        (kind, components, Some(ArrayLayout { len: 0, stride }))
                    }
                    _ => {
                        let (kind, components) = self.element_kind(member)?;
                        (kind, components, None)
                    }
                };
                Ok(PushMember {
                    offset,
                    size,
                    kind,
                    components,
                    array,
                })
            })
            .collect()
    }

    /// Scalar type and scalar count of a scalar, vector or matrix; anything
    /// else (a nested array among them) is [`ScalarKind::Other`].
    fn element_kind(&self, id: u32) -> Result<(ScalarKind, u32)> {
        let scalar = |id| -> Result<ScalarKind> {
            Ok(match self.ty(id)? {
                Type::Float { width: 32 } => ScalarKind::F32,
                Type::Int {
                    width: 32,
                    signed: true,
                } => ScalarKind::I32,
                Type::Int {
                    width: 32,
                    signed: false,
                }
                | Type::Bool => ScalarKind::U32,
                _ => ScalarKind::Other,
            })
        };
        let (kind, components) = match self.ty(id)? {
            Type::Vector { component, count } => (scalar(*component)?, *count),
            Type::Matrix { column, count } => match self.ty(*column)? {
                Type::Vector {
                    component,
                    count: rows,
                } => (
                    scalar(*component)?,
                    count.checked_mul(*rows).ok_or_else(overflow)?,
                ),
                _ => (ScalarKind::Other, 0),
            },
            _ => (scalar(id)?, 1),
        };
        Ok(match kind {
            ScalarKind::Other => (ScalarKind::Other, 0),
            kind => (kind, components),
        })
    }

    fn ty(&self, id: u32) -> Result<&Type> {
        self.types.get(&id).ok_or(ReflectError::UndefinedId(id))
    }

    fn name(&self, id: u32) -> String {
        self.names.get(&id).cloned().unwrap_or_default()
    }

    fn pointee(&self, pointer: u32) -> Result<u32> {
        match self.ty(pointer)? {
            Type::Pointer { pointee } => Ok(*pointee),
            _ => Err(ReflectError::Unsupported(format!(
                "variable type %{pointer} is not a pointer"
            ))),
        }
    }

    /// Describes a variable if it is a descriptor; `None` for everything else.
    fn binding(&self, var: &Variable) -> Result<Option<ReflectedBinding>> {
        let resource_class = matches!(
            var.storage,
            storage::UNIFORM_CONSTANT | storage::UNIFORM | storage::STORAGE_BUFFER
        );
        if !resource_class {
            return Ok(None);
        }
        let decorations = self.decorations.get(&var.id);
        let (Some(set), Some(binding)) = (
            decorations.and_then(|d| d.set),
            decorations.and_then(|d| d.binding),
        ) else {
            return Ok(None);
        };
        let (count, base) = self.peel_arrays(self.pointee(var.ty)?)?;
        let (kind, image) = self.resource(base, var.storage)?;
        let storage_format = match (kind, image) {
            (DescriptorKind::StorageImage, Some(image)) => vk_format(image.format),
            _ => None,
        };
        Ok(Some(ReflectedBinding {
            set,
            binding,
            kind,
            count,
            name: self.name(var.id),
            storage_format,
            dim: image.map(|i| i.dim),
            arrayed: image.is_some_and(|i| i.arrayed),
        }))
    }

    /// Strips arrays of descriptors, returning the descriptor count and the
    /// element type.
    fn peel_arrays(&self, mut id: u32) -> Result<(u32, u32)> {
        let mut count = 1u32;
        for _ in 0..MAX_TYPE_DEPTH {
            match self.ty(id)? {
                Type::Array { element, length } => {
                    count = count
                        .checked_mul(self.constant_u32(*length)?)
                        .ok_or_else(overflow)?;
                    id = *element;
                }
                Type::RuntimeArray { element } => (count, id) = (0, *element),
                _ => return Ok((count, id)),
            }
        }
        Err(too_deep())
    }

    fn resource(
        &self,
        id: u32,
        storage_class: u32,
    ) -> Result<(DescriptorKind, Option<&ImageType>)> {
        match self.ty(id)? {
            Type::SampledImage { image } => match self.ty(*image)? {
                Type::Image(image) => Ok((
                    image_kind(image, DescriptorKind::CombinedImageSampler)?,
                    Some(image),
                )),
                _ => Err(ReflectError::Unsupported(format!(
                    "sampled image %{id} without an image type"
                ))),
            },
            Type::Image(image) => {
                let kind = match image.sampled {
                    1 => DescriptorKind::SampledImage,
                    2 => DescriptorKind::StorageImage,
                    other => {
                        return Err(ReflectError::Unsupported(format!(
                            "image %{id} with Sampled = {other}"
                        )))
                    }
                };
                Ok((image_kind(image, kind)?, Some(image)))
            }
            Type::Sampler => Ok((DescriptorKind::Sampler, None)),
            Type::Struct { .. } => Ok((self.buffer_kind(id, storage_class)?, None)),
            Type::Opaque(what) => Err(ReflectError::Unsupported(format!("{what} descriptors"))),
            _ => Err(ReflectError::Unsupported(format!(
                "descriptor of non-resource type %{id}"
            ))),
        }
    }

    fn buffer_kind(&self, block: u32, storage_class: u32) -> Result<DescriptorKind> {
        let decorations = self.decorations.get(&block);
        let has = |f: fn(&Decorations) -> bool| decorations.is_some_and(f);
        match storage_class {
            storage::STORAGE_BUFFER => Ok(DescriptorKind::StorageBuffer),
            storage::UNIFORM if has(|d| d.buffer_block) => Ok(DescriptorKind::StorageBuffer),
            storage::UNIFORM if has(|d| d.block) => Ok(DescriptorKind::UniformBuffer),
            _ => Err(ReflectError::Unsupported(format!(
                "struct %{block} used as a descriptor without Block"
            ))),
        }
    }

    /// Bytes from the start of a value of type `id` to the end of its last
    /// member, using the explicit layout decorations a block must carry.
    fn size_of(&self, id: u32, layout: MemberLayout, depth: u32) -> Result<u32> {
        if depth > MAX_TYPE_DEPTH {
            return Err(too_deep());
        }
        let size = |id| self.size_of(id, layout, depth + 1);
        let mul = |a: u32, b: u32| a.checked_mul(b).ok_or_else(overflow);
        match self.ty(id)? {
            Type::Bool => Ok(4),
            Type::Int { width, .. } | Type::Float { width } => Ok(width / 8),
            Type::Vector { component, count } => mul(size(*component)?, *count),
            Type::Matrix { column, count } => match layout.matrix_stride {
                Some(stride) if layout.row_major => mul(stride, self.vector_len(*column)?),
                Some(stride) => mul(stride, *count),
                None => mul(size(*column)?, *count),
            },
            Type::Array { element, length } => {
                let stride = match self.decorations.get(&id).and_then(|d| d.array_stride) {
                    Some(stride) => stride,
                    None => size(*element)?,
                };
                mul(stride, self.constant_u32(*length)?)
            }
            Type::RuntimeArray { .. } => Ok(0),
            Type::Struct { members } => self.struct_size(id, members, depth),
            // Physical storage buffer addresses (buffer_reference).
            Type::Pointer { .. } => Ok(8),
            _ => Err(ReflectError::Unsupported(format!(
                "type %{id} inside a block"
            ))),
        }
    }

    fn struct_size(&self, id: u32, members: &[u32], depth: u32) -> Result<u32> {
        members
            .iter()
            .zip(0u32..)
            .try_fold(0, |end, (&member, index)| {
                let layout = self.members.get(&(id, index)).copied().unwrap_or_default();
                let offset = layout.offset.ok_or_else(|| {
                    ReflectError::Unsupported(format!(
                        "member {index} of block %{id} has no Offset"
                    ))
                })?;
                let member_end = offset
                    .checked_add(self.size_of(member, layout, depth + 1)?)
                    .ok_or_else(overflow)?;
                Ok(end.max(member_end))
            })
    }

    fn vector_len(&self, id: u32) -> Result<u32> {
        match self.ty(id)? {
            Type::Vector { count, .. } => Ok(*count),
            _ => Err(ReflectError::Unsupported(format!(
                "matrix column %{id} is not a vector"
            ))),
        }
    }

    /// Value of an integer constant; spec constants count at their default.
    fn constant_u32(&self, id: u32) -> Result<u32> {
        match self.constants.get(&id) {
            Some(Constant::Scalar { value, .. }) => Ok(*value),
            Some(_) => Err(ReflectError::Unsupported(format!(
                "constant %{id} is not a scalar literal"
            ))),
            None => Err(ReflectError::UndefinedId(id)),
        }
    }

    /// The `WorkgroupSize` built-in overrides the execution mode, so it is
    /// consulted first.
    fn local_size(&self, entry: u32) -> Result<[u32; 3]> {
        let builtin = self
            .decorations
            .iter()
            .find(|(id, d)| d.workgroup_size && self.constants.contains_key(id));
        if let Some((&id, _)) = builtin {
            return match self.constants.get(&id) {
                Some(Constant::Composite(parts)) => match parts.as_slice() {
                    &[x, y, z] => self.constant_vec3([x, y, z]),
                    _ => Err(ReflectError::Unsupported(format!(
                        "WorkgroupSize %{id} is not a 3-vector"
                    ))),
                },
                _ => Err(ReflectError::Unsupported(format!(
                    "WorkgroupSize %{id} is not a composite"
                ))),
            };
        }
        match self.local_sizes.get(&entry) {
            Some(LocalSize::Literal(size)) => Ok(*size),
            Some(LocalSize::Ids(ids)) => self.constant_vec3(*ids),
            None => Err(ReflectError::NoLocalSize),
        }
    }

    fn constant_vec3(&self, ids: [u32; 3]) -> Result<[u32; 3]> {
        let [x, y, z] = ids;
        Ok([
            self.constant_u32(x)?,
            self.constant_u32(y)?,
            self.constant_u32(z)?,
        ])
    }

    fn spec_constants(&self) -> Result<Vec<SpecConstant>> {
        let mut out = Vec::new();
        for (&id, constant) in &self.constants {
            let Constant::Scalar {
                ty,
                value,
                spec: true,
            } = *constant
            else {
                continue;
            };
            let Some(spec_id) = self.decorations.get(&id).and_then(|d| d.spec_id) else {
                continue;
            };
            let default = match self.ty(ty)? {
                Type::Bool => SpecValue::Bool(value != 0),
                Type::Int {
                    width: 32,
                    signed: true,
                } => SpecValue::I32(value as i32),
                Type::Int {
                    width: 32,
                    signed: false,
                } => SpecValue::U32(value),
                Type::Float { width: 32 } => SpecValue::F32(f32::from_bits(value)),
                _ => {
                    return Err(ReflectError::Unsupported(format!(
                        "spec constant {spec_id} is not 32-bit"
                    )))
                }
            };
            out.push(SpecConstant {
                id: spec_id,
                name: self.name(id),
                default,
            });
        }
        // glslang gives `local_size_x_id` its own anonymous copy of the
        // constant, so one id can appear several times; report the declared one.
        out.sort_by(|a, b| {
            (a.id, a.name.is_empty(), &a.name).cmp(&(b.id, b.name.is_empty(), &b.name))
        });
        out.dedup_by_key(|c| c.id);
        Ok(out)
    }
}

fn entry_point(inst: &Inst) -> Result<EntryPoint> {
    let (name, name_words) = inst.string(2)?;
    Ok(EntryPoint {
        model: inst.word(0)?,
        id: inst.word(1)?,
        name,
        interface: inst.rest(2 + name_words).to_vec(),
    })
}

/// Parses a constant instruction; `None` for ones never needed as values.
fn constant(inst: &Inst) -> Result<Option<Constant>> {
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
fn parse_type(inst: &Inst) -> Result<Option<Type>> {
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
fn image_kind(image: &ImageType, kind: DescriptorKind) -> Result<DescriptorKind> {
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
fn merge_aliases(mut bindings: Vec<ReflectedBinding>) -> Result<Vec<ReflectedBinding>> {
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

fn overflow() -> ReflectError {
    ReflectError::Unsupported("size does not fit in 32 bits".into())
}

fn too_deep() -> ReflectError {
    ReflectError::Unsupported(format!("types nested deeper than {MAX_TYPE_DEPTH} levels"))
}

/// Maps a SPIR-V `ImageFormat` to the Vulkan format with the same layout.
fn vk_format(format: u32) -> Option<vk::Format> {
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

#[cfg(test)]
mod tests {
    use super::*;

    // Fixtures compiled with
    // `glslc --target-env=vulkan1.3 -fshader-stage=compute` (LEGACY with
    // `--target-env=vulkan1.0`, to get SPIR-V 1.0 and `BufferBlock`).
    //
    // images.comp:
    //     layout(local_size_x = 8, local_size_y = 4) in;
    //     layout(set = 0, binding = 0) uniform sampler2D color;
    //     layout(set = 0, binding = 1, r32f) uniform image2D depth;
    //     layout(set = 0, binding = 2, r8) uniform writeonly image2D ao;
    //     layout(set = 0, binding = 3) uniform sampler2DArray layers;
    //     (main reads color, depth and layers, writes ao)
    //
    // buffers.comp:
    //     layout(constant_id = 3) const int TILE = 12;
    //     layout(local_size_x_id = 3, local_size_x = 12, local_size_y = 2) in;
    //     layout(std430, set = 1, binding = 0) buffer Samples { float samples[]; };
    //     layout(std140, set = 1, binding = 1) uniform Params { vec4 scale; } params;
    //     layout(push_constant) uniform Push {
    //         float radius; vec2 texel; mat4 proj; int taps[4];
    //     } pc;
    //     (main reads every member and TILE, writes samples)
    //
    // legacy.comp:
    //     layout(local_size_x = 64) in;
    //     layout(set = 0, binding = 0) uniform texture2D tex[4];
    //     layout(set = 0, binding = 1) uniform sampler samp;
    //     layout(std430, set = 0, binding = 2) buffer Out { float result[]; } out_buf;
    //     (main samples tex[1] with samp into out_buf)
    /// `images.comp` above, 436 words.
    const IMAGES: &[u32] = &[
        0x07230203, 0x00010600, 0x000d000b, 0x00000043, 0x00000000, 0x00020011, 0x00000001,
        0x00020011, 0x00000031, 0x0006000b, 0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e,
        0x00000000, 0x0003000e, 0x00000000, 0x00000001, 0x000a000f, 0x00000005, 0x00000004,
        0x6e69616d, 0x00000000, 0x00000010, 0x0000001a, 0x00000024, 0x0000002f, 0x0000003d,
        0x0006014b, 0x00000004, 0x00000026, 0x00000007, 0x00000008, 0x00000009, 0x00030003,
        0x00000002, 0x000001cc, 0x000a0004, 0x475f4c47, 0x4c474f4f, 0x70635f45, 0x74735f70,
        0x5f656c79, 0x656e696c, 0x7269645f, 0x69746365, 0x00006576, 0x00080004, 0x475f4c47,
        0x4c474f4f, 0x6e695f45, 0x64756c63, 0x69645f65, 0x74636572, 0x00657669, 0x00040005,
        0x00000004, 0x6e69616d, 0x00000000, 0x00030005, 0x0000000d, 0x00000070, 0x00080005,
        0x00000010, 0x475f6c67, 0x61626f6c, 0x766e496c, 0x7461636f, 0x496e6f69, 0x00000044,
        0x00030005, 0x00000017, 0x00000064, 0x00040005, 0x0000001a, 0x74706564, 0x00000068,
        0x00040005, 0x00000024, 0x6f6c6f63, 0x00000072, 0x00040005, 0x0000002f, 0x6579616c,
        0x00007372, 0x00030005, 0x0000003d, 0x00006f61, 0x00040047, 0x00000010, 0x0000000b,
        0x0000001c, 0x00040047, 0x0000001a, 0x00000022, 0x00000000, 0x00040047, 0x0000001a,
        0x00000021, 0x00000001, 0x00040047, 0x00000024, 0x00000022, 0x00000000, 0x00040047,
        0x00000024, 0x00000021, 0x00000000, 0x00040047, 0x0000002f, 0x00000022, 0x00000000,
        0x00040047, 0x0000002f, 0x00000021, 0x00000003, 0x00040047, 0x0000003d, 0x00000022,
        0x00000000, 0x00040047, 0x0000003d, 0x00000021, 0x00000002, 0x00030047, 0x0000003d,
        0x00000019, 0x00020013, 0x00000002, 0x00030021, 0x00000003, 0x00000002, 0x00040015,
        0x00000006, 0x00000020, 0x00000000, 0x0004002b, 0x00000006, 0x00000007, 0x00000008,
        0x0004002b, 0x00000006, 0x00000008, 0x00000004, 0x0004002b, 0x00000006, 0x00000009,
        0x00000001, 0x00040015, 0x0000000a, 0x00000020, 0x00000001, 0x00040017, 0x0000000b,
        0x0000000a, 0x00000002, 0x00040020, 0x0000000c, 0x00000007, 0x0000000b, 0x00040017,
        0x0000000e, 0x00000006, 0x00000003, 0x00040020, 0x0000000f, 0x00000001, 0x0000000e,
        0x0004003b, 0x0000000f, 0x00000010, 0x00000001, 0x00040017, 0x00000011, 0x00000006,
        0x00000002, 0x00030016, 0x00000015, 0x00000020, 0x00040020, 0x00000016, 0x00000007,
        0x00000015, 0x00090019, 0x00000018, 0x00000015, 0x00000001, 0x00000000, 0x00000000,
        0x00000000, 0x00000002, 0x00000003, 0x00040020, 0x00000019, 0x00000000, 0x00000018,
        0x0004003b, 0x00000019, 0x0000001a, 0x00000000, 0x00040017, 0x0000001d, 0x00000015,
        0x00000004, 0x0004002b, 0x00000006, 0x0000001f, 0x00000000, 0x00090019, 0x00000021,
        0x00000015, 0x00000001, 0x00000000, 0x00000000, 0x00000000, 0x00000001, 0x00000000,
        0x0003001b, 0x00000022, 0x00000021, 0x00040020, 0x00000023, 0x00000000, 0x00000022,
        0x0004003b, 0x00000023, 0x00000024, 0x00000000, 0x0004002b, 0x0000000a, 0x00000027,
        0x00000000, 0x00090019, 0x0000002c, 0x00000015, 0x00000001, 0x00000000, 0x00000001,
        0x00000000, 0x00000001, 0x00000000, 0x0003001b, 0x0000002d, 0x0000002c, 0x00040020,
        0x0000002e, 0x00000000, 0x0000002d, 0x0004003b, 0x0000002e, 0x0000002f, 0x00000000,
        0x0004002b, 0x0000000a, 0x00000032, 0x00000001, 0x00040017, 0x00000033, 0x0000000a,
        0x00000003, 0x00090019, 0x0000003b, 0x00000015, 0x00000001, 0x00000000, 0x00000000,
        0x00000000, 0x00000002, 0x0000000f, 0x00040020, 0x0000003c, 0x00000000, 0x0000003b,
        0x0004003b, 0x0000003c, 0x0000003d, 0x00000000, 0x0006002c, 0x0000000e, 0x00000042,
        0x00000007, 0x00000008, 0x00000009, 0x00050036, 0x00000002, 0x00000004, 0x00000000,
        0x00000003, 0x000200f8, 0x00000005, 0x0004003b, 0x0000000c, 0x0000000d, 0x00000007,
        0x0004003b, 0x00000016, 0x00000017, 0x00000007, 0x0004003d, 0x0000000e, 0x00000012,
        0x00000010, 0x0007004f, 0x00000011, 0x00000013, 0x00000012, 0x00000012, 0x00000000,
        0x00000001, 0x0004007c, 0x0000000b, 0x00000014, 0x00000013, 0x0003003e, 0x0000000d,
        0x00000014, 0x0004003d, 0x00000018, 0x0000001b, 0x0000001a, 0x0004003d, 0x0000000b,
        0x0000001c, 0x0000000d, 0x00050062, 0x0000001d, 0x0000001e, 0x0000001b, 0x0000001c,
        0x00050051, 0x00000015, 0x00000020, 0x0000001e, 0x00000000, 0x0004003d, 0x00000022,
        0x00000025, 0x00000024, 0x0004003d, 0x0000000b, 0x00000026, 0x0000000d, 0x00040064,
        0x00000021, 0x00000028, 0x00000025, 0x0007005f, 0x0000001d, 0x00000029, 0x00000028,
        0x00000026, 0x00000002, 0x00000027, 0x00050051, 0x00000015, 0x0000002a, 0x00000029,
        0x00000000, 0x00050081, 0x00000015, 0x0000002b, 0x00000020, 0x0000002a, 0x0004003d,
        0x0000002d, 0x00000030, 0x0000002f, 0x0004003d, 0x0000000b, 0x00000031, 0x0000000d,
        0x00050051, 0x0000000a, 0x00000034, 0x00000031, 0x00000000, 0x00050051, 0x0000000a,
        0x00000035, 0x00000031, 0x00000001, 0x00060050, 0x00000033, 0x00000036, 0x00000034,
        0x00000035, 0x00000032, 0x00040064, 0x0000002c, 0x00000037, 0x00000030, 0x0007005f,
        0x0000001d, 0x00000038, 0x00000037, 0x00000036, 0x00000002, 0x00000027, 0x00050051,
        0x00000015, 0x00000039, 0x00000038, 0x00000000, 0x00050081, 0x00000015, 0x0000003a,
        0x0000002b, 0x00000039, 0x0003003e, 0x00000017, 0x0000003a, 0x0004003d, 0x0000003b,
        0x0000003e, 0x0000003d, 0x0004003d, 0x0000000b, 0x0000003f, 0x0000000d, 0x0004003d,
        0x00000015, 0x00000040, 0x00000017, 0x00070050, 0x0000001d, 0x00000041, 0x00000040,
        0x00000040, 0x00000040, 0x00000040, 0x00040063, 0x0000003e, 0x0000003f, 0x00000041,
        0x000100fd, 0x00010038,
    ];
    /// `buffers.comp` above, 502 words.
    const BUFFERS: &[u32] = &[
        0x07230203, 0x00010600, 0x000d000b, 0x00000045, 0x00000000, 0x00020011, 0x00000001,
        0x0006000b, 0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e, 0x00000000, 0x0003000e,
        0x00000000, 0x00000001, 0x0009000f, 0x00000005, 0x00000004, 0x6e69616d, 0x00000000,
        0x0000000e, 0x00000017, 0x00000022, 0x00000039, 0x0006014b, 0x00000004, 0x00000026,
        0x00000007, 0x00000008, 0x00000009, 0x00030003, 0x00000002, 0x000001cc, 0x000a0004,
        0x475f4c47, 0x4c474f4f, 0x70635f45, 0x74735f70, 0x5f656c79, 0x656e696c, 0x7269645f,
        0x69746365, 0x00006576, 0x00080004, 0x475f4c47, 0x4c474f4f, 0x6e695f45, 0x64756c63,
        0x69645f65, 0x74636572, 0x00657669, 0x00040005, 0x00000004, 0x6e69616d, 0x00000000,
        0x00030005, 0x0000000b, 0x00000069, 0x00080005, 0x0000000e, 0x475f6c67, 0x61626f6c,
        0x766e496c, 0x7461636f, 0x496e6f69, 0x00000044, 0x00040005, 0x00000015, 0x706d6153,
        0x0073656c, 0x00050006, 0x00000015, 0x00000000, 0x706d6173, 0x0073656c, 0x00030005,
        0x00000017, 0x00000000, 0x00040005, 0x00000020, 0x68737550, 0x00000000, 0x00050006,
        0x00000020, 0x00000000, 0x69646172, 0x00007375, 0x00050006, 0x00000020, 0x00000001,
        0x65786574, 0x0000006c, 0x00050006, 0x00000020, 0x00000002, 0x6a6f7270, 0x00000000,
        0x00050006, 0x00000020, 0x00000003, 0x73706174, 0x00000000, 0x00030005, 0x00000022,
        0x00006370, 0x00040005, 0x00000037, 0x61726150, 0x0000736d, 0x00050006, 0x00000037,
        0x00000000, 0x6c616373, 0x00000065, 0x00040005, 0x00000039, 0x61726170, 0x0000736d,
        0x00040005, 0x0000003d, 0x454c4954, 0x00000000, 0x00040047, 0x00000007, 0x00000001,
        0x00000003, 0x00040047, 0x0000000e, 0x0000000b, 0x0000001c, 0x00040047, 0x00000014,
        0x00000006, 0x00000004, 0x00050048, 0x00000015, 0x00000000, 0x00000023, 0x00000000,
        0x00030047, 0x00000015, 0x00000002, 0x00040047, 0x00000017, 0x00000022, 0x00000001,
        0x00040047, 0x00000017, 0x00000021, 0x00000000, 0x00040047, 0x0000001f, 0x00000006,
        0x00000004, 0x00050048, 0x00000020, 0x00000000, 0x00000023, 0x00000000, 0x00050048,
        0x00000020, 0x00000001, 0x00000023, 0x00000008, 0x00040048, 0x00000020, 0x00000002,
        0x00000005, 0x00050048, 0x00000020, 0x00000002, 0x00000023, 0x00000010, 0x00050048,
        0x00000020, 0x00000002, 0x00000007, 0x00000010, 0x00050048, 0x00000020, 0x00000003,
        0x00000023, 0x00000050, 0x00030047, 0x00000020, 0x00000002, 0x00050048, 0x00000037,
        0x00000000, 0x00000023, 0x00000000, 0x00030047, 0x00000037, 0x00000002, 0x00040047,
        0x00000039, 0x00000022, 0x00000001, 0x00040047, 0x00000039, 0x00000021, 0x00000001,
        0x00040047, 0x0000003d, 0x00000001, 0x00000003, 0x00040047, 0x00000043, 0x00000001,
        0x00000003, 0x00020013, 0x00000002, 0x00030021, 0x00000003, 0x00000002, 0x00040015,
        0x00000006, 0x00000020, 0x00000000, 0x00040032, 0x00000006, 0x00000007, 0x0000000c,
        0x0004002b, 0x00000006, 0x00000008, 0x00000002, 0x0004002b, 0x00000006, 0x00000009,
        0x00000001, 0x00040020, 0x0000000a, 0x00000007, 0x00000006, 0x00040017, 0x0000000c,
        0x00000006, 0x00000003, 0x00040020, 0x0000000d, 0x00000001, 0x0000000c, 0x0004003b,
        0x0000000d, 0x0000000e, 0x00000001, 0x0004002b, 0x00000006, 0x0000000f, 0x00000000,
        0x00040020, 0x00000010, 0x00000001, 0x00000006, 0x00030016, 0x00000013, 0x00000020,
        0x0003001d, 0x00000014, 0x00000013, 0x0003001e, 0x00000015, 0x00000014, 0x00040020,
        0x00000016, 0x0000000c, 0x00000015, 0x0004003b, 0x00000016, 0x00000017, 0x0000000c,
        0x00040015, 0x00000018, 0x00000020, 0x00000001, 0x0004002b, 0x00000018, 0x00000019,
        0x00000000, 0x00040017, 0x0000001b, 0x00000013, 0x00000002, 0x00040017, 0x0000001c,
        0x00000013, 0x00000004, 0x00040018, 0x0000001d, 0x0000001c, 0x00000004, 0x0004002b,
        0x00000006, 0x0000001e, 0x00000004, 0x0004001c, 0x0000001f, 0x00000018, 0x0000001e,
        0x0006001e, 0x00000020, 0x00000013, 0x0000001b, 0x0000001d, 0x0000001f, 0x00040020,
        0x00000021, 0x00000009, 0x00000020, 0x0004003b, 0x00000021, 0x00000022, 0x00000009,
        0x00040020, 0x00000023, 0x00000009, 0x00000013, 0x0004002b, 0x00000018, 0x00000026,
        0x00000001, 0x0004002b, 0x00000018, 0x0000002a, 0x00000002, 0x0004002b, 0x00000018,
        0x0000002e, 0x00000003, 0x0004002b, 0x00000006, 0x00000030, 0x00000003, 0x00040020,
        0x00000032, 0x00000009, 0x00000018, 0x0003001e, 0x00000037, 0x0000001c, 0x00040020,
        0x00000038, 0x00000002, 0x00000037, 0x0004003b, 0x00000038, 0x00000039, 0x00000002,
        0x00040020, 0x0000003a, 0x00000002, 0x00000013, 0x00040032, 0x00000018, 0x0000003d,
        0x0000000c, 0x00040020, 0x00000041, 0x0000000c, 0x00000013, 0x00040032, 0x00000006,
        0x00000043, 0x0000000c, 0x00060033, 0x0000000c, 0x00000044, 0x00000043, 0x00000008,
        0x00000009, 0x00050036, 0x00000002, 0x00000004, 0x00000000, 0x00000003, 0x000200f8,
        0x00000005, 0x0004003b, 0x0000000a, 0x0000000b, 0x00000007, 0x00050041, 0x00000010,
        0x00000011, 0x0000000e, 0x0000000f, 0x0004003d, 0x00000006, 0x00000012, 0x00000011,
        0x0003003e, 0x0000000b, 0x00000012, 0x0004003d, 0x00000006, 0x0000001a, 0x0000000b,
        0x00050041, 0x00000023, 0x00000024, 0x00000022, 0x00000019, 0x0004003d, 0x00000013,
        0x00000025, 0x00000024, 0x00060041, 0x00000023, 0x00000027, 0x00000022, 0x00000026,
        0x0000000f, 0x0004003d, 0x00000013, 0x00000028, 0x00000027, 0x00050081, 0x00000013,
        0x00000029, 0x00000025, 0x00000028, 0x00070041, 0x00000023, 0x0000002b, 0x00000022,
        0x0000002a, 0x00000019, 0x0000000f, 0x0004003d, 0x00000013, 0x0000002c, 0x0000002b,
        0x00050081, 0x00000013, 0x0000002d, 0x00000029, 0x0000002c, 0x0004003d, 0x00000006,
        0x0000002f, 0x0000000b, 0x000500c7, 0x00000006, 0x00000031, 0x0000002f, 0x00000030,
        0x00060041, 0x00000032, 0x00000033, 0x00000022, 0x0000002e, 0x00000031, 0x0004003d,
        0x00000018, 0x00000034, 0x00000033, 0x0004006f, 0x00000013, 0x00000035, 0x00000034,
        0x00050081, 0x00000013, 0x00000036, 0x0000002d, 0x00000035, 0x00060041, 0x0000003a,
        0x0000003b, 0x00000039, 0x00000019, 0x0000000f, 0x0004003d, 0x00000013, 0x0000003c,
        0x0000003b, 0x0004006f, 0x00000013, 0x0000003e, 0x0000003d, 0x00050085, 0x00000013,
        0x0000003f, 0x0000003c, 0x0000003e, 0x00050081, 0x00000013, 0x00000040, 0x00000036,
        0x0000003f, 0x00060041, 0x00000041, 0x00000042, 0x00000017, 0x00000019, 0x0000001a,
        0x0003003e, 0x00000042, 0x00000040, 0x000100fd, 0x00010038,
    ];
    /// `legacy.comp` above, 311 words.
    const LEGACY: &[u32] = &[
        0x07230203, 0x00010000, 0x000d000b, 0x0000002e, 0x00000000, 0x00020011, 0x00000001,
        0x0006000b, 0x00000001, 0x4c534c47, 0x6474732e, 0x3035342e, 0x00000000, 0x0003000e,
        0x00000000, 0x00000001, 0x0006000f, 0x00000005, 0x00000004, 0x6e69616d, 0x00000000,
        0x0000000f, 0x00060010, 0x00000004, 0x00000011, 0x00000040, 0x00000001, 0x00000001,
        0x00030003, 0x00000002, 0x000001cc, 0x000a0004, 0x475f4c47, 0x4c474f4f, 0x70635f45,
        0x74735f70, 0x5f656c79, 0x656e696c, 0x7269645f, 0x69746365, 0x00006576, 0x00080004,
        0x475f4c47, 0x4c474f4f, 0x6e695f45, 0x64756c63, 0x69645f65, 0x74636572, 0x00657669,
        0x00040005, 0x00000004, 0x6e69616d, 0x00000000, 0x00030005, 0x00000008, 0x0074754f,
        0x00050006, 0x00000008, 0x00000000, 0x75736572, 0x0000746c, 0x00040005, 0x0000000a,
        0x5f74756f, 0x00667562, 0x00080005, 0x0000000f, 0x4c5f6c67, 0x6c61636f, 0x6f766e49,
        0x69746163, 0x6e496e6f, 0x00786564, 0x00030005, 0x00000015, 0x00786574, 0x00040005,
        0x0000001c, 0x706d6173, 0x00000000, 0x00040047, 0x00000007, 0x00000006, 0x00000004,
        0x00050048, 0x00000008, 0x00000000, 0x00000023, 0x00000000, 0x00030047, 0x00000008,
        0x00000003, 0x00040047, 0x0000000a, 0x00000022, 0x00000000, 0x00040047, 0x0000000a,
        0x00000021, 0x00000002, 0x00040047, 0x0000000f, 0x0000000b, 0x0000001d, 0x00040047,
        0x00000015, 0x00000022, 0x00000000, 0x00040047, 0x00000015, 0x00000021, 0x00000000,
        0x00040047, 0x0000001c, 0x00000022, 0x00000000, 0x00040047, 0x0000001c, 0x00000021,
        0x00000001, 0x00040047, 0x0000002d, 0x0000000b, 0x00000019, 0x00020013, 0x00000002,
        0x00030021, 0x00000003, 0x00000002, 0x00030016, 0x00000006, 0x00000020, 0x0003001d,
        0x00000007, 0x00000006, 0x0003001e, 0x00000008, 0x00000007, 0x00040020, 0x00000009,
        0x00000002, 0x00000008, 0x0004003b, 0x00000009, 0x0000000a, 0x00000002, 0x00040015,
        0x0000000b, 0x00000020, 0x00000001, 0x0004002b, 0x0000000b, 0x0000000c, 0x00000000,
        0x00040015, 0x0000000d, 0x00000020, 0x00000000, 0x00040020, 0x0000000e, 0x00000001,
        0x0000000d, 0x0004003b, 0x0000000e, 0x0000000f, 0x00000001, 0x00090019, 0x00000011,
        0x00000006, 0x00000001, 0x00000000, 0x00000000, 0x00000000, 0x00000001, 0x00000000,
        0x0004002b, 0x0000000d, 0x00000012, 0x00000004, 0x0004001c, 0x00000013, 0x00000011,
        0x00000012, 0x00040020, 0x00000014, 0x00000000, 0x00000013, 0x0004003b, 0x00000014,
        0x00000015, 0x00000000, 0x0004002b, 0x0000000b, 0x00000016, 0x00000001, 0x00040020,
        0x00000017, 0x00000000, 0x00000011, 0x0002001a, 0x0000001a, 0x00040020, 0x0000001b,
        0x00000000, 0x0000001a, 0x0004003b, 0x0000001b, 0x0000001c, 0x00000000, 0x0003001b,
        0x0000001e, 0x00000011, 0x00040017, 0x00000020, 0x00000006, 0x00000002, 0x0004002b,
        0x00000006, 0x00000021, 0x3f000000, 0x0005002c, 0x00000020, 0x00000022, 0x00000021,
        0x00000021, 0x00040017, 0x00000023, 0x00000006, 0x00000004, 0x0004002b, 0x00000006,
        0x00000024, 0x00000000, 0x0004002b, 0x0000000d, 0x00000026, 0x00000000, 0x00040020,
        0x00000028, 0x00000002, 0x00000006, 0x00040017, 0x0000002a, 0x0000000d, 0x00000003,
        0x0004002b, 0x0000000d, 0x0000002b, 0x00000040, 0x0004002b, 0x0000000d, 0x0000002c,
        0x00000001, 0x0006002c, 0x0000002a, 0x0000002d, 0x0000002b, 0x0000002c, 0x0000002c,
        0x00050036, 0x00000002, 0x00000004, 0x00000000, 0x00000003, 0x000200f8, 0x00000005,
        0x0004003d, 0x0000000d, 0x00000010, 0x0000000f, 0x00050041, 0x00000017, 0x00000018,
        0x00000015, 0x00000016, 0x0004003d, 0x00000011, 0x00000019, 0x00000018, 0x0004003d,
        0x0000001a, 0x0000001d, 0x0000001c, 0x00050056, 0x0000001e, 0x0000001f, 0x00000019,
        0x0000001d, 0x00070058, 0x00000023, 0x00000025, 0x0000001f, 0x00000022, 0x00000002,
        0x00000024, 0x00050051, 0x00000006, 0x00000027, 0x00000025, 0x00000000, 0x00060041,
        0x00000028, 0x00000029, 0x0000000a, 0x0000000c, 0x00000010, 0x0003003e, 0x00000029,
        0x00000027, 0x000100fd, 0x00010038,
    ];

    fn bytes(words: &[u32]) -> Vec<u8> {
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    fn binding(r: &Reflection, set: u32, binding: u32) -> &ReflectedBinding {
        r.bindings
            .iter()
            .find(|b| (b.set, b.binding) == (set, binding))
            .expect("binding present")
    }

    #[test]
    fn images() {
        let r = reflect(&bytes(IMAGES)).unwrap();
        assert_eq!(r.entry_point, "main");
        assert_eq!(r.local_size, [8, 4, 1]);
        assert_eq!(r.push_constant_size, 0);
        assert!(r.spec_constants.is_empty());
        let sets: Vec<_> = r.bindings.iter().map(|b| (b.set, b.binding)).collect();
        assert_eq!(sets, [(0, 0), (0, 1), (0, 2), (0, 3)]);

        let color = binding(&r, 0, 0);
        assert_eq!(color.kind, DescriptorKind::CombinedImageSampler);
        assert_eq!((color.name.as_str(), color.count), ("color", 1));
        assert_eq!(
            (color.dim, color.arrayed, color.storage_format),
            (Some(1), false, None)
        );

        let depth = binding(&r, 0, 1);
        assert_eq!(depth.kind, DescriptorKind::StorageImage);
        assert_eq!(depth.storage_format, Some(vk::Format::R32_SFLOAT));
        assert_eq!(depth.name, "depth");

        let ao = binding(&r, 0, 2);
        assert_eq!(ao.kind.vk_type(), vk::DescriptorType::STORAGE_IMAGE);
        assert_eq!(ao.storage_format, Some(vk::Format::R8_UNORM));

        let layers = binding(&r, 0, 3);
        assert_eq!(layers.kind, DescriptorKind::CombinedImageSampler);
        assert_eq!((layers.dim, layers.arrayed), (Some(1), true));
    }

    #[test]
    fn buffers_push_constants_and_spec_constants() {
        let r = reflect(&bytes(BUFFERS)).unwrap();
        assert_eq!(
            r.local_size,
            [12, 2, 1],
            "LocalSizeId resolves to the spec default"
        );
        let samples = binding(&r, 1, 0);
        assert_eq!(samples.kind, DescriptorKind::StorageBuffer);
        assert_eq!((samples.dim, samples.count), (None, 1));
        let params = binding(&r, 1, 1);
        assert_eq!(params.kind.vk_type(), vk::DescriptorType::UNIFORM_BUFFER);
        assert_eq!(params.name, "params");
        // float @0, vec2 @8, mat4 @16 (64 bytes), int[4] @80 (stride 4).
        assert_eq!(r.push_constant_size, 96);
        let tile = SpecConstant {
            id: 3,
            name: "TILE".into(),
            default: SpecValue::I32(12),
        };
        assert_eq!(r.spec_constants, [tile]);
    }

    #[test]
    fn push_constant_members_carry_offsets_sizes_and_types() {
        let r = reflect(&bytes(BUFFERS)).unwrap();
        let member = |offset, size, kind, components, array| PushMember {
            offset,
            size,
            kind,
            components,
            array,
        };
        let taps = ArrayLayout { len: 4, stride: 4 };
        assert_eq!(
            r.push_constants,
            [
                member(0, 4, ScalarKind::F32, 1, None),
                member(8, 8, ScalarKind::F32, 2, None),
                member(16, 64, ScalarKind::F32, 16, None),
                member(80, 16, ScalarKind::I32, 1, Some(taps)),
            ]
        );
        let end = r.push_constants.last().map(|m| m.offset + m.size);
        assert_eq!(end, Some(r.push_constant_size));
        assert!(reflect(&bytes(IMAGES)).unwrap().push_constants.is_empty());
    }

    /// A push block `{ uint; ivec3; mat2; float; Inner }` declared for
    /// `entry`, members listed out of offset order, `Inner` a struct.
    fn push_block(entry: (u16, &[u32])) -> Vec<u8> {
        let offset = |index, at| [20, index, decoration::OFFSET, at];
        module(&[
            entry,
            (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 1, 1, 1]),
            (op::MEMBER_DECORATE, &offset(0, 0)),
            (op::MEMBER_DECORATE, &offset(1, 16)),
            (op::MEMBER_DECORATE, &offset(2, 32)),
            (op::MEMBER_DECORATE, &[20, 2, decoration::MATRIX_STRIDE, 8]),
            (op::MEMBER_DECORATE, &offset(3, 48)),
            (op::MEMBER_DECORATE, &offset(4, 64)),
            (op::MEMBER_DECORATE, &[19, 0, decoration::OFFSET, 0]),
            (op::TYPE_FLOAT, &[10, 32]),
            (op::TYPE_INT, &[11, 32, 0]),
            (op::TYPE_INT, &[12, 32, 1]),
            (op::TYPE_VECTOR, &[13, 12, 3]),
            (op::TYPE_VECTOR, &[14, 10, 2]),
            (op::TYPE_MATRIX, &[15, 14, 2]),
            (op::TYPE_STRUCT, &[19, 10]),
            (op::TYPE_STRUCT, &[20, 11, 13, 15, 10, 19]),
            (op::TYPE_POINTER, &[21, storage::PUSH_CONSTANT, 20]),
            (op::VARIABLE, &[21, 22, storage::PUSH_CONSTANT]),
        ])
    }

    #[test]
    fn push_members_of_integer_vector_matrix_and_struct_types() {
        let r = reflect(&push_block((op::ENTRY_POINT, &[5, 1, MAIN, 0]))).unwrap();
        let kinds: Vec<_> = r
            .push_constants
            .iter()
            .map(|m| (m.offset, m.size, m.kind, m.components))
            .collect();
        assert_eq!(
            kinds,
            [
                (0, 4, ScalarKind::U32, 1),
                (16, 12, ScalarKind::I32, 3),
                (32, 16, ScalarKind::F32, 4),
                (48, 4, ScalarKind::F32, 1),
                (64, 4, ScalarKind::Other, 0),
            ]
        );
        assert!(r.push_constants.iter().all(|m| m.array.is_none()));
        assert_eq!(r.push_constant_size, 68);
    }

    #[test]
    fn graphics_stages_reflect_only_with_reflect_any_stage() {
        const VERTEX: u32 = 0;
        let vertex = push_block((op::ENTRY_POINT, &[VERTEX, 1, MAIN, 0]));
        assert_eq!(reflect(&vertex), Err(ReflectError::NoComputeEntryPoint));
        let r = reflect_any_stage(&vertex).unwrap();
        assert_eq!((r.entry_point.as_str(), r.local_size), ("main", [0; 3]));
        assert_eq!((r.push_constant_size, r.push_constants.len()), (68, 5));
        // A compute module reflects the same either way.
        let compute = bytes(BUFFERS);
        assert_eq!(reflect_any_stage(&compute), reflect(&compute));
        assert_eq!(
            reflect_any_stage(&module(&[])),
            Err(ReflectError::NoComputeEntryPoint)
        );
    }

    #[test]
    fn spirv_1_0_buffer_block_arrays_and_workgroup_size() {
        let r = reflect(&bytes(LEGACY)).unwrap();
        assert_eq!(r.local_size, [64, 1, 1]);
        let tex = binding(&r, 0, 0);
        assert_eq!(
            (tex.kind, tex.count, tex.dim),
            (DescriptorKind::SampledImage, 4, Some(1))
        );
        assert_eq!(binding(&r, 0, 1).kind, DescriptorKind::Sampler);
        let out = binding(&r, 0, 2);
        assert_eq!(
            (out.kind, out.name.as_str()),
            (DescriptorKind::StorageBuffer, "out_buf")
        );
    }

    #[test]
    fn big_endian_binary_reflects_the_same() {
        let swapped: Vec<u8> = IMAGES.iter().flat_map(|w| w.to_be_bytes()).collect();
        assert_eq!(reflect(&swapped), reflect(&bytes(IMAGES)));
    }

    #[test]
    fn rejects_non_spirv() {
        assert_eq!(reflect(&[]), Err(ReflectError::NotSpirv));
        assert_eq!(reflect(&[0; 20]), Err(ReflectError::NotSpirv));
        assert_eq!(reflect(&[1, 2, 3]), Err(ReflectError::NotWordAligned(3)));
        let header = |version| bytes(&[MAGIC, version, 0, 1, 0]);
        assert_eq!(
            reflect(&header(0x0001_0000)),
            Err(ReflectError::NoComputeEntryPoint)
        );
        let v2 = Err(ReflectError::UnsupportedVersion { major: 2, minor: 0 });
        assert_eq!(reflect(&header(0x0002_0000)), v2);
        assert_eq!(
            reflect(&bytes(&[MAGIC, 0x0001_0000])),
            Err(ReflectError::Truncated { offset: 2 })
        );
    }

    /// Assembles a SPIR-V 1.0 module from `(opcode, operands)` pairs.
    fn module(instructions: &[(u16, &[u32])]) -> Vec<u8> {
        let mut words = vec![MAGIC, 0x0001_0000, 0, 100, 0];
        for (opcode, operands) in instructions {
            words.push(((operands.len() as u32 + 1) << 16) | u32::from(*opcode));
            words.extend_from_slice(operands);
        }
        bytes(&words)
    }

    /// `main` as a literal string operand.
    const MAIN: u32 = u32::from_le_bytes(*b"main");

    #[test]
    fn literal_local_size_and_bad_word_counts() {
        let entry: (u16, &[u32]) = (op::ENTRY_POINT, &[5, 1, MAIN, 0]);
        let size: (u16, &[u32]) = (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 16, 16, 1]);
        assert_eq!(
            reflect(&module(&[entry, size])).unwrap().local_size,
            [16, 16, 1]
        );
        assert_eq!(reflect(&module(&[entry])), Err(ReflectError::NoLocalSize));

        let mut zero = module(&[entry]);
        zero.extend_from_slice(&0u32.to_le_bytes());
        assert_eq!(
            reflect(&zero),
            Err(ReflectError::Malformed {
                offset: 10,
                opcode: 0
            })
        );
        let mut huge = module(&[entry]);
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(reflect(&huge), Err(ReflectError::Truncated { offset: 10 }));
    }

    #[test]
    fn self_referential_block_is_an_error_not_a_stack_overflow() {
        let r = reflect(&module(&[
            (op::ENTRY_POINT, &[5, 1, MAIN, 0]),
            (op::EXECUTION_MODE, &[1, MODE_LOCAL_SIZE, 1, 1, 1]),
            (op::MEMBER_DECORATE, &[2, 0, decoration::OFFSET, 0]),
            (op::TYPE_STRUCT, &[2, 2]),
            (op::TYPE_POINTER, &[3, storage::PUSH_CONSTANT, 2]),
            (op::VARIABLE, &[3, 4, storage::PUSH_CONSTANT]),
        ]));
        assert_eq!(r, Err(too_deep()));
    }

    #[test]
    fn every_truncation_is_handled() {
        for fixture in [IMAGES, BUFFERS, LEGACY] {
            let full = bytes(fixture);
            for len in 0..full.len() {
                let _ = reflect(&full[..len]);
            }
        }
    }

    #[test]
    fn random_corruption_never_panics() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for fixture in [IMAGES, BUFFERS, LEGACY] {
            let original = bytes(fixture);
            for _ in 0..3000 {
                let mut corrupt = original.clone();
                for _ in 0..1 + next() % 4 {
                    let at = (next() % corrupt.len() as u64) as usize;
                    corrupt[at] ^= 1 << (next() % 8);
                }
                // Whole-word garbage reaches ids, counts and word counts that
                // single bit flips rarely do.
                let word = (next() % fixture.len() as u64) as usize * 4;
                corrupt[word..word + 4].copy_from_slice(&(next() as u32).to_le_bytes());
                let _ = reflect(&corrupt);
            }
        }
    }
}
