//! The on-disk pipeline cache: its directory, whether the engine uses it, and one pipeline's cache
//! file, checked by a header of its own before wgpu sees the data.

use sha2::{Digest, Sha256};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The environment variable naming the pipeline cache's directory; empty or `off` disables it.
pub const PIPELINE_CACHE_DIR_ENV: &str = "HYDROGAS_PIPELINE_CACHE_DIR";

/// The pipeline cache's directory: [`PIPELINE_CACHE_DIR_ENV`], else `$XDG_CACHE_HOME/hydrogas`,
/// else `$HOME/.cache/hydrogas`; None when switched off or when neither is set.
pub fn pipeline_cache_dir() -> Option<PathBuf> {
    if let Some(v) = std::env::var_os(PIPELINE_CACHE_DIR_ENV) {
        return (!v.is_empty() && v != "off").then(|| PathBuf::from(v));
    }
    if !cfg!(unix) {
        return None;
    }
    let absolute = |v: std::ffi::OsString| Some(PathBuf::from(v)).filter(|p| p.is_absolute());
    std::env::var_os("XDG_CACHE_HOME")
        .and_then(absolute)
        .or_else(|| {
            std::env::var_os("HOME")
                .and_then(absolute)
                .map(|h| h.join(".cache"))
        })
        .map(|d| d.join("hydrogas"))
}

/// Whether the GPU engine keeps a pipeline cache on disk.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CacheUse {
    /// Switched off ([`PIPELINE_CACHE_DIR_ENV`] empty or `off`), or no cache directory known.
    #[default]
    Off,
    /// The adapter has no `PIPELINE_CACHE` feature.
    Unsupported,
    /// Files in this directory.
    Dir(PathBuf),
}

const MAGIC: &[u8; 8] = b"HGPLCv1\n";
const HEADER_BYTES: usize = 8 + 32 + 8 + 32;
/// Larger files are not read (wgpu's data for a few pipelines is far smaller).
const MAX_FILE_BYTES: u64 = 256 << 20;

/// One pipeline's cache file: `<label>-<adapter>.wgpu-cache`, holding a header of its own (key,
/// length, SHA-256 of the data) before wgpu's data, so that a foreign or damaged file is ignored.
pub struct CacheFile {
    pub path: PathBuf,
    key: [u8; 32],
}

fn field(h: &mut Sha256, bytes: &[u8]) {
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(bytes);
}

impl CacheFile {
    /// The file of pipeline `label` of `source` with `constants`, for this adapter and driver.
    pub fn new(
        dir: &Path,
        info: &wgpu::AdapterInfo,
        label: &str,
        source: &str,
        constants: &[(&str, f64)],
    ) -> CacheFile {
        let mut h = Sha256::new();
        field(&mut h, MAGIC);
        field(&mut h, format!("{:?}", info.backend).as_bytes());
        field(&mut h, &info.vendor.to_le_bytes());
        field(&mut h, &info.device.to_le_bytes());
        field(&mut h, info.name.as_bytes());
        field(&mut h, info.driver.as_bytes());
        field(&mut h, info.driver_info.as_bytes());
        let adapter = h.clone().finalize();
        field(&mut h, label.as_bytes());
        field(&mut h, source.as_bytes());
        for (name, value) in constants {
            field(&mut h, name.as_bytes());
            field(&mut h, &value.to_bits().to_le_bytes());
        }
        let tag: String = adapter[..8].iter().map(|b| format!("{b:02x}")).collect();
        CacheFile {
            path: dir.join(format!("{label}-{tag}.wgpu-cache")),
            key: h.finalize().into(),
        }
    }

    /// The cached data: None when there is no file or it holds another key (an older
    /// shader or driver); an error (to warn about) when it is damaged or not our own file.
    pub fn read(&self) -> Result<Option<Vec<u8>>, String> {
        let bytes = match read_own(&self.path) {
            Ok(Some(b)) => b,
            Ok(None) => return Ok(None),
            Err(e) => return Err(format!("{}: {e}; not used", self.path.display())),
        };
        let bad = |why: &str| Err(format!("{}: {why}; ignored", self.path.display()));
        if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
            return bad("not a hydrogas pipeline cache");
        }
        if bytes[8..40] != self.key {
            return Ok(None);
        }
        let len = u64::from_le_bytes(bytes[40..48].try_into().expect("8 bytes"));
        let data = &bytes[HEADER_BYTES..];
        if data.len() as u64 != len || Sha256::digest(data)[..] != bytes[48..80] {
            return bad("damaged (length or checksum)");
        }
        Ok(Some(data.to_vec()))
    }

    /// Writes `data` through a temporary file in the same directory and a rename; a path
    /// taken by anything but a regular file of this user is left alone.
    pub fn write(&self, data: &[u8]) -> Result<(), String> {
        let fail = |e: std::io::Error| format!("{}: {e}; not written", self.path.display());
        let dir = self.path.parent().unwrap_or(Path::new("."));
        create_private_dir(dir).map_err(fail)?;
        match std::fs::symlink_metadata(&self.path) {
            Ok(m) if !own_regular_file(&m) => {
                return Err(format!(
                    "{}: not a regular file of this user; left alone",
                    self.path.display()
                ))
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(fail(e)),
        }
        let mut header = Vec::with_capacity(HEADER_BYTES);
        header.extend_from_slice(MAGIC);
        header.extend_from_slice(&self.key);
        header.extend_from_slice(&(data.len() as u64).to_le_bytes());
        header.extend_from_slice(&Sha256::digest(data));
        let temp = dir.join(format!(
            ".{}.{}.{}.tmp",
            self.path.file_name().unwrap_or_default().to_string_lossy(),
            std::process::id(),
            unique()
        ));
        let written = create_new_private(&temp).and_then(|mut f| {
            f.write_all(&header)?;
            f.write_all(data)?;
            f.sync_all()?;
            std::fs::rename(&temp, &self.path)
        });
        if written.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        written.map_err(fail)
    }
}

/// A number not given before in this process (for temporary names).
fn unique() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos() as u64);
    (NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed) << 32) | nanos
}

/// The file's bytes if it exists; an error when it is a symbolic link or not a regular file
/// of this user (it is opened without following links or blocking on a FIFO).
fn read_own(path: &Path) -> std::io::Result<Option<Vec<u8>>> {
    let file = match open_no_follow(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let meta = file.metadata()?;
    if !own_regular_file(&meta) {
        return Err(std::io::Error::other("not a regular file of this user"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(std::io::Error::other("larger than a pipeline cache"));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES).read_to_end(&mut bytes)?;
    Ok(Some(bytes))
}

#[cfg(unix)]
fn open_no_follow(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(libc::ELOOP) => std::io::Error::other("a symbolic link"),
            _ => e,
        })
}

#[cfg(unix)]
fn own_regular_file(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    // SAFETY: geteuid has no preconditions and cannot fail.
    meta.file_type().is_file() && meta.uid() == unsafe { libc::geteuid() }
}

#[cfg(unix)]
fn create_private_dir(dir: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
}

#[cfg(unix)]
fn create_new_private(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)
}

#[cfg(not(unix))]
fn open_no_follow(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

#[cfg(not(unix))]
fn own_regular_file(meta: &std::fs::Metadata) -> bool {
    meta.file_type().is_file()
}

#[cfg(not(unix))]
fn create_private_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)
}

#[cfg(not(unix))]
fn create_new_private(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
}
