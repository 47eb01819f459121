//! Counting what the validation layer says. The messenger callback feeds a
//! shared log that outlives the `Gpu`, so messages emitted while the device
//! and instance are destroyed (leak reports) can still be read afterwards.

use ash::vk;
use std::collections::BTreeMap;
use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

/// Texts kept beyond this many are only counted.
const MAX_KEPT_MESSAGES: usize = 256;

/// A snapshot of the validation messages seen so far.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ValidationReport {
    /// Messages of ERROR severity (synchronization hazards are errors).
    pub errors: u32,
    /// Messages of WARNING severity.
    pub warnings: u32,
    /// Messages of INFO severity.
    pub infos: u32,
    /// Count per message id name (e.g. "SYNC-HAZARD-WRITE-AFTER-READ").
    pub by_id: BTreeMap<String, u32>,
    /// The first messages' full texts, prefixed with their severity.
    pub messages: Vec<String>,
}

impl ValidationReport {
    /// Whether nothing of warning or error severity was reported.
    pub fn is_clean(&self) -> bool {
        self.errors == 0 && self.warnings == 0
    }

    /// Number of messages whose id starts with `prefix`.
    pub fn count_prefix(&self, prefix: &str) -> u32 {
        self.by_id
            .iter()
            .filter(|(k, _)| k.starts_with(prefix))
            .map(|(_, v)| v)
            .sum()
    }
}

impl std::fmt::Display for ValidationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{} error(s), {} warning(s)", self.errors, self.warnings)?;
        for (id, n) in &self.by_id {
            writeln!(f, "  {n:5} x {id}")?;
        }
        for m in &self.messages {
            writeln!(f, "  {m}")?;
        }
        Ok(())
    }
}

/// Shared, thread-safe log the messenger writes into.
#[derive(Debug, Clone, Default)]
pub struct ValidationLog(Arc<Mutex<ValidationReport>>);

impl ValidationLog {
    /// A copy of everything counted so far.
    pub fn report(&self) -> ValidationReport {
        match self.0.lock() {
            Ok(r) => r.clone(),
            Err(p) => p.into_inner().clone(),
        }
    }

    /// Forgets everything counted so far.
    pub fn reset(&self) {
        if let Ok(mut r) = self.0.lock() {
            *r = ValidationReport::default();
        }
    }

    pub(crate) fn as_user_data(&self) -> *mut c_void {
        Arc::as_ptr(&self.0) as *mut c_void
    }
}

/// Severities the messenger listens to: INFO is dominated by loader chatter.
pub(crate) fn severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
}

pub(crate) fn message_types() -> vk::DebugUtilsMessageTypeFlagsEXT {
    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE
}

/// The messenger callback. `user_data` points at the log's mutex, kept alive
/// by the `Gpu` until after the messenger is destroyed.
pub(crate) unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // A panic must not cross into the layer that called this: unwinding
    // out of an `extern "system"` function aborts the process.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| unsafe {
        record_message(severity, types, data, user_data)
    }))
    .unwrap_or(vk::FALSE)
}

unsafe fn record_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user_data.is_null() {
        return vk::FALSE;
    }
    // The loader's own notes (e.g. "VK_INSTANCE_LAYERS defined") are not
    // findings about vkao's use of Vulkan.
    if types == vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
        && !severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
    {
        return vk::FALSE;
    }
    // SAFETY: the layer passes valid callback data for the call's duration;
    // user_data is the Arc'd mutex from `as_user_data`, alive while the
    // messenger exists.
    let (data, log) = unsafe { (&*data, &*(user_data as *const Mutex<ValidationReport>)) };
    let id = if data.p_message_id_name.is_null() {
        format!("id {:#x}", data.message_id_number)
    } else {
        unsafe { CStr::from_ptr(data.p_message_id_name) }
            .to_string_lossy()
            .into_owned()
    };
    let text = if data.p_message.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(data.p_message) }
            .to_string_lossy()
            .into_owned()
    };
    match log.lock() {
        Ok(mut r) => record_into(&mut r, severity, &id, &text),
        Err(p) => record_into(&mut p.into_inner(), severity, &id, &text),
    }
    vk::FALSE
}

fn record_into(
    r: &mut ValidationReport,
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    id: &str,
    text: &str,
) {
    let label = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        r.errors += 1;
        "error"
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        r.warnings += 1;
        "warning"
    } else {
        r.infos += 1;
        "info"
    };
    *r.by_id.entry(id.to_owned()).or_default() += 1;
    if r.messages.len() < MAX_KEPT_MESSAGES {
        r.messages.push(format!("[{label}] {id}: {text}"));
    }
}
