//! The GPU engine (DESIGN §6): wgpu 30 and the WGSL twins of the model, one invocation per run.
//! A run's whole state lives in a storage buffer and each dispatch advances every run by a
//! chunk of steps, so no dispatch runs long; only the final states (the metric accumulators)
//! are read back, and the CPU closes them with the same `Accumulator::finish`.

use super::setup::{run_result, run_setup, Prepared};
use super::RunResult;
use crate::metrics::bands::{BandFilters, BandState};
use crate::model::in_plane::InPlane;
use crate::model::quarter_car::QuarterCar;
use crate::model::VehicleModel;
use crate::study::plan::Plan;
use crate::study::spec::ModelKind;
use std::ops::Range;
use std::sync::{Arc, Mutex, OnceLock};
use wgpu::util::DeviceExt;

/// Invocations per workgroup (`@workgroup_size` of `quarter_car_main.wgsl`).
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
#[derive(Clone, Debug)]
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

/// An adapter, its device and the compiled pipelines (quarter-car and in-plane).
pub struct GpuEngine {
    pub adapter: AdapterSummary,
    device: wgpu::Device,
    queue: wgpu::Queue,
    quarter_car: wgpu::ComputePipeline,
    in_plane: wgpu::ComputePipeline,
    /// The pipelines with `SEAT_BANDS`, compiled when a study first asks for bands.
    quarter_car_bands: OnceLock<wgpu::ComputePipeline>,
    in_plane_bands: OnceLock<wgpu::ComputePipeline>,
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

/// A compute pipeline of `source` with the override `SEAT_BANDS` set to `bands`.
fn compile(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    label: &str,
    source: &str,
    bands: bool,
) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let constants = [("SEAT_BANDS", if bands { 1.0 } else { 0.0 })];
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        },
        cache: None,
    })
}

impl GpuEngine {
    /// Opens the first hardware adapter, or with `allow_software` also a CPU one (lavapipe).
    pub fn new(allow_software: bool) -> Result<GpuEngine, GpuError> {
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
        GpuEngine::open(adapter)
    }

    /// Opens the adapter at `index` of [`adapters`].
    pub fn with_adapter(index: usize) -> Result<GpuEngine, GpuError> {
        let adapter = sorted_adapters()
            .into_iter()
            .nth(index)
            .ok_or_else(|| GpuError::NoAdapter(format!(" at index {index}")))?;
        GpuEngine::open(adapter)
    }

    fn open(adapter: wgpu::Adapter) -> Result<GpuEngine, GpuError> {
        let summary = AdapterSummary::of(&adapter);
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hydrogas"),
            required_features: wgpu::Features::empty(),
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
        let quarter_car = compile(
            &device,
            &pipeline_layout,
            "quarter_car",
            &super::shaders::quarter_car_shader(),
            false,
        );
        let in_plane = compile(
            &device,
            &pipeline_layout,
            "in_plane",
            &super::shaders::in_plane_shader(),
            false,
        );
        let engine = GpuEngine {
            adapter: summary,
            device,
            queue,
            quarter_car,
            in_plane,
            quarter_car_bands: OnceLock::new(),
            in_plane_bands: OnceLock::new(),
            layout,
            pipeline_layout,
            limits,
            failure,
            batch_limit: None,
        };
        engine.check()?;
        Ok(engine)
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
        self.max_batch_runs_for(std::mem::size_of::<<QuarterCar as VehicleModel>::State<f32>>() as u64)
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
        self.run_range_until(plan, prepared, runs, &|| false)
    }

    /// [`run_range`](Self::run_range), abandoned with [`GpuError::Stopped`] as soon as `stop`
    /// says so: it is asked before every dispatch, so a long batch stops within one chunk.
    pub fn run_range_until(
        &self,
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: &dyn Fn() -> bool,
    ) -> Result<Vec<RunResult>, GpuError> {
        let bands = prepared.has_bands();
        match plan.model() {
            ModelKind::QuarterCar => {
                let pipeline = self.pipeline(
                    bands,
                    &self.quarter_car,
                    &self.quarter_car_bands,
                    "quarter_car_bands",
                    super::shaders::quarter_car_shader,
                )?;
                self.run_model::<QuarterCar>(&pipeline, plan, prepared, runs, stop)
            }
            ModelKind::InPlane => {
                let pipeline = self.pipeline(
                    bands,
                    &self.in_plane,
                    &self.in_plane_bands,
                    "in_plane_bands",
                    super::shaders::in_plane_shader,
                )?;
                self.run_model::<InPlane>(&pipeline, plan, prepared, runs, stop)
            }
        }
    }

    /// `plain`, or with `bands` the pipeline of `source` with `SEAT_BANDS` set, compiled into
    /// `slot` the first time it is asked for.
    fn pipeline(
        &self,
        bands: bool,
        plain: &wgpu::ComputePipeline,
        slot: &OnceLock<wgpu::ComputePipeline>,
        label: &str,
        source: fn() -> String,
    ) -> Result<wgpu::ComputePipeline, GpuError> {
        if !bands {
            return Ok(plain.clone());
        }
        let p = slot
            .get_or_init(|| compile(&self.device, &self.pipeline_layout, label, &source(), true))
            .clone();
        self.check()?;
        Ok(p)
    }

    fn run_model<M: VehicleModel>(
        &self,
        pipeline: &wgpu::ComputePipeline,
        plan: &Plan,
        prepared: &Prepared<f32>,
        runs: Range<u64>,
        stop: &dyn Fn() -> bool,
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
        let batch = self.max_batch_runs_for(std::mem::size_of::<M::State<f32>>().max(band_bytes) as u64);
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
        stop: &dyn Fn() -> bool,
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
        let mut states = Vec::with_capacity(n);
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
        let designs_buf = buffer(
            "designs",
            &designs,
            wgpu::BufferUsages::STORAGE,
        );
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
        for _ in 0..max_steps.div_ceil(chunk_steps) {
            if stop() {
                return Err(GpuError::Stopped);
            }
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
