//! The GPU engine itself: an adapter, its device and queue, the bind-group and pipeline layouts
//! every pipeline shares, and the limits a batch must fit. Its pipelines are compiled in
//! `pipeline.rs`, its runs in `batch.rs`.

use super::adapter::{sorted_adapters, AdapterSummary};
use super::buffers::bind_group_layout;
use super::cache::{pipeline_cache_dir, CacheUse};
use super::dispatch::WORKGROUP_SIZE;
use super::error::GpuError;
use super::startup::Startup;
use crate::model::quarter_car::QuarterCar;
use crate::model::vehicle::VehicleModel;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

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
    pub(super) info: wgpu::AdapterInfo,
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    /// The pipelines by (shader label, `SEAT_BANDS`), each compiled when a run first needs it
    /// (a failed compile is kept too, so that it is not retried batch after batch).
    pub(super) pipelines: Mutex<HashMap<(&'static str, bool), Compiled>>,
    /// The pipeline cache's directory (None: no cache).
    pub(super) cache_dir: Option<PathBuf>,
    /// No cache warnings on stderr.
    pub(super) quiet: bool,
    pub(super) startup: Mutex<Startup>,
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) pipeline_layout: wgpu::PipelineLayout,
    pub(super) limits: wgpu::Limits,
    failure: Arc<Mutex<Option<GpuError>>>,
    batch_limit: Option<u64>,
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

    /// Opens the adapter at `index` of [`adapters`](super::adapter::adapters).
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
        let layout = bind_group_layout(&device);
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

    pub(super) fn check(&self) -> Result<(), GpuError> {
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

    pub(super) fn max_batch_runs_for(&self, state_bytes: u64) -> u64 {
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
}
