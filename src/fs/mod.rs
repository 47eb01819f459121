//! The one rule for writing and the one rule for reading the files a user
//! names, used by the library and every tool.
//!
//! **Writing** ([`write_atomically`]): vkao replaces only a regular file,
//! or creates one, in the folder the path names. A symbolic link there is
//! refused, not followed: a link can name a device node (renaming over
//! its target replaced `/dev/null` with a PNG) or a file outside the
//! folder the user gave. A folder, FIFO, device or socket is refused too.
//! Temporary files a killed run left beside a target are swept on the
//! next write of that target.
//!
//! **Reading** ([`read_input`]): what a user names as an input must be a
//! regular file once links are followed (a FIFO is refused at once instead
//! of hanging, `/dev/zero` instead of reading until memory runs out), no
//! larger than a bound the caller states, and is read whole.
//!
//! Writing files so that a failure can never leave a partial result behind:
//!
//! A plain `File::create` + write truncates the old file first and, behind a
//! `BufWriter`, reports nothing when the final flush fails (it happens in
//! `drop`): a full disk then gives a 0-byte or cut-off file and a success.
//! [`write_atomically`] writes a temporary file beside the target, flushes
//! and syncs it, and only then renames it over the target, so readers see
//! either the old file or the whole new one.

// Without the tools (feature `cli`) the library writes through these rules
// itself but reads no user-named input and checks no output folder; those
// halves stay compiled so the rules' tests run in every build.
#![cfg_attr(not(feature = "cli"), allow(dead_code, unused_imports))]

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writes within one process;
/// the process id in the name separates processes.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// How much of the target's name goes into the temporary file's name: the
/// `.` and `.PID.N.tmp` around it would push a name near the 255-byte limit
/// of most filesystems over it, and a prefix still says whose file it is.
const NAME_IN_TEMP: usize = 100;

/// Writes `path` with what `write` produces, or leaves it as it was.
///
/// The bytes go to a new temporary file in the same folder (a rename is only
/// atomic within one filesystem), which is flushed, synced and renamed over
/// `path`. On any error — from `write`, the flush, the sync or the rename —
/// or a panic in `write`, the temporary file is removed, `path` is
/// untouched, and the error names `path`.
///
/// What a user set on the file they had survives the replacement: an
/// existing file's permissions pass to the new one. `path` must be a
/// regular file or absent: a symbolic link, folder, FIFO, device or
/// socket there is refused (see the module's write rule) and left as it
/// is.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> crate::error::Result<()> {
    write_with_steps(path, write, &mut OnDisk)
}

/// The steps that make an atomic write durable, behind one seam so a test
/// can see their order (a missing sync is invisible in the file itself).
trait DurableSteps {
    fn sync_file(&mut self, file: &std::fs::File) -> std::io::Result<()>;
    fn rename(&mut self, from: &Path, to: &Path) -> std::io::Result<()>;
    fn sync_folder(&mut self, folder: &Path);
}

struct OnDisk;

impl DurableSteps for OnDisk {
    fn sync_file(&mut self, file: &std::fs::File) -> std::io::Result<()> {
        file.sync_all()
    }
    fn rename(&mut self, from: &Path, to: &Path) -> std::io::Result<()> {
        std::fs::rename(from, to)
    }
    fn sync_folder(&mut self, folder: &Path) {
        // The rename is durable only once the folder's entry is on disk;
        // not every filesystem can sync a folder, and the data itself is
        // already safe, so a failure here is not an error.
        if let Ok(dir) = std::fs::File::open(folder) {
            let _ = dir.sync_all();
        }
    }
}

fn write_with_steps(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    steps: &mut dyn DurableSteps,
) -> crate::error::Result<()> {
    let error = |source| crate::error::Error::Io {
        what: "writing",
        path: path.to_owned(),
        source,
    };
    check_replaceable(path).map_err(error)?;
    let target = path.to_owned();
    let (file, temp) = create_temp(&target).map_err(error)?;
    // Removes the temporary file on every way out but a successful rename,
    // a panic in `write` included.
    let mut temp = TempFile {
        path: temp,
        renamed: false,
    };
    (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        // `into_inner` flushes and returns the flush error, which `drop`
        // would swallow.
        let file = out.into_inner().map_err(|e| e.into_error())?;
        // A new file gets the default mode, which would quietly widen a
        // private file's access or drop an executable's bit.
        if let Ok(old) = std::fs::metadata(&target) {
            if old.is_file() {
                file.set_permissions(old.permissions())?;
            }
        }
        steps.sync_file(&file)?;
        drop(file);
        steps.rename(&temp.path, &target)?;
        temp.renamed = true;
        Ok(())
    })()
    .map_err(error)?;
    steps.sync_folder(folder(&target));
    Ok(())
}

