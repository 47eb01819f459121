//! Compute pipelines whose descriptor-set and push-constant layouts come from
//! the module's own reflection, so a layout can never disagree with its shader.

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::graph::ComputeShader;
use crate::shader::reflect::{self, Reflection, SpecValue};
use crate::shader::Module;
use ash::vk;
use std::collections::BTreeMap;
use std::ffi::CString;
use std::sync::Arc;

/// Values for a module's specialization constants, by constant id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpecConstants(BTreeMap<u32, SpecValue>);

impl SpecConstants {
    /// No specialization: every constant keeps its default.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets an unsigned integer constant.
    pub fn u32(mut self, id: u32, v: u32) -> Self {
        self.0.insert(id, SpecValue::U32(v));
        self
    }
    /// Sets a signed integer constant.
    pub fn i32(mut self, id: u32, v: i32) -> Self {
        self.0.insert(id, SpecValue::I32(v));
        self
    }
    /// Sets a float constant.
    pub fn f32(mut self, id: u32, v: f32) -> Self {
        self.0.insert(id, SpecValue::F32(v));
        self
    }
    /// Sets a boolean constant.
    pub fn bool(mut self, id: u32, v: bool) -> Self {
        self.0.insert(id, SpecValue::Bool(v));
        self
    }
    /// The `VkSpecializationInfo` contents: one 4-byte entry per constant,
    /// in id order, and the data they index. Any pipeline stage takes them,
    /// compute or graphics.
    pub fn map_entries_and_data(&self) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
        let mut data = Vec::new();
        let mut entries = Vec::new();
        for (id, v) in self.values() {
            entries.push(vk::SpecializationMapEntry {
                constant_id: id,
                offset: data.len() as u32,
                size: 4,
            });
            data.extend_from_slice(&spec_bytes(v));
        }
        (entries, data)
    }

    /// The values, ordered by id.
    pub fn values(&self) -> impl Iterator<Item = (u32, SpecValue)> + '_ {
        self.0.iter().map(|(k, v)| (*k, *v))
    }

    /// `id=value` pairs, comma-separated, in id order.
    pub fn describe(&self) -> String {
        self.values()
            .map(|(id, v)| match v {
                SpecValue::Bool(b) => format!("{id}={b}"),
                SpecValue::U32(u) => format!("{id}={u}"),
                SpecValue::I32(i) => format!("{id}={i}"),
                SpecValue::F32(f) => format!("{id}={f}"),
            })
            .collect::<Vec<_>>()
            .join(",")
    }
}

fn spec_bytes(v: SpecValue) -> [u8; 4] {
    match v {
        SpecValue::Bool(b) => (b as u32).to_le_bytes(),
        SpecValue::U32(u) => u.to_le_bytes(),
        SpecValue::I32(i) => i.to_le_bytes(),
        SpecValue::F32(f) => f.to_le_bytes(),
    }
}

fn same_kind(a: SpecValue, b: SpecValue) -> bool {
    std::mem::discriminant(&a) == std::mem::discriminant(&b)
        || matches!(
            (a, b),
            (SpecValue::U32(_), SpecValue::I32(_)) | (SpecValue::I32(_), SpecValue::U32(_))
        )
}

/// A compute pipeline and the layouts reflected from its module.
pub struct ComputePipeline {
    gpu: Gpu,
    name: String,
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layouts: Vec<vk::DescriptorSetLayout>,
    reflection: Reflection,
    local_size: [u32; 3],
    specialization: String,
}

impl std::fmt::Debug for ComputePipeline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComputePipeline")
            .field("name", &self.name)
            .field("local_size", &self.local_size)
            .finish()
    }
}

impl ComputePipeline {
    /// A pipeline from an embedded module of spirv/.
    pub fn new(gpu: &Gpu, module: &str, spec: &SpecConstants) -> Result<Arc<Self>> {
        let (_, bytes) = gpu.shaders().module_spirv(module)?;
        Self::from_spirv(gpu, module, &bytes, spec)
    }

