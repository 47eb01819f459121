//! Walking a module's instructions into the tables reflection reads, and
//! reading bindings, push constants, workgroup size and specialization
//! constants out of them.

use super::*;

impl Module {
    pub(super) fn record(&mut self, inst: &Inst) -> Result<()> {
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

    pub(super) fn execution_mode(&mut self, inst: &Inst) -> Result<()> {
        let vec3 = || Ok::<_, ReflectError>([inst.word(2)?, inst.word(3)?, inst.word(4)?]);
        let size = match inst.word(1)? {
            MODE_LOCAL_SIZE => LocalSize::Literal(vec3()?),
            MODE_LOCAL_SIZE_ID => LocalSize::Ids(vec3()?),
            _ => return Ok(()),
        };
        self.local_sizes.insert(inst.word(0)?, size);
        Ok(())
    }

    pub(super) fn decorate(&mut self, inst: &Inst) -> Result<()> {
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

    pub(super) fn decorate_member(&mut self, inst: &Inst) -> Result<()> {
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

    pub(super) fn reflection(&self, any_stage: bool) -> Result<Reflection> {
        let compute = self
            .entry_points
            .iter()
            .find(|e| e.model == EXECUTION_MODEL_GL_COMPUTE);
        let entry = match compute {
            Some(entry) => entry,
            None if any_stage => self
                .entry_points
                .first()
                .ok_or(ReflectError::NoEntryPoint)?,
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
            execution_model: entry.model,
            local_size,
            bindings: merge_aliases(bindings)?,
            push_constant_size,
            push_constants,
            spec_constants: self.spec_constants()?,
        })
    }

    /// Members of push-constant block `block`; `push_constant_size` has
    /// already checked that each has an `Offset` and a computable size.
    pub(super) fn push_members(&self, block: u32) -> Result<Vec<PushMember>> {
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
    pub(super) fn element_kind(&self, id: u32) -> Result<(ScalarKind, u32)> {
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

    pub(super) fn ty(&self, id: u32) -> Result<&Type> {
        self.types.get(&id).ok_or(ReflectError::UndefinedId(id))
    }

    pub(super) fn name(&self, id: u32) -> String {
        self.names.get(&id).cloned().unwrap_or_default()
    }

    pub(super) fn pointee(&self, pointer: u32) -> Result<u32> {
        match self.ty(pointer)? {
            Type::Pointer { pointee } => Ok(*pointee),
            _ => Err(ReflectError::Unsupported(format!(
                "variable type %{pointer} is not a pointer"
            ))),
        }
    }

    /// Describes a variable if it is a descriptor; `None` for everything else.
    pub(super) fn binding(&self, var: &Variable) -> Result<Option<ReflectedBinding>> {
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
    pub(super) fn peel_arrays(&self, mut id: u32) -> Result<(u32, u32)> {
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

    pub(super) fn resource(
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

    pub(super) fn buffer_kind(&self, block: u32, storage_class: u32) -> Result<DescriptorKind> {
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
    pub(super) fn size_of(&self, id: u32, layout: MemberLayout, depth: u32) -> Result<u32> {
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

    pub(super) fn struct_size(&self, id: u32, members: &[u32], depth: u32) -> Result<u32> {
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

    pub(super) fn vector_len(&self, id: u32) -> Result<u32> {
        match self.ty(id)? {
            Type::Vector { count, .. } => Ok(*count),
            _ => Err(ReflectError::Unsupported(format!(
                "matrix column %{id} is not a vector"
            ))),
        }
    }

    /// Value of an integer constant; spec constants count at their default.
    pub(super) fn constant_u32(&self, id: u32) -> Result<u32> {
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
    pub(super) fn local_size(&self, entry: u32) -> Result<[u32; 3]> {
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

    pub(super) fn constant_vec3(&self, ids: [u32; 3]) -> Result<[u32; 3]> {
        let [x, y, z] = ids;
        Ok([
            self.constant_u32(x)?,
            self.constant_u32(y)?,
            self.constant_u32(z)?,
        ])
    }

    pub(super) fn spec_constants(&self) -> Result<Vec<SpecConstant>> {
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