/// [`write_atomically`] for bytes already in memory.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> crate::error::Result<()> {
    write_atomically(path, |w| w.write_all(bytes))
}

/// The write rule, checked before a tool does its work: `path` must be a
/// file vkao may replace (a regular file or nothing, never a link or a
/// special file) in a folder that exists and accepts a new file. A tool
/// checks its outputs with this (or [`prepare_output_folder`]) first, so
/// an unwritable output is found at once rather than after minutes of
/// rendering or tracing.
pub fn check_output_file(path: &Path) -> crate::error::Result<()> {
    let error = |source| crate::error::Error::Io {
        what: "writing",
        path: path.to_owned(),
        source,
    };
    check_replaceable(path).map_err(error)?;
    probe_folder(folder(path)).map_err(error)
}

/// Creates `dir` (and its parents) when missing, and checks by the write
/// rule that it accepts new files and that each of `files` in it may be
/// replaced; nothing is written but an empty probe file, removed at once.
pub fn prepare_output_folder(dir: &Path, files: &[&str]) -> crate::error::Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| crate::error::Error::Io {
        what: "creating the output folder",
        path: dir.to_owned(),
        source,
    })?;
    probe_folder(dir).map_err(|source| crate::error::Error::Io {
        what: "writing into the output folder",
        path: dir.to_owned(),
        source,
    })?;
    for name in files {
        let path = dir.join(name);
        check_replaceable(&path).map_err(|source| crate::error::Error::Io {
            what: "writing",
            path,
            source,
        })?;
    }
    Ok(())
}

/// Whether `dir` accepts a new file: makes and removes an empty one, the
/// only way to know (permissions, read-only mounts, immutable folders and
/// quotas all say no only when asked).
fn probe_folder(dir: &Path) -> std::io::Result<()> {
    let (file, path) = create_temp(&dir.join("vkao-probe"))?;
    drop(file);
    std::fs::remove_file(path)
}

/// A temporary file that is removed when dropped, unless it was renamed.
struct TempFile {
    path: PathBuf,
    renamed: bool,
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The write rule: what is at `path` now may be replaced only if it is a
/// regular file (or nothing). Checked on the entry itself, not through a
/// link; `rename` then replaces that entry and never what a link names.
fn check_replaceable(path: &Path) -> std::io::Result<()> {
    let refuse = |why: &str| Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, why));
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
        Ok(m) if m.file_type().is_symlink() => refuse(
            "it is a symbolic link, which vkao does not write through (it may name a device or a file outside this folder); remove the link or name the file it points to",
        ),
        Ok(m) if m.is_dir() => refuse("it is a folder; name a file in it"),
        Ok(m) if !m.is_file() => refuse(
            "it is not a regular file (a FIFO, device or socket), which vkao never replaces; name a regular file",
        ),
        Ok(_) => Ok(()),
    }
}

/// Removes temporary files of `name` that a process no longer running
/// left (a run killed between writing and renaming): `.NAME.PID.N.tmp`
/// with a PID that is not alive. Another live process's are left alone.
fn sweep_stale_temps(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.");
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(rest) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|r| r.strip_suffix(".tmp"))
        else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('.') else {
            continue;
        };
        let (Ok(pid), true) = (pid.parse::<u32>(), n.bytes().all(|b| b.is_ascii_digit())) else {
            continue;
        };
        if pid != std::process::id() && !process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(unix)]
fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // Signal 0 checks existence only; EPERM means it exists under another user.
    let exists = unsafe { libc::kill(pid, 0) } == 0;
    exists || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(not(unix))]
fn process_alive(_pid: u32) -> bool {
    true
}

/// A new, empty temporary file beside `path`: `.NAME.PID.N.tmp`, hidden so
/// that globs over the folder's outputs skip it while it exists; NAME is at
/// most [`NAME_IN_TEMP`] bytes of the file's name.
fn create_temp(path: &Path) -> std::io::Result<(std::fs::File, PathBuf)> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names a folder, not a file",
        )
    })?;
    let name = name.to_string_lossy();
    let mut end = name.len().min(NAME_IN_TEMP);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    let dir = folder(path);
    sweep_stale_temps(dir, &name[..end]);
    loop {
        let temp = dir.join(format!(
            ".{}.{}.{}.tmp",
            &name[..end],
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        // `create_new` never reuses a file: one left by a crashed process
        // that had the same id is skipped, not overwritten.
        match std::fs::File::options()
            .write(true)
            .create_new(true)
            .open(&temp)
        {
            Ok(f) => return Ok((f, temp)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

mod read;
pub use read::read_input;

#[cfg(test)]
mod tests;