    /// A pipeline from SPIR-V bytes (hot reload, tests, callers' own shaders).
    pub fn from_spirv(
        gpu: &Gpu,
        name: &str,
        bytes: &[u8],
        spec: &SpecConstants,
    ) -> Result<Arc<Self>> {
        let shader_err = |problem: String| Error::Shader {
            module: name.to_owned(),
            problem,
        };
        let reflection = reflect::reflect(bytes).map_err(|e| shader_err(e.to_string()))?;
        let words = reflect::words(bytes).map_err(|e| shader_err(e.to_string()))?;
        for (id, v) in spec.values() {
            match reflection.spec_constants.iter().find(|c| c.id == id) {
                None => {
                    return Err(shader_err(format!(
                        "has no specialization constant {id}; it declares {:?}",
                        reflection
                            .spec_constants
                            .iter()
                            .map(|c| (c.id, c.name.as_str()))
                            .collect::<Vec<_>>()
                    )))
                }
                Some(c) if !same_kind(c.default, v) => {
                    return Err(shader_err(format!(
                        "specialization constant {id} ('{}') is {:?}, not {v:?}",
                        c.name, c.default
                    )))
                }
                Some(_) => {}
            }
        }
        let device = gpu.device();
        let mut created = Created {
            gpu,
            set_layouts: Vec::new(),
            layout: vk::PipelineLayout::null(),
            module: vk::ShaderModule::null(),
        };

        let max_set = reflection
            .bindings
            .iter()
            .map(|b| b.set + 1)
            .max()
            .unwrap_or(0);
        for set in 0..max_set {
            let bindings: Vec<vk::DescriptorSetLayoutBinding> = reflection
                .bindings
                .iter()
                .filter(|b| b.set == set)
                .map(|b| {
                    vk::DescriptorSetLayoutBinding::default()
                        .binding(b.binding)
                        .descriptor_type(b.kind.vk_type())
                        .descriptor_count(b.count.max(1))
                        .stage_flags(vk::ShaderStageFlags::COMPUTE)
                })
                .collect();
            let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
            let l =
                unsafe { device.create_descriptor_set_layout(&info, None) }.map_err(|result| {
                    Error::Vulkan {
                        call: "vkCreateDescriptorSetLayout",
                        result,
                    }
                })?;
            gpu.set_name(l, &format!("{name} set {set}"));
            created.set_layouts.push(l);
        }
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: reflection.push_constant_size,
        }];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&created.set_layouts)
            .push_constant_ranges(if reflection.push_constant_size > 0 {
                &ranges
            } else {
                &[]
            });
        created.layout =
            unsafe { device.create_pipeline_layout(&info, None) }.map_err(|result| {
                Error::Vulkan {
                    call: "vkCreatePipelineLayout",
                    result,
                }
            })?;
        gpu.set_name(created.layout, &format!("{name} layout"));

        created.module = unsafe {
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
        }
        .map_err(|result| Error::Vulkan {
            call: "vkCreateShaderModule",
            result,
        })?;
        gpu.set_name(created.module, name);
        let entry = CString::new(reflection.entry_point.clone())
            .map_err(|_| shader_err("entry point name contains NUL".into()))?;
        let (entries, data) = spec.map_entries_and_data();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(created.module)
            .name(&entry)
            .specialization_info(&spec_info);
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(created.layout);
        let pipeline =
            unsafe { device.create_compute_pipelines(gpu.pipeline_cache(), &[info], None) }
                .map_err(|(_, result)| Error::Vulkan {
                    call: "vkCreateComputePipelines",
                    result,
                })?[0];
        gpu.set_name(pipeline, name);
        unsafe { device.destroy_shader_module(created.module, None) };
        created.module = vk::ShaderModule::null();

        // vkao's modules fix their workgroup size in the source; specialising
        // it would need the reflected size to follow.
        let local_size = reflection.local_size;
        let (set_layouts, layout) = created.keep();
        Ok(Arc::new(Self {
            gpu: gpu.clone(),
            name: name.to_owned(),
            pipeline,
            layout,
            set_layouts,
            reflection,
            local_size,
            specialization: spec.describe(),
        }))
    }

    /// Module name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its specialization constants as `id=value` pairs, empty if none.
    pub fn specialization(&self) -> &str {
        &self.specialization
    }
    /// The pipeline.
    pub fn raw(&self) -> vk::Pipeline {
        self.pipeline
    }
    /// Its layout.
    pub fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }
    /// Descriptor-set layouts, by set number.
    pub fn set_layouts(&self) -> &[vk::DescriptorSetLayout] {
        &self.set_layouts
    }
    /// What the module declares.
    pub fn reflection(&self) -> &Reflection {
        &self.reflection
    }
    /// Workgroup size.
    pub fn local_size(&self) -> [u32; 3] {
        self.local_size
    }
    /// Workgroups needed to cover `width` × `height` × `depth` invocations.
    pub fn groups_for(&self, width: u32, height: u32, depth: u32) -> [u32; 3] {
        let [x, y, z] = self.local_size;
        [
            width.div_ceil(x.max(1)),
            height.div_ceil(y.max(1)),
            depth.div_ceil(z.max(1)),
        ]
    }
}

/// Objects made so far, destroyed if creation fails part-way.
impl ComputeShader for ComputePipeline {
    fn name(&self) -> &str {
        self.name()
    }
    fn specialization(&self) -> &str {
        self.specialization()
    }
    fn reflection(&self) -> &Reflection {
        self.reflection()
    }
    fn pipeline(&self) -> vk::Pipeline {
        self.raw()
    }
    fn layout(&self) -> vk::PipelineLayout {
        self.layout()
    }
    fn set_layouts(&self) -> &[vk::DescriptorSetLayout] {
        self.set_layouts()
    }
}

