//! The GPU engine (DESIGN §6): wgpu 30 and the WGSL twins of the model, one invocation per run.
//! A run's whole state lives in a storage buffer and each dispatch advances every run by a
//! chunk of steps, so no dispatch runs long; only the final states (the metric accumulators)
//! are read back, and the CPU closes them with the same `Accumulator::finish`.

use super::setup::{run_result, run_setup, Prepared};
use super::shaders::shader;
use crate::metrics::bands::{BandFilters, BandState};
use crate::model::quarter_car::QuarterCar;
use crate::model::vehicle::RunResult;
use crate::model::vehicle::VehicleModel;
use crate::model::{with_model, ModelTask};
use crate::study::plan::Plan;
use std::collections::HashMap;
use std::ops::Range;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use wgpu::util::DeviceExt;

/// Invocations per workgroup (`@workgroup_size` of `shaders/main.wgsl`).
pub const WORKGROUP_SIZE: u32 = 64;
/// Run-steps one dispatch aims at (in quarter-car steps); a dispatch advances each run by this
/// over the batch size and the model's step cost.
pub const RUN_STEPS_PER_DISPATCH: u64 = 1 << 24;
/// The most quarter-car steps one invocation takes per dispatch: lavapipe was seen to end an
/// invocation early, without an error, after about 4300 (an in-plane run of 610 steps).
pub const MAX_STEPS_PER_INVOCATION: u64 = 2048;

/// Work of the seat's 1/3-octave bands in one step, in quarter-car steps: 120 filter sections
/// cost about one more quarter-car step on the CPU engine, but some ten on lavapipe, whose
/// compiler spills the 1.3 KB of band states (`hydrogas bench --bands`); priced at the larger,
/// so that no invocation of a dispatch runs long.
pub const BANDS_STEP_COST: u64 = 10;

/// Why the GPU engine could not do its work.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found{0}")]
    NoAdapter(String),
    #[error("the GPU ran out of memory: {0}")]
    OutOfMemory(String),
    #[error("the GPU device was lost: {0}")]
    DeviceLost(String),
    #[error("GPU error: {0}")]
    Other(String),
    /// The caller asked the batch to stop (between dispatches).
    #[error("stopped before the batch finished")]
    Stopped,
}

crate::shared_struct! {
    /// A profile's slice of the terrain bank, driven over at constant speed (the shaders'
    /// `BankRoad`, shaders/terrain.wgsl).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
    pub struct BankRoad {
        pub offset: u32,
        pub len: u32,
        pub cells_per_m: f32,
        pub speed_mps: f32,
    }
}

crate::shared_struct! {
    /// One run as the shader sees it (`RunSpec` in shaders/runs.wgsl).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
    pub struct RunSpec {
        pub design: u32,
        pub road: BankRoad,
        pub dt_s: f32,
        pub steps: u32,
        pub metrics_from_step: u32,
    }
}

crate::shared_struct! {
    /// One dispatch's chunk of steps (`Chunk` in shaders/runs.wgsl).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
    pub struct Chunk {
        pub runs: u32,
        pub steps: u32,
        pub row_width: u32,
        /// 1.0, the shaders' `opaque_one` (keeps compensated sums from being simplified away).
        pub one: f32,
    }
}

/// What `hydrogas info` and the metadata say about an adapter.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    pub name: String,
    pub device_type: String,
    pub backend: String,
    pub driver: String,
    pub shader_f64: bool,
    pub max_storage_buffer_binding_size: u64,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub is_software: bool,
}

impl AdapterSummary {
    fn of(adapter: &wgpu::Adapter) -> Self {
        let info = adapter.get_info();
        let limits = adapter.limits();
        AdapterSummary {
            name: info.name.clone(),
            device_type: format!("{:?}", info.device_type),
            backend: format!("{:?}", info.backend),
            driver: format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string(),
            shader_f64: adapter.features().contains(wgpu::Features::SHADER_F64),
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
            max_compute_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
            max_compute_invocations_per_workgroup: limits.max_compute_invocations_per_workgroup,
            is_software: info.device_type == wgpu::DeviceType::Cpu,
        }
    }

    /// `name (type, backend)`, for messages and metadata.
    pub fn label(&self) -> String {
        format!("{} ({}, {})", self.name, self.device_type, self.backend)
    }
}

