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
/// existing file's permissions pass to the new one, and a `path` that is a
/// symbolic link stays one, the new contents going to the file it points at.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> crate::error::Result<()> {
    let error = |source| crate::error::Error::Io {
        what: "writing",
        path: path.to_owned(),
        source,
    };
    let target = final_target(path).map_err(error)?;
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
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp.path, &target)?;
        temp.renamed = true;
        Ok(())
    })()
    .map_err(error)?;
    // The rename is durable only once the folder's entry is on disk; not
    // every filesystem can sync a folder, and the data itself is already
    // safe, so a failure here is not an error.
    if let Ok(dir) = std::fs::File::open(folder(&target)) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// [`write_atomically`] for bytes already in memory.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> crate::error::Result<()> {
    write_atomically(path, |w| w.write_all(bytes))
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

/// The file a write to `path` lands in: `path`, or where its chain of
/// symbolic links ends. Renaming over the link itself would replace it with
/// a regular file. The chain is followed by hand, not by `canonicalize`,
/// because a link to a file not yet written is still a place to write it.
fn final_target(path: &Path) -> std::io::Result<PathBuf> {
    let mut p = path.to_owned();
    // The number of links Linux follows in one lookup.
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            // A relative link is relative to the folder holding it.
            Ok(m) if m.file_type().is_symlink() => p = folder(&p).join(std::fs::read_link(&p)?),
            _ => return Ok(p),
        }
    }
    // Lets the system name a loop with its own error (ELOOP).
    std::fs::canonicalize(path)?;
    Err(std::io::Error::other("too many levels of symbolic links"))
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

    #[test]
    fn a_panic_in_the_writer_leaves_no_temporary_file() {
        let dir = scratch("panic");
        let target = dir.join("ao.png");
        std::fs::write(&target, b"the old, complete file").unwrap();
        let unwound = std::panic::catch_unwind(|| {
            write_atomically(&target, |w| {
                w.write_all(&[7u8; 100_000])?;
                panic!("encoder bug (simulated)")
            })
        });
        assert!(unwound.is_err(), "the panic must reach the caller");
        assert_eq!(std::fs::read(&target).unwrap(), b"the old, complete file");
        assert_eq!(entries(&dir), ["ao.png"], "no temporary file may remain");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn replacing_a_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("mode");
        let target = dir.join("camera.json");
        std::fs::write(&target, b"old").unwrap();
        // Not a mode any umask gives a new file.
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_bytes_atomically(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        let mode = std::fs::metadata(&target).unwrap().permissions().mode() & 0o7777;
        assert_eq!(mode, 0o640, "mode {mode:o}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_target_stays_a_link_and_its_file_gets_the_contents() {
        let dir = scratch("link");
        let real = dir.join("renders");
        std::fs::create_dir(&real).unwrap();
        std::fs::write(real.join("ao.png"), b"old").unwrap();
        let link = dir.join("latest.png");
        // Relative, into another folder: resolved from the link's folder.
        std::os::unix::fs::symlink("renders/ao.png", &link).unwrap();
        write_bytes_atomically(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink(),
            "the link was replaced by a regular file"
        );
        assert_eq!(std::fs::read(real.join("ao.png")).unwrap(), b"new");
        assert_eq!(entries(&dir), ["latest.png", "renders"]);
        assert_eq!(entries(&real), ["ao.png"]);
        // A link to a file not written yet: the write creates that file.
        let dangling = dir.join("next.png");
        std::os::unix::fs::symlink("renders/next.png", &dangling).unwrap();
        write_bytes_atomically(&dangling, b"first").unwrap();
        assert!(std::fs::symlink_metadata(&dangling)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(real.join("next.png")).unwrap(), b"first");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_loop_is_an_error_naming_the_path() {
        let dir = scratch("loop");
        let a = dir.join("a.png");
        std::os::unix::fs::symlink("b.png", &a).unwrap();
        std::os::unix::fs::symlink("a.png", dir.join("b.png")).unwrap();
        let msg = write_bytes_atomically(&a, b"x").unwrap_err().to_string();
        assert!(msg.contains(&a.display().to_string()), "{msg}");
        assert_eq!(entries(&dir), ["a.png", "b.png"]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_name_near_the_length_limit_writes() {
        let dir = scratch("long");
        // 250 bytes; the second has a 2-byte character across the cut.
        let ascii = format!("{}.png", "a".repeat(246));
        let wide = format!("x{}x.png", "é".repeat(122));
        assert_eq!((ascii.len(), wide.len()), (250, 250));
        for name in [&ascii, &wide] {
            let target = dir.join(name);
            write_bytes_atomically(&target, b"png").unwrap();
            assert_eq!(std::fs::read(&target).unwrap(), b"png");
        }
        let mut want = vec![ascii.clone(), wide.clone()];
        want.sort();
        assert_eq!(entries(&dir), want);
        std::fs::remove_dir_all(&dir).ok();
    }
}