struct Created<'g> {
    gpu: &'g Gpu,
    set_layouts: Vec<vk::DescriptorSetLayout>,
    layout: vk::PipelineLayout,
    module: vk::ShaderModule,
}

impl Created<'_> {
    fn keep(mut self) -> (Vec<vk::DescriptorSetLayout>, vk::PipelineLayout) {
        let out = (std::mem::take(&mut self.set_layouts), self.layout);
        self.layout = vk::PipelineLayout::null();
        out
    }
}

impl Drop for Created<'_> {
    fn drop(&mut self) {
        let d = self.gpu.device();
        unsafe {
            if self.module != vk::ShaderModule::null() {
                d.destroy_shader_module(self.module, None);
            }
            if self.layout != vk::PipelineLayout::null() {
                d.destroy_pipeline_layout(self.layout, None);
            }
            for &l in &self.set_layouts {
                d.destroy_descriptor_set_layout(l, None);
            }
        }
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        let d = self.gpu.device();
        unsafe {
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            for &l in &self.set_layouts {
                d.destroy_descriptor_set_layout(l, None);
            }
        }
    }
}

/// A module name and its specialization as raw bits.
type VariantKey = (String, u64, Vec<(u32, u32)>);

/// Pipelines built on first use and shared afterwards, keyed by module and
/// specialization, so nodes can ask for any variant per frame cheaply.
pub struct PipelineSet {
    gpu: Gpu,
    built: std::sync::Mutex<std::collections::HashMap<VariantKey, Arc<ComputePipeline>>>,
    /// Variants the device would not build, with why: tried once, not every frame.
    failed: std::sync::Mutex<std::collections::HashMap<VariantKey, String>>,
}

impl std::fmt::Debug for PipelineSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PipelineSet").finish_non_exhaustive()
    }
}

impl PipelineSet {
    /// An empty set on `gpu`.
    pub fn new(gpu: &Gpu) -> Self {
        Self {
            gpu: gpu.clone(),
            built: Default::default(),
            failed: Default::default(),
        }
    }

    /// The pipeline of embedded `module` with `spec`, built if needed.
    /// Constants the module's variant does not declare (its code was
    /// compiled out) are dropped, so one spec can serve every variant.
    /// A module replaced on the device (hot reload) gets a new pipeline;
    /// the old one lives on in the frames that still hold it.
    pub fn get(&self, module: Module, spec: &SpecConstants) -> Result<Arc<ComputePipeline>> {
        let module = module.name();
        let (generation, bytes) = self.gpu.shaders().module_spirv(module)?;
        let declared = reflect::reflect(&bytes)
            .map_err(|e| Error::Shader {
                module: module.to_owned(),
                problem: e.to_string(),
            })?
            .spec_constants;
        let spec = &SpecConstants(
            spec.0
                .iter()
                .filter(|(id, _)| declared.iter().any(|c| c.id == **id))
                .map(|(k, v)| (*k, *v))
                .collect(),
        );
        let key = (
            module.to_owned(),
            generation,
            spec.values()
                .map(|(id, v)| (id, u32::from_le_bytes(spec_bytes(v))))
                .collect::<Vec<_>>(),
        );
        let mut built = self
            .built
            .lock()
            .map_err(|_| Error::Poisoned("pipeline set"))?;
        if let Some(p) = built.get(&key) {
            return Ok(p.clone());
        }
        // A replacement the device will not build: the last good pipeline of
        // this variant goes on, if there is one.
        let last_good = |built: &std::collections::HashMap<VariantKey, Arc<ComputePipeline>>| {
            built
                .iter()
                .find(|((m, _, s), _)| m == module && *s == key.2)
                .map(|(_, p)| p.clone())
        };
        let mut failed = self
            .failed
            .lock()
            .map_err(|_| Error::Poisoned("pipeline set"))?;
        if let Some(why) = failed.get(&key) {
            return last_good(&built).ok_or_else(|| Error::Shader {
                module: module.to_owned(),
                problem: why.clone(),
            });
        }
        let p = match ComputePipeline::from_spirv(&self.gpu, module, &bytes, spec) {
            Ok(p) => p,
            Err(e) => {
                failed.insert(key.clone(), e.to_string());
                return last_good(&built).ok_or(e);
            }
        };
        // Built: this variant's older generations are no longer asked for.
        built.retain(|(m, g, s), _| m != module || *g == generation || *s != key.2);
        built.insert(key, p.clone());
        Ok(p)
    }

    /// Number of pipelines built so far.
    pub fn len(&self) -> usize {
        self.built.lock().map(|b| b.len()).unwrap_or(0)
    }

    /// Whether none has been built.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