/// The wgpu instance: Vulkan, Metal and DX12 (`WGPU_BACKEND` overrides), no display.
fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    wgpu::Instance::new(desc)
}

fn sorted_adapters() -> Vec<wgpu::Adapter> {
    let mut found = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    found.sort_by_key(|a| a.get_info().device_type == wgpu::DeviceType::Cpu);
    found
}

/// Every adapter wgpu can see, hardware first.
pub fn adapters() -> Vec<AdapterSummary> {
    sorted_adapters().iter().map(AdapterSummary::of).collect()
}

/// The run-steps each of `dispatches` dispatches of `chunk` steps integrates over runs of
/// `specs[i].steps` steps, in O(runs + dispatches): a run takes `chunk` in each dispatch before
/// the one it ends in and its remainder there.
fn dispatch_run_steps(specs: &[RunSpec], chunk: u32, dispatches: u32) -> Vec<u64> {
    let k = dispatches as usize;
    // Runs whose last (partial or whole) chunk is dispatch j, and the steps they take in it.
    let (mut ending, mut last) = (vec![0u64; k + 1], vec![0u64; k + 1]);
    for s in specs.iter().filter(|s| s.steps > 0) {
        let j = ((s.steps - 1) / chunk) as usize;
        ending[j] += 1;
        last[j] += (s.steps - j as u32 * chunk) as u64;
    }
    let mut active = specs.iter().filter(|s| s.steps > 0).count() as u64;
    (0..k)
        .map(|j| {
            active -= ending[j];
            active * chunk as u64 + last[j]
        })
        .collect()
}

/// Every terrain profile of a plan, one after the other: the shaders' `terrain_bank`, with each
/// case's (offset, length, 1/spacing).
pub struct TerrainBank {
    pub z_m: Vec<f32>,
    pub slices: Vec<(u32, u32, f32)>,
}

impl TerrainBank {
    pub fn new(prepared: &Prepared<f32>) -> Self {
        let mut z_m = Vec::new();
        let mut slices = Vec::new();
        for p in prepared.profiles() {
            slices.push((z_m.len() as u32, p.z_m.len() as u32, p.cells_per_m));
            z_m.extend_from_slice(&p.z_m);
        }
        TerrainBank { z_m, slices }
    }
}

/// Where the GPU engine's start-up went (seconds) and what the pipeline cache did; the
/// pipelines are compiled when a run first needs them, so their fields grow until then.
#[derive(Clone, Debug, Default)]
pub struct Startup {
    /// Instance creation and adapter enumeration.
    pub adapter_s: f64,
    /// Device and queue request, error handlers, bind-group and pipeline layouts.
    pub device_s: f64,
    /// Shader composition and wgpu's WGSL parse and validation (naga), summed over pipelines.
    pub shader_s: f64,
    /// Pipeline compiles (naga's SPIR-V and the driver), summed over `compiles`.
    pub pipelines_s: f64,
    /// (label, seconds) of each pipeline compiled so far, in order.
    pub compiles: Vec<(String, f64)>,
    /// Reading, checking and writing the pipeline cache files.
    pub cache_io_s: f64,
    /// The first dispatch, submit to completion (a driver may compile then); None before it.
    pub first_dispatch_s: Option<f64>,
    /// Whether the pipeline cache is used, and where.
    pub cache: CacheUse,
    /// Pipelines compiled with cache data that passed its checks; and without any.
    pub cache_hits: u32,
    pub cache_misses: u32,
    /// Bytes of wgpu cache data after those compiles (a driver that keeps no pipelines, as
    /// lavapipe in Mesa 22, leaves only headers: 96 B a pipeline).
    pub cache_bytes: u64,
    /// Cache files ignored or not written, and why (printed on stderr unless quiet).
    pub warnings: Vec<String>,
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

impl Startup {
    /// Seconds up to the first dispatch: adapter, device, shaders, pipelines and cache files.
    pub fn before_dispatch_s(&self) -> f64 {
        self.adapter_s + self.device_s + self.shader_s + self.pipelines_s + self.cache_io_s
    }

