//! The read and write rules, on real files.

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
    assert!(msg.contains("folder"), "{msg}");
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

/// A FIFO at `path` (a special file any user can make, standing in for
/// a device node).
#[cfg(unix)]
fn fifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

/// A link at the target is refused and left as it is, whatever it names:
/// a regular file elsewhere, a special file (renaming over a link's
/// target once replaced a device node with a PNG), nothing, or a loop.
#[cfg(unix)]
#[test]
fn a_symbolic_link_at_the_target_is_refused_and_left_alone() {
    let dir = scratch("link");
    let real = dir.join("renders");
    std::fs::create_dir(&real).unwrap();
    std::fs::write(real.join("ao.png"), b"old").unwrap();
    fifo(&real.join("device"));
    std::os::unix::fs::symlink("a.png", dir.join("b.png")).unwrap();
    std::os::unix::fs::symlink("b.png", dir.join("a.png")).unwrap();
    for (link, to) in [
        ("latest.png", Some("renders/ao.png")),
        ("null.png", Some("renders/device")),
        ("next.png", Some("renders/next.png")),
        ("a.png", None),
    ] {
        let path = dir.join(link);
        if let Some(to) = to {
            std::os::unix::fs::symlink(to, &path).unwrap();
        }
        let msg = write_bytes_atomically(&path, b"new")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(&path.display().to_string()) && msg.contains("symbolic link"),
            "{msg}"
        );
        assert!(std::fs::symlink_metadata(&path)
            .unwrap()
            .file_type()
            .is_symlink());
    }
    assert_eq!(std::fs::read(real.join("ao.png")).unwrap(), b"old");
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::symlink_metadata(real.join("device"))
        .unwrap()
        .file_type()
        .is_fifo());
    assert_eq!(
        entries(&real),
        ["ao.png", "device"],
        "nothing was created through a link"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn a_special_file_or_folder_at_the_target_is_refused_and_left_alone() {
    let dir = scratch("special");
    fifo(&dir.join("pipe.png"));
    std::fs::create_dir(dir.join("folder.png")).unwrap();
    for (name, says) in [("pipe.png", "not a regular file"), ("folder.png", "folder")] {
        let path = dir.join(name);
        let msg = write_bytes_atomically(&path, b"new")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(&path.display().to_string()) && msg.contains(says),
            "{msg}"
        );
    }
    assert_eq!(entries(&dir), ["folder.png", "pipe.png"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// A run killed between writing and renaming leaves `.NAME.PID.N.tmp`;
/// the next write of NAME removes it, but not a live process's, nor
/// another name's.
#[cfg(unix)]
#[test]
fn a_killed_runs_temporary_file_is_swept_by_the_next_write() {
    let dir = scratch("sweep");
    // Beyond any pid Linux hands out (pid_max is at most 2^22).
    let dead = dir.join(".ao.png.4194305.0.tmp");
    let live = dir.join(format!(
        ".ao.png.{}.99.tmp",
        std::os::unix::process::parent_id()
    ));
    let other = dir.join(".sheet.png.4194305.0.tmp");
    for p in [&dead, &live, &other] {
        std::fs::write(p, b"half").unwrap();
    }
    write_bytes_atomically(&dir.join("ao.png"), b"png").unwrap();
    let mut want = vec![
        live.file_name().unwrap().to_string_lossy().into_owned(),
        ".sheet.png.4194305.0.tmp".to_owned(),
        "ao.png".to_owned(),
    ];
    want.sort();
    assert_eq!(entries(&dir), want);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn read_input_reads_a_regular_file_within_its_bound() {
    let dir = scratch("read");
    let path = dir.join("scene.obj");
    std::fs::write(&path, b"v 0 0 0\n").unwrap();
    assert_eq!(read_input(&path, "OBJ file", 8).unwrap(), b"v 0 0 0\n");
    let msg = read_input(&path, "OBJ file", 7).unwrap_err().to_string();
    assert!(
        msg.contains("8 bytes") && msg.contains("7") && msg.contains("OBJ file"),
        "{msg}"
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("scene.obj", dir.join("link.obj")).unwrap();
        assert_eq!(
            read_input(&dir.join("link.obj"), "OBJ file", 8).unwrap(),
            b"v 0 0 0\n"
        );
    }
    let msg = read_input(&dir, "OBJ file", 8).unwrap_err().to_string();
    assert!(msg.contains("folder"), "{msg}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A FIFO with no writer would block a plain open forever, and /dev/zero
/// would read until memory ran out: both are refused at once.
#[cfg(unix)]
#[test]
fn read_input_refuses_a_fifo_and_a_device_at_once() {
    let dir = scratch("read-special");
    let pipe = dir.join("scene.obj");
    fifo(&pipe);
    for path in [pipe.as_path(), Path::new("/dev/zero")] {
        let msg = read_input(path, "OBJ file", 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("not a regular file"), "{msg}");
    }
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

/// Records the durable steps in order and performs them.
struct Recording(Vec<&'static str>);

impl DurableSteps for Recording {
    fn sync_file(&mut self, file: &std::fs::File) -> std::io::Result<()> {
        self.0.push("sync file");
        file.sync_all()
    }
    fn rename(&mut self, from: &Path, to: &Path) -> std::io::Result<()> {
        self.0.push("rename");
        std::fs::rename(from, to)
    }
    fn sync_folder(&mut self, _folder: &Path) {
        self.0.push("sync folder");
    }
}

#[test]
fn the_file_reaches_the_disk_before_it_replaces_the_target() {
    let dir = scratch("durable");
    let target = dir.join("report.json");
    std::fs::write(&target, b"old").unwrap();
    let mut steps = Recording(Vec::new());
    write_with_steps(&target, |w| w.write_all(b"new"), &mut steps).unwrap();
    assert_eq!(steps.0, ["sync file", "rename", "sync folder"]);
    assert_eq!(std::fs::read(&target).unwrap(), b"new");
    // A failed write reaches neither step and leaves the old file.
    let mut steps = Recording(Vec::new());
    assert!(write_with_steps(&target, fails_part_way, &mut steps).is_err());
    assert!(steps.0.is_empty(), "{:?}", steps.0);
    assert_eq!(std::fs::read(&target).unwrap(), b"new");
    std::fs::remove_dir_all(&dir).ok();
}

/// The temporary file's copy of the name stops at a character boundary at
/// or before `NAME_IN_TEMP` bytes, never after it.
#[test]
fn the_temporary_name_is_cut_before_the_limit_at_a_character_boundary() {
    let dir = scratch("cut");
    // A 2-byte character straddles byte NAME_IN_TEMP.
    let name = format!("x{}x.png", "é".repeat(122));
    assert!(!name.is_char_boundary(NAME_IN_TEMP));
    let target = dir.join(&name);
    write_atomically(&target, |w| {
        let temps: Vec<String> = entries(&dir)
            .into_iter()
            .filter(|e| e.ends_with(".tmp"))
            .collect();
        assert_eq!(temps.len(), 1, "{temps:?}");
        let cut = temps[0]
            .strip_prefix('.')
            .and_then(|t| t.rsplitn(4, '.').nth(3))
            .expect("a temporary name .NAME.PID.N.tmp");
        assert!(
            cut.len() <= NAME_IN_TEMP && cut.len() >= NAME_IN_TEMP - 1 && name.starts_with(cut),
            "{} bytes: {cut}",
            cut.len()
        );
        w.write_all(b"png")
    })
    .unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"png");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_output_folder_check_refuses_a_name_no_file_can_have() {
    // Whatever the entry's metadata cannot be read for (here a name past
    // the file system's 255 bytes) is refused before any work is done,
    // not taken for a free name; only "not found" means free.
    let dir = scratch("longname");
    let long = "a".repeat(300);
    let msg = prepare_output_folder(&dir, &[long.as_str()])
        .unwrap_err()
        .to_string();
    assert!(msg.contains(&long), "{msg}");
    assert!(prepare_output_folder(&dir, &["ao.png"]).is_ok());
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

/// /proc takes no new files, for root too: the folder probe must say so
/// before any work is done.
#[cfg(target_os = "linux")]
#[test]
fn a_folder_that_takes_no_new_file_is_refused_before_the_work() {
    let target = Path::new("/proc/vkao-ao.png");
    let msg = check_output_file(target).unwrap_err().to_string();
    assert!(msg.contains("/proc/vkao-ao.png"), "{msg}");
    let msg = prepare_output_folder(Path::new("/proc"), &["ao.png"])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("/proc"), "{msg}");
    assert!(!target.exists());
}

#[cfg(unix)]
#[test]
fn an_output_file_check_refuses_a_link_and_accepts_a_new_name() {
    let dir = scratch("checkout");
    assert!(check_output_file(&dir.join("ao.png")).is_ok());
    std::os::unix::fs::symlink("/dev/null", dir.join("link.png")).unwrap();
    let msg = check_output_file(&dir.join("link.png"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("symbolic link"), "{msg}");
    assert_eq!(entries(&dir), ["link.png"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_temporary_name_already_taken_is_skipped_not_an_error() {
    // Names this process's next writes would take, made first (as a
    // crashed process with the same id would have left them): the write
    // moves on to a free name and leaves them as they are.
    let dir = scratch("taken");
    let next = COUNTER.load(Ordering::Relaxed);
    let taken: Vec<PathBuf> = (next..next + 64)
        .map(|n| dir.join(format!(".ao.png.{}.{n}.tmp", std::process::id())))
        .collect();
    for t in &taken {
        std::fs::write(t, b"theirs").unwrap();
    }
    write_bytes_atomically(&dir.join("ao.png"), b"png").unwrap();
    assert_eq!(std::fs::read(dir.join("ao.png")).unwrap(), b"png");
    for t in &taken {
        assert_eq!(std::fs::read(t).unwrap(), b"theirs", "{}", t.display());
    }
    std::fs::remove_dir_all(&dir).ok();
}
