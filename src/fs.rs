//! Writing files so that a failure can never leave a partial result behind.
//!
//! A plain `File::create` + write truncates the old file first and, behind a
//! `BufWriter`, reports nothing when the final flush fails (it happens in
//! `drop`): a full disk then gives a 0-byte or cut-off file and a success.
//! [`write_atomically`] writes a temporary file beside the target, flushes
//! and syncs it, and only then renames it over the target, so readers see
//! either the old file or the whole new one.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writes within one process;
/// the process id in the name separates processes.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `path` with what `write` produces, or leaves it as it was.
///
/// The bytes go to a new temporary file in the same folder (a rename is only
/// atomic within one filesystem), which is flushed, synced and renamed over
/// `path`. On any error — from `write`, the flush, the sync or the rename —
/// the temporary file is removed, `path` is untouched, and the error names
/// `path`.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> crate::Result<()> {
    let error = |source| crate::Error::Io {
        what: "writing",
        path: path.to_owned(),
        source,
    };
    let (file, temp) = create_temp(path).map_err(error)?;
    let result = (|| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        // `into_inner` flushes and returns the flush error, which `drop`
        // would swallow.
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&temp);
        return Err(error(e));
    }
    // The rename is durable only once the folder's entry is on disk; not
    // every filesystem can sync a folder, and the data itself is already
    // safe, so a failure here is not an error.
    if let Ok(dir) = std::fs::File::open(folder(path)) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// [`write_atomically`] for bytes already in memory.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> crate::Result<()> {
    write_atomically(path, |w| w.write_all(bytes))
}

fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A new, empty temporary file beside `path`: `.NAME.PID.N.tmp`, hidden so
/// that globs over the folder's outputs skip it while it exists.
fn create_temp(path: &Path) -> std::io::Result<(std::fs::File, PathBuf)> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names a folder, not a file",
        )
    })?;
    let dir = folder(path);
    loop {
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(
            ".{}.{}.tmp",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let temp = dir.join(temp_name);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vkao-fs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Writes half a picture, then fails the way a full disk does.
    fn fails_part_way(w: &mut dyn Write) -> std::io::Result<()> {
        w.write_all(&[7u8; 5000])?;
        Err(std::io::Error::other("disk full (simulated)"))
    }

    #[test]
    fn a_writer_failing_part_way_leaves_no_file_and_names_the_path() {
        let dir = scratch("fail");
        let target = dir.join("ao.png");
        let e = write_atomically(&target, fails_part_way).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains(&target.display().to_string()) && msg.contains("disk full"),
            "{msg}"
        );
        assert!(
            entries(&dir).is_empty(),
            "neither the target nor the temporary file may remain: {:?}",
            entries(&dir)
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_existing_file_is_untouched_when_the_write_fails() {
        let dir = scratch("keep");
        let target = dir.join("depth.exr");
        std::fs::write(&target, b"the old, complete file").unwrap();
        write_atomically(&target, fails_part_way).unwrap_err();
        assert_eq!(std::fs::read(&target).unwrap(), b"the old, complete file");
        assert_eq!(entries(&dir), ["depth.exr"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn success_replaces_the_contents_and_leaves_nothing_else() {
        let dir = scratch("ok");
        let target = dir.join("camera.json");
        std::fs::write(&target, vec![b'x'; 10_000]).unwrap();
        write_bytes_atomically(&target, b"{}\n").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"{}\n");
        // More than the BufWriter holds, written in pieces.
        write_atomically(&target, |w| {
            for i in 0..100u32 {
                w.write_all(&[i as u8; 1000])?;
            }
            Ok(())
        })
        .unwrap();
        let back = std::fs::read(&target).unwrap();
        assert_eq!(back.len(), 100_000);
        assert!(back[99_000..].iter().all(|&b| b == 99));
        assert_eq!(entries(&dir), ["camera.json"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let dir = scratch("missing");
        let target = dir.join("no/such/folder/contact_sheet.png");
        let msg = write_bytes_atomically(&target, b"png")
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("writing '") && msg.contains(&target.display().to_string()),
            "{msg}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_folder_under_a_regular_file_is_an_error_naming_the_file() {
        // Fails for root too, unlike permission bits.
        let dir = scratch("notdir");
        std::fs::write(dir.join("plain"), b"").unwrap();
        let target = dir.join("plain/ao.png");
        let msg = write_bytes_atomically(&target, b"png")
            .unwrap_err()
            .to_string();
        assert!(msg.contains(&target.display().to_string()), "{msg}");
        assert_eq!(entries(&dir), ["plain"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_rename_onto_a_folder_fails_and_removes_the_temporary_file() {
        let dir = scratch("rename");
        let target = dir.join("ssao.png");
        std::fs::create_dir(&target).unwrap();
        let msg = write_bytes_atomically(&target, b"png")
            .unwrap_err()
            .to_string();
        assert!(msg.contains(&target.display().to_string()), "{msg}");
        assert_eq!(entries(&dir), ["ssao.png"]);
        assert!(target.is_dir());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_path_without_a_file_name_is_an_error() {
        let msg = write_bytes_atomically(Path::new("/"), b"x")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("names a folder"), "{msg}");
    }
}