    /// `hit 96 B`, `miss 96 B`, `2 hit 1 miss 288 B` (with the data's size), `off`,
    /// `unsupported` or `unused` (nothing compiled yet).
    pub fn cache_state(&self) -> String {
        match (&self.cache, self.cache_hits, self.cache_misses) {
            (CacheUse::Off, ..) => "off".into(),
            (CacheUse::Unsupported, ..) => "unsupported".into(),
            (CacheUse::Dir(_), 0, 0) => "unused".into(),
            (CacheUse::Dir(_), _, 0) => format!("hit {} B", self.cache_bytes),
            (CacheUse::Dir(_), 0, _) => format!("miss {} B", self.cache_bytes),
            (CacheUse::Dir(_), h, m) => format!("{h} hit {m} miss {} B", self.cache_bytes),
        }
    }

    /// One line for a summary, e.g. `gpu start-up 0.18 s (adapter 0.03 s, device 0.01 s,
    /// shaders 0.01 s, 1 pipeline 0.14 s, cache hit 96 B; first dispatch 0.06 s)`.
    pub fn summary(&self) -> String {
        let n = self.compiles.len();
        let first = match self.first_dispatch_s {
            Some(s) => format!("; first dispatch {s:.2} s"),
            None => String::new(),
        };
        format!(
            "gpu start-up {:.2} s (adapter {:.2} s, device {:.2} s, shaders {:.2} s, {n} pipeline{} {:.2} s, cache {}{first})",
            self.before_dispatch_s(),
            self.adapter_s,
            self.device_s,
            self.shader_s,
            if n == 1 { "" } else { "s" },
            self.pipelines_s + self.cache_io_s,
            self.cache_state()
        )
    }
}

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

/// One pipeline's cache file: `<label>-<adapter>.wgpu-cache`, holding a header of its own (key,
/// length, SHA-256 of the data) before wgpu's data, so that a foreign or damaged file is ignored.
mod disk_cache {
    use sha2::{Digest, Sha256};
    use std::io::{Read, Write};
    use std::path::{Path, PathBuf};

