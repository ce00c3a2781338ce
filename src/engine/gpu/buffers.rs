//! What a batch hands the device: the terrain bank, the designs' parameters, each run's spec and
//! initial state and the band buffers, built on the CPU, then as the buffers at the bindings of
//! `shaders/main.wgsl` and `shaders/bands.wgsl` that every pipeline's layout shares.

use super::runs::{BankRoad, Chunk, RunSpec};
use crate::engine::setup::{run_setup, Prepared};
use crate::metrics::bands::{BandFilters, BandState};
use crate::model::vehicle::VehicleModel;
use crate::study::plan::Plan;
use std::ops::Range;
use wgpu::util::DeviceExt;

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

/// A batch's inputs as the shaders read them, in run order.
pub(super) struct BatchInputs {
    /// The parameters of the designs from the batch's first run's to its last run's.
    pub designs: Vec<u8>,
    /// One filter set per design and one state per run, with `bands`; one zeroed element each
    /// without.
    pub band_filters: Vec<BandFilters<f32>>,
    pub band_states: Vec<BandState<f32>>,
    /// Whether the seat's 1/3-octave bands are computed.
    pub bands: bool,
    pub specs: Vec<RunSpec>,
    /// Each run's initial state.
    pub states: Vec<u8>,
    /// The most steps of any run.
    pub max_steps: u32,
}

impl BatchInputs {
    /// The inputs of the plan's runs `runs` for model `M`.
    pub fn new<M: VehicleModel>(
        plan: &Plan,
        prepared: &Prepared<f32>,
        bank: &TerrainBank,
        runs: Range<u64>,
    ) -> Self {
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
        for id in runs {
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
        BatchInputs {
            designs,
            band_filters,
            band_states,
            bands,
            specs,
            states,
            max_steps,
        }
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

/// The bind-group layout of every pipeline: the designs, run specs, terrain bank, states (read
/// and written), the chunk (uniform), band filters and band states (read and written).
pub(super) fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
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
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
    })
}

fn entry(binding: u32, buf: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buf.as_entire_binding(),
    }
}

/// A batch's buffers on the device, and the readback buffer its final states are copied to.
pub(super) struct Buffers {
    designs: wgpu::Buffer,
    specs: wgpu::Buffer,
    bank: wgpu::Buffer,
    states: wgpu::Buffer,
    chunk: wgpu::Buffer,
    band_filters: wgpu::Buffer,
    band_states: wgpu::Buffer,
    pub readback: wgpu::Buffer,
    /// Bytes of the run states, the first part of `readback`.
    pub states_bytes: u64,
    /// Bytes of the band states that follow them there; None without bands.
    band_bytes: Option<u64>,
}

impl Buffers {
    /// The buffers of `inputs`, the terrain `bank` and `chunk`.
    pub fn new(
        device: &wgpu::Device,
        inputs: &BatchInputs,
        bank: &TerrainBank,
        chunk: &Chunk,
    ) -> Self {
        let buffer = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let designs = buffer("designs", &inputs.designs, wgpu::BufferUsages::STORAGE);
        let specs = buffer(
            "run_specs",
            bytemuck::cast_slice(&inputs.specs),
            wgpu::BufferUsages::STORAGE,
        );
        let bank = buffer(
            "terrain_bank",
            bytemuck::cast_slice(&bank.z_m),
            wgpu::BufferUsages::STORAGE,
        );
        let states_bytes: &[u8] = &inputs.states;
        let states = buffer(
            "states",
            states_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let band_filters = buffer(
            "band_filters",
            bytemuck::cast_slice(&inputs.band_filters),
            wgpu::BufferUsages::STORAGE,
        );
        let band_bytes: &[u8] = bytemuck::cast_slice(&inputs.band_states);
        let band_states = buffer(
            "band_states",
            band_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        // The run states, then (with bands) the band states, read back together.
        let band_bytes = inputs.bands.then_some(band_bytes.len() as u64);
        let readback_bytes = states_bytes.len() as u64 + band_bytes.unwrap_or(0);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: readback_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let chunk = buffer(
            "chunk",
            bytemuck::bytes_of(chunk),
            wgpu::BufferUsages::UNIFORM,
        );
        Buffers {
            designs,
            specs,
            bank,
            states,
            chunk,
            band_filters,
            band_states,
            readback,
            states_bytes: states_bytes.len() as u64,
            band_bytes,
        }
    }

    /// The bind group of these buffers in `layout` ([`bind_group_layout`]).
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("runs"),
            layout,
            entries: &[
                entry(0, &self.designs),
                entry(1, &self.specs),
                entry(2, &self.bank),
                entry(3, &self.states),
                entry(4, &self.chunk),
                entry(5, &self.band_filters),
                entry(6, &self.band_states),
            ],
        })
    }

    /// Copies the run states, then (with bands) the band states, into `readback`.
    pub fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_buffer_to_buffer(&self.states, 0, &self.readback, 0, self.states_bytes);
        if let Some(len) = self.band_bytes {
            encoder.copy_buffer_to_buffer(
                &self.band_states,
                0,
                &self.readback,
                self.states_bytes,
                len,
            );
        }
    }
}
