//! The read rule: inputs are regular files of bounded size.

use std::io::Read;
use std::path::Path;

/// Reads the input file a user named, by the read rule: after following
/// links it must be a regular file of at most `max_bytes`. A FIFO, device,
/// socket or folder is refused before it is opened for reading, so a FIFO
/// cannot hang the caller and `/dev/zero` cannot fill memory; a file over
/// the bound (or one that grows past it while read) is refused too. `what`
/// names the input in the error ("OBJ file", "bench report").
pub fn read_input(
    path: &Path,
    what: &'static str,
    max_bytes: u64,
) -> crate::error::Result<Vec<u8>> {
    let error = |source| crate::error::Error::Io {
        what,
        path: path.to_owned(),
        source,
    };
    let refuse = |why: String| error(std::io::Error::new(std::io::ErrorKind::InvalidInput, why));
    let kind = |m: &std::fs::Metadata| {
        if m.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, device or socket)"
        }
    };
    let meta = std::fs::metadata(path).map_err(error)?;
    if !meta.is_file() {
        return Err(refuse(format!(
            "it is {}; name a regular file",
            kind(&meta)
        )));
    }
    let too_big = |len: u64| {
        refuse(format!(
            "it is {len} bytes, more than the {max_bytes} a {what} may be"
        ))
    };
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    // Non-blocking, in case the path was swapped for a FIFO since the
    // check; the opened file's own metadata is the one that counts.
    let mut options = std::fs::File::options();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(error)?;
    let meta = file.metadata().map_err(error)?;
    if !meta.is_file() {
        return Err(refuse(format!(
            "it is {}; name a regular file",
            kind(&meta)
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(error)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}