    const MAGIC: &[u8; 8] = b"HGPLCv1\n";
    const HEADER_BYTES: usize = 8 + 32 + 8 + 32;
    /// Larger files are not read (wgpu's data for a few pipelines is far smaller).
    const MAX_FILE_BYTES: u64 = 256 << 20;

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
}

/// Whether stderr is /dev/null (the CLI's `--quiet` sends it there while an engine opens).
#[cfg(unix)]
fn stderr_is_null() -> bool {
    use std::os::unix::fs::MetadataExt;
    let Ok(null) = std::fs::metadata("/dev/null") else {
        return false;
    };
    // SAFETY: fstat writes into the zeroed struct it is given and reads nothing else.
    let mut st: libc::stat = unsafe { std::mem::zeroed() };
    let ok = unsafe { libc::fstat(2, &mut st) } == 0;
    ok && st.st_dev as u64 == null.dev() && st.st_ino as u64 == null.ino()
}

#[cfg(not(unix))]
fn stderr_is_null() -> bool {
    false
}

/// A pipeline, or why it could not be compiled.
type Compiled = Result<wgpu::ComputePipeline, GpuError>;

/// An adapter, its device and the compiled pipelines (quarter-car and in-plane).
pub struct GpuEngine {
    pub adapter: AdapterSummary,
    info: wgpu::AdapterInfo,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The pipelines by (shader label, `SEAT_BANDS`), each compiled when a run first needs it
    /// (a failed compile is kept too, so that it is not retried batch after batch).
    pipelines: Mutex<HashMap<(&'static str, bool), Compiled>>,
    /// The pipeline cache's directory (None: no cache).
    cache_dir: Option<PathBuf>,
    /// No cache warnings on stderr.
    quiet: bool,
    startup: Mutex<Startup>,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    limits: wgpu::Limits,
    failure: Arc<Mutex<Option<GpuError>>>,
    batch_limit: Option<u64>,
}

fn entry(binding: u32, buf: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buf.as_entire_binding(),
    }
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuEngine {
    /// Opens the first hardware adapter, or with `allow_software` also a CPU one (lavapipe).
    pub fn new(allow_software: bool) -> Result<GpuEngine, GpuError> {
        let started = Instant::now();
        let adapter = sorted_adapters()
            .into_iter()
            .find(|a| allow_software || a.get_info().device_type != wgpu::DeviceType::Cpu)
            .ok_or_else(|| {
                GpuError::NoAdapter(if allow_software {
                    String::new()
                } else {
                    " (hardware only; `--backend gpu` also takes a software adapter)".into()
                })
            })?;
        GpuEngine::open(adapter, started)
    }

    /// Opens the adapter at `index` of [`adapters`].
    pub fn with_adapter(index: usize) -> Result<GpuEngine, GpuError> {
        let started = Instant::now();
        let adapter = sorted_adapters()
            .into_iter()
            .nth(index)
            .ok_or_else(|| GpuError::NoAdapter(format!(" at index {index}")))?;
        GpuEngine::open(adapter, started)
    }

    /// Opens the device; `started` is when the adapter search began. No pipeline is compiled
    /// here: each is compiled when a run first needs it ([`pipeline`](Self::pipeline)).
    fn open(adapter: wgpu::Adapter, started: Instant) -> Result<GpuEngine, GpuError> {
        let adapter_s = started.elapsed().as_secs_f64();
        let device_started = Instant::now();
        let summary = AdapterSummary::of(&adapter);
        let limits = adapter.limits();
        let cache_feature = adapter.features() & wgpu::Features::PIPELINE_CACHE;
        let cache = match pipeline_cache_dir() {
            None => CacheUse::Off,
            Some(_) if cache_feature.is_empty() => CacheUse::Unsupported,
            Some(dir) => CacheUse::Dir(dir),
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hydrogas"),
            required_features: cache_feature,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Other(format!("{}: {e}", summary.label())))?;
        let failure: Arc<Mutex<Option<GpuError>>> = Arc::new(Mutex::new(None));
        let f = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let err = match e {
                wgpu::Error::OutOfMemory { .. } => GpuError::OutOfMemory(e.to_string()),
                _ => GpuError::Other(e.to_string()),
            };
            f.lock().expect("error slot").get_or_insert(err);
        }));
        let f = failure.clone();
        device.set_device_lost_callback(move |reason, message| {
            f.lock()
                .expect("error slot")
                .get_or_insert(GpuError::DeviceLost(format!("{reason:?}: {message}")));
        });
        let uniform = wgpu::BindGroupLayoutEntry {
            binding: 4,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("runs"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, false),
                uniform,
                storage_entry(5, true),
                storage_entry(6, false),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("runs"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let cache_dir = match &cache {
            CacheUse::Dir(dir) => Some(dir.clone()),
            _ => None,
        };
        let startup = Startup {
            adapter_s,
            device_s: device_started.elapsed().as_secs_f64(),
            cache,
            ..Startup::default()
        };
        let engine = GpuEngine {
            adapter: summary,
            info: adapter.get_info(),
            device,
            queue,
            pipelines: Mutex::new(HashMap::new()),
            cache_dir,
            quiet: stderr_is_null(),
            startup: Mutex::new(startup),
            layout,
            pipeline_layout,
            limits,
            failure,
            batch_limit: None,
        };
        engine.check()?;
        Ok(engine)
    }

    /// Where start-up went so far (pipelines compiled lazily are added as they are compiled).
    pub fn startup(&self) -> Startup {
        self.startup.lock().expect("start-up slot").clone()
    }

    /// Keeps cache warnings off stderr (they stay in [`Startup::warnings`]); on by default when
    /// stderr was /dev/null while the engine opened, as under the CLI's `--quiet`.
    pub fn set_quiet(&mut self, quiet: bool) {
        self.quiet = quiet;
    }

    fn check(&self) -> Result<(), GpuError> {
        match self.failure.lock().expect("error slot").take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Largest batch of quarter-car runs the adapter's limits allow: the state buffer within
    /// one storage binding, and the dispatch within the workgroup grid (two dimensions).
    pub fn max_batch_runs(&self) -> u64 {
        self.max_batch_runs_for(
            std::mem::size_of::<<QuarterCar as VehicleModel>::State<f32>>() as u64,
        )
    }

    fn max_batch_runs_for(&self, state_bytes: u64) -> u64 {
        let by_memory = self.limits.max_storage_buffer_binding_size / state_bytes;
        let per_dim = self.limits.max_compute_workgroups_per_dimension as u64;
        let by_grid = per_dim * per_dim * WORKGROUP_SIZE as u64;
        by_memory
            .min(by_grid)
            .min(1 << 22)
            .min(self.batch_limit.unwrap_or(u64::MAX))
    }

    /// Caps the runs per GPU batch below what the limits allow (results do not depend on it).
    pub fn set_batch_limit(&mut self, runs: u64) {
        self.batch_limit = Some(runs.max(1));
    }

    /// Simulates runs of the plan on the GPU, in run order.
    pub fn run_range(
        &self,
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
    ) -> Result<Vec<RunResult>, GpuError> {
        self.run_range_until(plan, prepared, runs, &|_| false)
    }

    /// [`run_range`](Self::run_range), abandoned with [`GpuError::Stopped`] as soon as `stop`
    /// says so: it is asked before every dispatch, so a long batch stops within one chunk.
    pub fn run_range_until(
        &self,
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: &dyn Fn(u64) -> bool,
    ) -> Result<Vec<RunResult>, GpuError> {
        with_model(
            plan.model(),
            GpuRange {
                engine: self,
                plan,
                prepared,
                runs,
                stop,
            },
        )
    }

    /// The pipeline of shader `label` (from `source`) with `SEAT_BANDS` set to `bands`,
    /// compiled the first time a run asks for it.
    fn pipeline(
        &self,
        label: &'static str,
        bands: bool,
        source: fn() -> String,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        let mut pipelines = self.pipelines.lock().expect("pipeline slot");
        pipelines
            .entry((label, bands))
            .or_insert_with(|| {
                let p = self.compile(label, bands, source);
                self.check().map(|()| p)
            })
            .clone()
    }

    /// Compiles a pipeline, through its cache file when there is a cache, and counts the time.
    fn compile(
        &self,
        label: &'static str,
        bands: bool,
        source: fn() -> String,
    ) -> wgpu::ComputePipeline {
        let name = if bands {
            format!("{label}_bands")
        } else {
            label.to_string()
        };
        let shader_started = Instant::now();
        let source = source();
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&name),
                source: wgpu::ShaderSource::Wgsl(source.as_str().into()),
            });
        let shader_s = shader_started.elapsed().as_secs_f64();
        let constants = [("SEAT_BANDS", if bands { 1.0 } else { 0.0 })];
        let mut warnings = Vec::new();
        let io_started = Instant::now();
        let file = self
            .cache_dir
            .as_deref()
            .map(|dir| disk_cache::CacheFile::new(dir, &self.info, &name, &source, &constants));
        let loaded = file.as_ref().and_then(|f| match f.read() {
            Ok(data) => data,
            Err(w) => {
                warnings.push(w);
                None
            }
        });
        let cache = file
            .as_ref()
            .and_then(|_| self.pipeline_cache(&name, loaded.as_deref()));
        let mut cache_io_s = io_started.elapsed().as_secs_f64();
        let compile_started = Instant::now();
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&name),
                layout: Some(&self.pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                cache: cache.as_ref(),
            });
        let compile_s = compile_started.elapsed().as_secs_f64();
        let io_started = Instant::now();
        let data = cache.as_ref().and_then(|c| c.get_data());
        if let (Some(file), Some(data)) = (&file, &data) {
            if loaded.as_deref() != Some(data.as_slice()) {
                if let Err(w) = file.write(data) {
                    warnings.push(w);
                }
            }
        }
        cache_io_s += io_started.elapsed().as_secs_f64();
        let mut startup = self.startup.lock().expect("start-up slot");
        startup.shader_s += shader_s;
        startup.pipelines_s += compile_s;
        startup.cache_io_s += cache_io_s;
        startup.compiles.push((name, compile_s));
        startup.cache_bytes += data.map_or(0, |d| d.len() as u64);
        if file.is_some() {
            if loaded.is_some() {
                startup.cache_hits += 1;
            } else {
                startup.cache_misses += 1;
            }
        }
        for w in warnings {
            if !self.quiet {
                eprintln!("warning: pipeline cache: {w}");
            }
            startup.warnings.push(w);
        }
        pipeline
    }

    /// A wgpu pipeline cache seeded with `data` (wgpu checks its own header and starts empty
    /// when the data does not fit this adapter); None when wgpu refuses to make one.
    fn pipeline_cache(&self, label: &str, data: Option<&[u8]>) -> Option<wgpu::PipelineCache> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        // SAFETY: `data` is what `PipelineCache::get_data` returned for this adapter, driver and
        // pipeline, as the cache file's key and checksum (checked in `CacheFile::read`) attest.
        let cache = unsafe {
            self.device
                .create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                    label: Some(label),
                    data,
                    fallback: true,
                })
        };
        pollster::block_on(scope.pop()).is_none().then_some(cache)
    }

    fn run_model<M: VehicleModel>(
        &self,
        pipeline: &wgpu::ComputePipeline,
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: &dyn Fn(u64) -> bool,
    ) -> Result<Vec<RunResult>, GpuError> {
        let bank = TerrainBank::new(prepared);
        let bank_bytes = std::mem::size_of_val(bank.z_m.as_slice()) as u64;
        if bank_bytes > self.limits.max_storage_buffer_binding_size {
            return Err(GpuError::OutOfMemory(format!(
                "the terrain bank ({bank_bytes} B) exceeds the adapter's storage binding limit ({} B)",
                self.limits.max_storage_buffer_binding_size
            )));
        }
        // Per run: a band state, and at most one design's band filters (a batch holds no more
        // designs than runs).
        let band_bytes = if prepared.has_bands() {
            std::mem::size_of::<BandState<f32>>().max(std::mem::size_of::<BandFilters<f32>>())
        } else {
            0
        };
        // Each per-run buffer must fit one storage binding.
        let batch =
            self.max_batch_runs_for(std::mem::size_of::<M::State<f32>>().max(band_bytes) as u64);
        let mut out = Vec::with_capacity((runs.end - runs.start) as usize);
        let mut first = runs.start;
        while first < runs.end {
            let last = (first + batch).min(runs.end);
            out.extend(self.run_batch::<M>(pipeline, plan, prepared, &bank, first..last, stop)?);
            first = last;
        }
        Ok(out)
    }

    fn run_batch<M: VehicleModel>(
        &self,
        pipeline: &wgpu::ComputePipeline,
        plan: &Plan,
        prepared: &Prepared<f32>,
        bank: &TerrainBank,
        runs: Range<u64>,
        stop: &dyn Fn(u64) -> bool,
    ) -> Result<Vec<RunResult>, GpuError> {
        let n = (runs.end - runs.start) as usize;
        let first_design = plan.run_index(runs.start).design_id;
        let last_design = plan.run_index(runs.end - 1).design_id;
        // A design that is not ready is zeroed bytes (no run reads it).
        let designs: Vec<u8> = (first_design..=last_design)
            .flat_map(|d| match prepared.params::<M>(d) {
                Some(p) => M::params_bytes(std::slice::from_ref(p)).to_vec(),
                None => vec![0; std::mem::size_of::<M::Params<f32>>()],
            })
            .collect();
        // The band buffers: one filter set per design and one state per run. Every pipeline
        // shares one bind-group layout with bindings 5 and 6, so a study without bands binds
        // one zeroed element to each; its pipeline (SEAT_BANDS false) never reads them.
        let bands = prepared.has_bands();
        let band_filters: Vec<BandFilters<f32>> = if bands {
            (first_design..=last_design)
                .map(|d| {
                    prepared
                        .band_filters(d)
                        .copied()
                        .unwrap_or_else(bytemuck::Zeroable::zeroed)
                })
                .collect()
        } else {
            vec![bytemuck::Zeroable::zeroed()]
        };
        let band_states: Vec<BandState<f32>> =
            vec![BandState::default(); if bands { n } else { 1 }];
        let mut specs = Vec::with_capacity(n);
        let mut states = Vec::with_capacity(n * std::mem::size_of::<M::State<f32>>());
        let mut max_steps = 0u32;
        for id in runs.clone() {
            let ix = plan.run_index(id);
            let speed_kmh = plan.speeds_kmh[ix.speed_index];
            let setup = run_setup(plan, prepared, ix.design_id, ix.terrain_id, speed_kmh);
            let spec = match (setup, prepared.params::<M>(ix.design_id)) {
                (Some(s), Some(p)) => {
                    states.extend_from_slice(M::state_bytes(&[M::initial(p)]));
                    let (offset, len, cells_per_m) = bank.slices[ix.terrain_id as usize];
                    RunSpec {
                        design: (ix.design_id - first_design) as u32,
                        road: BankRoad {
                            offset,
                            len,
                            cells_per_m,
                            speed_mps: s.road.speed_mps,
                        },
                        dt_s: s.dt_s,
                        steps: s.steps,
                        metrics_from_step: s.metrics_from_step,
                    }
                }
                _ => {
                    // Zeroed: a run of no steps (the shader returns at once).
                    states.resize(states.len() + std::mem::size_of::<M::State<f32>>(), 0);
                    RunSpec::default()
                }
            };
            max_steps = max_steps.max(spec.steps);
            specs.push(spec);
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffer = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage,
                })
        };
        let designs_buf = buffer("designs", &designs, wgpu::BufferUsages::STORAGE);
        let specs_buf = buffer(
            "run_specs",
            bytemuck::cast_slice(&specs),
            wgpu::BufferUsages::STORAGE,
        );
        let bank_buf = buffer(
            "terrain_bank",
            bytemuck::cast_slice(&bank.z_m),
            wgpu::BufferUsages::STORAGE,
        );
        let states_bytes: &[u8] = &states;
        let states_buf = buffer(
            "states",
            states_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let band_filters_buf = buffer(
            "band_filters",
            bytemuck::cast_slice(&band_filters),
            wgpu::BufferUsages::STORAGE,
        );
        let band_bytes: &[u8] = bytemuck::cast_slice(&band_states);
        let band_states_buf = buffer(
            "band_states",
            band_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        // The run states, then (with bands) the band states, read back together.
        let readback_bytes =
            states_bytes.len() as u64 + if bands { band_bytes.len() as u64 } else { 0 };
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: readback_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let groups = (n as u32).div_ceil(WORKGROUP_SIZE);
        let per_dim = self.limits.max_compute_workgroups_per_dimension;
        let (gx, gy) = if groups <= per_dim {
            (groups, 1)
        } else {
            (per_dim, groups.div_ceil(per_dim))
        };
        let cost = M::step_cost(&plan.study.base) + if bands { BANDS_STEP_COST } else { 0 };
        let chunk_steps = (RUN_STEPS_PER_DISPATCH / (n as u64 * cost))
            .clamp(1, (MAX_STEPS_PER_INVOCATION / cost).max(1)) as u32;
        let chunk = Chunk {
            runs: n as u32,
            steps: chunk_steps,
            row_width: gx * WORKGROUP_SIZE,
            one: 1.0,
        };
        let chunk_buf = buffer(
            "chunk",
            bytemuck::bytes_of(&chunk),
            wgpu::BufferUsages::UNIFORM,
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::OutOfMemory(e.to_string()));
        }
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("runs"),
            layout: &self.layout,
            entries: &[
                entry(0, &designs_buf),
                entry(1, &specs_buf),
                entry(2, &bank_buf),
                entry(3, &states_buf),
                entry(4, &chunk_buf),
                entry(5, &band_filters_buf),
                entry(6, &band_states_buf),
            ],
        });
        let mut first_dispatch = self
            .startup
            .lock()
            .expect("start-up slot")
            .first_dispatch_s
            .is_none();
        let dispatches = max_steps.div_ceil(chunk_steps);
        let per_dispatch = dispatch_run_steps(&specs, chunk_steps, dispatches);
        for k in 0..dispatches {
            // The run-steps of the dispatch before, for progress.
            let done = if k == 0 {
                0
            } else {
                per_dispatch[k as usize - 1]
            };
            if stop(done) {
                return Err(GpuError::Stopped);
            }
            let dispatch_started = Instant::now();
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            self.queue.submit([encoder.finish()]);
            self.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| GpuError::DeviceLost(e.to_string()))?;
            self.check()?;
            if first_dispatch {
                let s = dispatch_started.elapsed().as_secs_f64();
                let mut startup = self.startup.lock().expect("start-up slot");
                startup.first_dispatch_s.get_or_insert(s);
                first_dispatch = false;
            }
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&states_buf, 0, &readback, 0, states_bytes.len() as u64);
        if bands {
            encoder.copy_buffer_to_buffer(
                &band_states_buf,
                0,
                &readback,
                states_bytes.len() as u64,
                band_bytes.len() as u64,
            );
        }
        self.queue.submit([encoder.finish()]);
        let mapped: Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>> =
            Arc::new(Mutex::new(None));
        let m = mapped.clone();
        readback.map_async(wgpu::MapMode::Read, .., move |r| {
            *m.lock().expect("map slot") = Some(r)
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::DeviceLost(e.to_string()))?;
        self.check()?;
        match mapped.lock().expect("map slot").take() {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(GpuError::Other(format!("reading results back: {e}"))),
            None => {
                return Err(GpuError::Other(
                    "reading results back: the map never completed".into(),
                ))
            }
        }
        let view = readback
            .get_mapped_range(..)
            .map_err(|e| GpuError::Other(e.to_string()))?;
        let (finals, band_finals) = view.split_at(states_bytes.len());
        let finals = M::states_from_bytes(finals);
        let band_finals: &[BandState<f32>] = bytemuck::cast_slice(band_finals);
        // A run that neither reached its end nor diverged was cut short by the device: an error,
        // never a silently shortened run.
        if let Some((i, (step, spec))) = finals
            .iter()
            .zip(&specs)
            .map(|(s, spec)| (M::progress(s), spec))
            .enumerate()
            .find(|(_, ((step, diverged), spec))| !diverged && *step < spec.steps)
            .map(|(i, ((step, _), spec))| (i, (step, spec)))
        {
            return Err(GpuError::Other(format!(
                "run {} stopped at step {step} of {} without diverging: the device cut a dispatch short",
                runs.start + i as u64,
                spec.steps
            )));
        }
        let results = runs
            .zip(finals.iter().zip(&specs))
            .enumerate()
            .map(|(i, (id, (state, spec)))| {
                let design_id = plan.run_index(id).design_id;
                let finished = prepared.params::<M>(design_id).map(|p| {
                    M::finish(p, state, 0).with_bands(band_finals.get(i).map(|b| b.finish(0)))
                });
                run_result(plan, design_id, finished, spec.steps)
            })
            .collect();
        drop(view);
        readback.unmap();
        Ok(results)
    }
}

