//! Files the tool reads and the digests it records of them: a bounded read of a regular file
//! (never a FIFO or a device, never more than a ceiling), and SHA-256 as lowercase hex.

use crate::error::{Error, Result};
use std::path::Path;

/// The bytes of the regular file `path`, refused if it holds more than `max_bytes` (even if it
/// grows while it is read). A directory, a FIFO or a device is refused before it is opened, so
/// that neither a FIFO nor an endless device can block the read. `what` names the file in
/// errors (`the study file`, `the profile (key \`terrain.file\`)`).
pub fn read_regular_file(path: &Path, what: &str, max_bytes: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let cannot = |e: std::io::Error| Error::input(path, format!("cannot read {what}: {e}"));
    let meta = std::fs::metadata(path).map_err(cannot)?;
    if !meta.is_file() {
        return Err(Error::input(
            path,
            format!(
                "expected {what} to be a regular file, got {}",
                file_kind(meta.file_type())
            ),
        ));
    }
    let too_big = |got: String| {
        Error::input(
            path,
            format!("expected {what} to hold at most {max_bytes} bytes, got {got}"),
        )
    };
    if meta.len() > max_bytes {
        return Err(too_big(format!("{} bytes", meta.len())));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(max_bytes + 1).read_to_end(&mut bytes))
        .map_err(cannot)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big("more (it grew while it was read)".into()));
    }
    Ok(bytes)
}

/// What a file that is not a regular file is, for an error.
fn file_kind(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "neither a regular file nor a directory"
    }
}

/// A digest as lowercase hex.
fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of `bytes`, as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(bytes))
}

/// SHA-256 of a file's bytes (a part), as lowercase hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    use sha2::Digest;
    let mut hasher = sha2::Sha256::new();
    std::io::copy(&mut std::fs::File::open(path)?, &mut hasher)?;
    Ok(hex(&hasher.finalize()))
}
