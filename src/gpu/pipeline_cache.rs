//! The pipeline cache file (`GpuConfig::pipeline_cache`, `VKAO_PIPELINE_CACHE`).
//!
//! The path comes from the environment, so it may name anything: a FIFO
//! (reading blocks forever), `/dev/zero` or `/dev/full` (reading never ends),
//! a folder, or a user's own file. vkao reads only a regular file of bounded
//! size, and writes only where nothing but one of this device's caches
//! stands, through a temporary file, so the worst a bad path costs is the
//! cache, never a hang, the memory, or someone's data.

use super::DeviceInfo;
use crate::error::{Error, Result};
use ash::vk;
use std::io::Read;
use std::path::Path;

/// Larger than any cache vkao's few dozen pipelines produce by two orders
/// of magnitude, small enough that reading it costs nothing.
pub(crate) const MAX_CACHE_BYTES: u64 = 64 << 20;

/// What stands at the cache path, as far as vkao may use it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum CacheFile {
    /// Nothing yet (or an empty file): free to write.
    Absent,
    /// One of this device's caches: its data seeds the pipeline cache.
    Ours(Vec<u8>),
    /// This device's cache from another driver build (the UUID changes with
    /// every driver update): useless to the driver, but vkao's to replace.
    Stale,
    /// Something vkao must neither read into the driver nor overwrite.
    Foreign(String),
}

impl CacheFile {
    pub(crate) fn initial_data(&self) -> &[u8] {
        match self {
            CacheFile::Ours(d) => d,
            _ => &[],
        }
    }
}

/// Vulkan's pipeline-cache header: length, version, vendor, device; the
/// UUID after them is checked by the caller.
fn header_of_device(data: &[u8], info: &DeviceInfo) -> bool {
    let word = |i: usize| {
        data.get(i * 4..i * 4 + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    data.len() >= 32
        && word(0).is_some_and(|l| l >= 32)
        && word(1) == Some(vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32)
        && word(2) == Some(info.vendor_id)
        && word(3) == Some(info.device_id)
}

/// Opens without blocking (a FIFO put at the path between any check and the
/// open would otherwise hang here), so the handle itself can be asked what
/// it is.
fn open_for_inspection(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

/// Looks at `path` through one handle: only a regular file of bounded size
/// is read.
pub(crate) fn inspect(path: &Path, info: &DeviceInfo) -> CacheFile {
    let file = match open_for_inspection(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return CacheFile::Absent,
        Err(e) => return CacheFile::Foreign(format!("cannot be opened ({e})")),
    };
    let meta = match file.metadata() {
        Ok(m) => m,
        Err(e) => return CacheFile::Foreign(format!("cannot be inspected ({e})")),
    };
    if !meta.is_file() {
        return CacheFile::Foreign(format!(
            "is not a regular file (a {})",
            file_kind(&meta.file_type())
        ));
    }
    if meta.len() == 0 {
        return CacheFile::Absent;
    }
    if meta.len() > MAX_CACHE_BYTES {
        return CacheFile::Foreign(format!(
            "holds {} bytes, more than a vkao pipeline cache ever does ({MAX_CACHE_BYTES}), so it is someone else's file",
            meta.len()
        ));
    }
    let mut data = Vec::new();
    // Bounded even if the file grows between the metadata and the read.
    if let Err(e) = file.take(MAX_CACHE_BYTES + 1).read_to_end(&mut data) {
        return CacheFile::Foreign(format!("cannot be read ({e})"));
    }
    if !header_of_device(&data, info) {
        CacheFile::Foreign(
            "is not a Vulkan pipeline cache of this device (its header does not match); delete it or point the cache elsewhere to have vkao write one"
                .into(),
        )
    } else if data[16..32] == info.pipeline_cache_uuid {
        CacheFile::Ours(data)
    } else {
        CacheFile::Stale
    }
}

fn file_kind(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "folder"
    } else if t.is_fifo() {
        "FIFO"
    } else if t.is_char_device() {
        "character device"
    } else if t.is_block_device() {
        "block device"
    } else if t.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

/// Writes `data` to `path` unless something that is not one of this
/// device's caches stands there now (checked again: the file may have
/// appeared or changed since start-up).
pub(crate) fn save(path: &Path, data: &[u8], info: &DeviceInfo) -> Result<()> {
    if let CacheFile::Foreign(why) = inspect(path, info) {
        return Err(refused(path, &why));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            what: "creating the pipeline cache folder",
            path: dir.to_owned(),
            source,
        })?;
    }
    crate::fs::write_bytes_atomically(path, data)
}

/// The error for a cache path vkao will not use.
pub(crate) fn refused(path: &Path, why: &str) -> Error {
    Error::InvalidInput {
        what: "pipeline cache path",
        problem: format!(
            "'{}' {why}; vkao leaves it alone and keeps the cache in memory",
            path.display()
        ),
    }
}