/// A range of runs on the GPU, for the plan's model: its pipeline (compiled the first time it is
/// needed), then its batches.
struct GpuRange<'a> {
    engine: &'a GpuEngine,
    plan: &'a Plan,
    prepared: &'a Prepared<f32>,
    runs: Range<u64>,
    stop: &'a dyn Fn(u64) -> bool,
}

impl ModelTask for GpuRange<'_> {
    type Output = Result<Vec<RunResult>, GpuError>;
    fn run<M: VehicleModel>(self) -> Self::Output {
        let g = self.engine;
        let pipeline = g.pipeline(M::NAME, self.prepared.has_bands(), shader::<M>)?;
        g.run_model::<M>(&pipeline, self.plan, self.prepared, self.runs, self.stop)
    }
}

#[cfg(test)]
mod tests {
    use super::{dispatch_run_steps, RunSpec};

    /// Each dispatch's run-steps are what a run integrates between its steps k·chunk and
    /// (k + 1)·chunk, summed over the runs (counted the slow way), and they add up to the batch.
    #[test]
    fn dispatches_count_the_run_steps_they_integrate() {
        let spec = |steps| RunSpec {
            steps,
            ..RunSpec::default()
        };
        let specs: Vec<RunSpec> = [0, 1, 64, 65, 130, 7, 128, 200]
            .into_iter()
            .map(spec)
            .collect();
        for chunk in [1, 7, 64, 100, 256] {
            let max = specs.iter().map(|s| s.steps).max().unwrap();
            let k = max.div_ceil(chunk);
            let fast = dispatch_run_steps(&specs, chunk, k);
            let slow: Vec<u64> = (0..k)
                .map(|d| {
                    let (a, b) = (d * chunk, (d + 1) * chunk);
                    specs
                        .iter()
                        .map(|s| (s.steps.min(b) - s.steps.min(a)) as u64)
                        .sum()
                })
                .collect();
            assert_eq!(fast, slow, "chunk {chunk}");
            assert_eq!(
                fast.iter().sum::<u64>(),
                specs.iter().map(|s| s.steps as u64).sum::<u64>()
            );
        }
    }
}
