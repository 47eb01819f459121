//! Declaring a dispatch's resources once: each call names the access the
//! graph plans with and the binding slot the shader reads, so the two
//! cannot disagree; `compile` checks the bindings against the module's
//! reflection without a device.

use super::{Binding, BufferHandle, ComputeShader, FrameGraph, ImageHandle, PassBuilder};
use crate::base::{Access, Subresources};
use crate::error::GraphError;
use crate::shader::interface::PushConstants;
use crate::shader::reflect::DescriptorKind;
use ash::vk;
use std::sync::Arc;

/// What [`PassBuilder::dispatch`] recorded for `compile` to check.
#[derive(Clone)]
pub(crate) struct DeclaredDispatch {
    shader: Arc<dyn ComputeShader>,
    push_len: usize,
    /// The GLSL source of a typed push block (`None`: raw bytes).
    push_source: Option<&'static str>,
    /// Bindings declared when `dispatch` was called; later ones would be
    /// missing from the recorded dispatch.
    bound: usize,
}

impl<'a> PassBuilder<'_, 'a> {
    fn bind(&mut self, binding: Binding) {
        self.graph.passes[self.pass].bindings.push(binding);
    }

    /// Samples all of `image` with nearest filtering at binding `slot`.
    pub fn sampled(&mut self, slot: u32, image: ImageHandle) -> &mut Self {
        self.read(image, Access::ComputeSampledRead);
        self.bind(Binding::sampled(slot, image));
        self
    }

    /// Samples all of `image` with bilinear filtering at binding `slot`.
    pub fn sampled_linear(&mut self, slot: u32, image: ImageHandle) -> &mut Self {
        self.read(image, Access::ComputeSampledRead);
        self.bind(Binding::sampled_linear(slot, image));
        self
    }

    /// Samples all of `image` with nearest filtering at binding `slot` too,
    /// declaring nothing: for an image this pass already declared with
    /// `sampled*` that a second binding reads as well (a declared second
    /// read would change the plan). `compile` checks the declaration.
    pub fn sampled_again(&mut self, slot: u32, image: ImageHandle) -> &mut Self {
        self.bind(Binding::sampled(slot, image));
        self
    }

    /// Samples `range` of `image` at binding `slot`, declaring a read of
    /// the same range.
    pub fn sampled_range(
        &mut self,
        slot: u32,
        image: ImageHandle,
        range: Subresources,
    ) -> &mut Self {
        self.read_range(image, Access::ComputeSampledRead, range);
        self.bind(Binding::sampled_range(slot, image, range));
        self
    }

    /// Writes mip 0 of `image` as a storage image at binding `slot`,
    /// declaring a write of all of it; returns the new version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn storage(&mut self, slot: u32, image: ImageHandle) -> ImageHandle {
        let written = self.write(image, Access::ComputeStorageWrite);
        self.bind(Binding::storage(slot, written));
        written
    }

    /// Writes `range` of `image` as a storage image at binding `slot`,
    /// declaring a write of the same range; returns the new version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn storage_range(
        &mut self,
        slot: u32,
        image: ImageHandle,
        range: Subresources,
    ) -> ImageHandle {
        let written = self.write_range(image, Access::ComputeStorageWrite, range);
        self.bind(Binding::storage_range(slot, written, range));
        written
    }

    /// Reads a storage buffer at binding `slot`.
    pub fn storage_buffer_read(&mut self, slot: u32, buffer: BufferHandle) -> &mut Self {
        self.read_buffer(buffer, Access::ComputeStorageRead);
        self.bind(Binding::StorageBuffer {
            binding: slot,
            buffer,
        });
        self
    }

    /// Reads and writes a storage buffer at binding `slot`; returns the new
    /// version.
    #[must_use = "later passes must use the returned version; the old handle names the contents before this write"]
    pub fn storage_buffer(&mut self, slot: u32, buffer: BufferHandle) -> BufferHandle {
        let written = self.write_buffer(buffer, Access::ComputeStorageReadWrite);
        self.bind(Binding::StorageBuffer {
            binding: slot,
            buffer: written,
        });
        written
    }

    /// The pass's commands: `pipeline` with the bindings declared above,
    /// `push` constants and `groups` workgroups. Declare the bindings
    /// first; `compile` checks them against the module's reflection.
    pub fn dispatch<P: ComputeShader + 'static, C: PushConstants + ?Sized>(
        &mut self,
        pipeline: &Arc<P>,
        push: &C,
        groups: [u32; 3],
    ) -> &mut Self {
        let decl = &mut self.graph.passes[self.pass];
        let bytes = push.push_bytes();
        decl.dispatch = Some(DeclaredDispatch {
            shader: pipeline.clone(),
            push_len: bytes.len(),
            push_source: push.source(),
            bound: decl.bindings.len(),
        });
        let (pipeline, bindings, push) = (pipeline.clone(), decl.bindings.clone(), bytes.to_vec());
        self.record(move |ctx| ctx.dispatch(&pipeline, &bindings, &push, groups))
    }
}

