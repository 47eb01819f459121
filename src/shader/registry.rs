//! The shader modules of one device: the embedded SPIR-V, replacements
//! made by hot reload, and how often each module was recorded. Device-free:
//! the context owns one, pipelines read it, the executor counts into it.

use crate::error::{Error, Result};
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex};

/// A module's SPIR-V: the embedded bytes or a replacement.
#[derive(Debug, Clone)]
pub enum ModuleBytes {
    /// Compiled into the library from spirv/.
    Embedded(&'static [u8]),
    /// Given to [`ShaderRegistry::replace_module`].
    Replaced(Arc<Vec<u8>>),
}

impl std::ops::Deref for ModuleBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            ModuleBytes::Embedded(b) => b,
            ModuleBytes::Replaced(b) => b,
        }
    }
}

/// How often one module with one specialization was recorded, as
/// [`ShaderRegistry::uses`] lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShaderUse {
    /// The module (a file stem in spirv/, or a caller's own name).
    pub module: String,
    /// Its specialization constants as `id=value` pairs, empty if none.
    pub specialization: String,
    /// Dispatches or draws recorded so far.
    pub count: u64,
}

/// A module's replacement SPIR-V and its generation (1, 2, …).
type Replacement = (u64, Arc<Vec<u8>>);

/// Modules, replacements and use counts of one device.
#[derive(Debug, Default)]
pub struct ShaderRegistry {
    uses: Mutex<BTreeMap<(String, String), u64>>,
    /// SPIR-V that replaces an embedded module (hot reload), with the
    /// generation it was given, so pipeline caches can tell it is new.
    replaced: Mutex<HashMap<String, Replacement>>,
}

impl ShaderRegistry {
    /// Every module vkao has recorded a dispatch or draw of on this device,
    /// with how often: which SPIR-V, with which specialization, a workload
    /// really ran (the conformance suite attributes its comparisons with it).
    /// One entry per module and specialization, so it stays small however
    /// many frames run.
    pub fn uses(&self) -> Vec<ShaderUse> {
        self.uses
            .lock()
            .map(|u| {
                u.iter()
                    .map(|((module, specialization), &count)| ShaderUse {
                        module: module.clone(),
                        specialization: specialization.clone(),
                        count,
                    })
                    .collect()
            })
            .unwrap_or_default()
    }
    /// Counts one recorded dispatch or draw of `module` with `specialization`.
    pub fn count_use(&self, module: &str, specialization: &str) {
        if let Ok(mut u) = self.uses.lock() {
            *u.entry((module.to_owned(), specialization.to_owned()))
                .or_default() += 1;
        }
    }
    /// Replaces embedded module `name` with `spirv` on this device: every
    /// pipeline built from the module afterwards uses it, and the techniques'
    /// pipeline sets rebuild theirs on their next frame (frames in flight
    /// keep the old pipelines until they retire). The SPIR-V must reflect
    /// like the module it replaces, graphics stages included: the same
    /// entry point and stage, bindings, push-constant size and workgroup
    /// size. This is what hot
    /// reload (`shader::HotReload`, feature `shaderc`) calls; callers with
    /// their own compiler can call it too.
    pub fn replace_module(&self, name: &str, spirv: Vec<u8>) -> Result<()> {
        let embedded = super::module(name)?;
        let problem = |p: String| Error::Shader {
            module: name.to_owned(),
            problem: format!("replacement rejected: {p}"),
        };
        super::reflect::words(&spirv).map_err(|e| problem(e.to_string()))?;
        // Every stage, graphics ones included: a module without the entry
        // point and interface its pipeline is built for (a bare header,
        // say) crashed the validation layer at the next draw.
        if let Ok(before) = super::reflect::reflect_any_stage(embedded) {
            let after =
                super::reflect::reflect_any_stage(&spirv).map_err(|e| problem(e.to_string()))?;
            if after.execution_model != before.execution_model
                || after.entry_point != before.entry_point
            {
                return Err(problem(format!(
                    "its entry point is `{}` of execution model {}; the pipeline is built for `{}` of model {}",
                    after.entry_point, after.execution_model, before.entry_point, before.execution_model
                )));
            }
            // The nodes bind and push what the embedded module declares; a
            // replacement that changes that would fail at every dispatch.
            let interface = |r: &super::reflect::Reflection| {
                r.bindings
                    .iter()
                    .map(|b| {
                        (
                            b.set,
                            b.binding,
                            b.kind,
                            b.count,
                            b.storage_format,
                            b.dim,
                            b.arrayed,
                        )
                    })
                    .collect::<Vec<_>>()
            };
            if interface(&after) != interface(&before)
                || after.push_constant_size != before.push_constant_size
                || after.local_size != before.local_size
            {
                return Err(problem(format!(
                    "its interface changed (bindings {:?}, {} push-constant bytes, workgroup {:?}; the nodes use {:?}, {} bytes, {:?}); keep the module's bindings, push constants and workgroup size",
                    after.bindings.iter().map(|b| b.binding).collect::<Vec<_>>(),
                    after.push_constant_size,
                    after.local_size,
                    before.bindings.iter().map(|b| b.binding).collect::<Vec<_>>(),
                    before.push_constant_size,
                    before.local_size
                )));
            }
        }
        let mut r = self
            .replaced
            .lock()
            .map_err(|_| Error::Poisoned("replaced modules"))?;
        let generation = r.get(name).map(|(g, _)| g + 1).unwrap_or(1);
        r.insert(name.to_owned(), (generation, Arc::new(spirv)));
        Ok(())
    }

    /// The SPIR-V of module `name` on this device (a replacement if one was
    /// made, else the embedded bytes) and its generation (0 = embedded).
    pub fn module_spirv(&self, name: &str) -> Result<(u64, ModuleBytes)> {
        if let Some((g, b)) = self.replaced.lock().ok().and_then(|r| r.get(name).cloned()) {
            return Ok((g, ModuleBytes::Replaced(b)));
        }
        Ok((0, ModuleBytes::Embedded(super::module(name)?)))
    }

    /// The generation of module `name` (0 = embedded, unchanged).
    pub fn module_generation(&self, name: &str) -> u64 {
        self.replaced
            .lock()
            .ok()
            .and_then(|r| r.get(name).map(|(g, _)| *g))
            .unwrap_or(0)
    }
}