fn sampled_access(a: Access) -> bool {
    matches!(a, Access::ComputeSampledRead | Access::FragmentSampledRead)
}

/// Checks every declared dispatch: the module binds set 0 only, takes the
/// push constants given, and each of its bindings gets a resource of its
/// kind that the pass declared with a fitting access (and, for storage
/// images, the declared format).
pub(crate) fn check_bindings(graph: &FrameGraph<'_>) -> Result<(), GraphError> {
    for pass in &graph.passes {
        let Some(d) = &pass.dispatch else { continue };
        let r = d.shader.reflection();
        let fail = |problem: String| GraphError::Binding {
            pass: pass.name.clone(),
            module: d.shader.name().to_owned(),
            problem,
        };
        if pass.bindings.len() != d.bound {
            return Err(fail(format!(
                "{} bindings were declared after dispatch(); declare every binding before it",
                pass.bindings.len() - d.bound
            )));
        }
        if let Some(b) = r.bindings.iter().find(|b| b.set != 0) {
            return Err(fail(format!(
                "the module uses descriptor set {}; vkao binds set 0 only",
                b.set
            )));
        }
        // A typed block must be the module's own source's.
        let module_source = crate::shader::Module::from_name(d.shader.name()).map(|m| m.source());
        if let (Some(given), Some(own)) = (d.push_source, module_source) {
            if given != own {
                return Err(fail(format!(
                    "the push constants are glsl/{given}'s block, and the module is compiled from glsl/{own}; fill that source's interface::*::Push"
                )));
            }
        }
        if d.push_len as u32 != r.push_constant_size {
            return Err(fail(format!(
                "the module takes {} bytes of push constants, {} given",
                r.push_constant_size, d.push_len
            )));
        }
        for b in &pass.bindings {
            if !r.bindings.iter().any(|rb| rb.binding == b.number()) {
                return Err(fail(format!("the module has no binding {}", b.number())));
            }
        }
        for rb in &r.bindings {
            let given: Vec<&Binding> = pass
                .bindings
                .iter()
                .filter(|b| b.number() == rb.binding)
                .collect();
            let b = match given.as_slice() {
                [b] => *b,
                [] => {
                    return Err(fail(format!(
                        "binding {} ('{}', {:?}) was not given a resource",
                        rb.binding, rb.name, rb.kind
                    )))
                }
                _ => return Err(fail(format!("binding {} is given twice", rb.binding))),
            };
            let declared = |index: u32| {
                pass.accesses
                    .iter()
                    .filter(move |a| a.resource == index)
                    .map(|a| a.access)
            };
            let problem = match (*b, rb.kind) {
                (
                    Binding::Sampled { image, .. },
                    DescriptorKind::CombinedImageSampler | DescriptorKind::SampledImage,
                ) => {
                    // As the executor reads it: the pass's first read of the
                    // image gives the layout the descriptor names.
                    let first_read = declared(image.index).find(|a| !a.writes());
                    (!first_read.is_some_and(sampled_access)).then(|| {
                        format!("binding {} samples an image the pass did not first declare with ComputeSampledRead", rb.binding)
                    })
                }
                (Binding::Storage { image, .. }, DescriptorKind::StorageImage) => {
                    let format = graph
                        .resources
                        .get(image.index as usize)
                        .and_then(|res| res.image_desc())
                        .map(|desc| desc.format);
                    let storage = declared(image.index)
                        .any(|a| a.info().layout == vk::ImageLayout::GENERAL && a.needs_storage());
                    match (rb.storage_format, format) {
                        _ if !storage => Some(format!("binding {} is a storage image the pass did not declare with a ComputeStorage* access", rb.binding)),
                        (Some(want), Some(have)) if want != have => Some(format!(
                            "binding {} ('{}') declares {want:?} but the image is {have:?}; give an image of the module's format",
                            rb.binding, rb.name
                        )),
                        _ => None,
                    }
                }
                (Binding::StorageBuffer { buffer, .. }, DescriptorKind::StorageBuffer)
                | (Binding::UniformBuffer { buffer, .. }, DescriptorKind::UniformBuffer) => {
                    declared(buffer.index).next().is_none().then(|| {
                        format!(
                            "binding {} uses a buffer the pass did not declare",
                            rb.binding
                        )
                    })
                }
                (given, kind) => Some(format!(
                    "binding {} ('{}') is a {kind:?}, but {} was given",
                    rb.binding,
                    rb.name,
                    match given {
                        Binding::Sampled { .. } => "a sampled image",
                        Binding::Storage { .. } => "a storage image",
                        Binding::StorageBuffer { .. } => "a storage buffer",
                        Binding::UniformBuffer { .. } => "a uniform buffer",
                    }
                )),
            };
            if let Some(p) = problem {
                return Err(fail(p));
            }
        }
    }
    Ok(())
}
