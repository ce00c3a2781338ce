//! The GPU engine's runs: a range of runs in batches that fit the adapter, each batch's
//! dispatches of a chunk of steps, the states read back and closed on the CPU into result rows.

use super::buffers::{BatchInputs, Buffers, TerrainBank};
use super::dispatch::{dispatch_run_steps, dispatch_size};
use super::engine::GpuEngine;
use super::error::GpuError;
use crate::engine::setup::{run_result, Prepared};
use crate::engine::shaders::shader;
use crate::metrics::bands::{BandFilters, BandState};
use crate::model::vehicle::{RunResult, VehicleModel};
use crate::model::{with_model, ModelTask};
use crate::study::plan::Plan;
use std::ops::Range;
use std::sync::{Arc, Mutex};
use std::time::Instant;

impl GpuEngine {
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
        let inputs = BatchInputs::new::<M>(plan, prepared, bank, runs.clone());
        let ((gx, gy), chunk) = dispatch_size(
            n,
            M::step_cost(&plan.study.base),
            inputs.bands,
            self.limits.max_compute_workgroups_per_dimension,
        );
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffers = Buffers::new(&self.device, &inputs, bank, &chunk);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::OutOfMemory(e.to_string()));
        }
        let bind_group = buffers.bind_group(&self.device, &self.layout);
        let mut first_dispatch = self
            .startup
            .lock()
            .expect("start-up slot")
            .first_dispatch_s
            .is_none();
        let dispatches = inputs.max_steps.div_ceil(chunk.steps);
        let per_dispatch = dispatch_run_steps(&inputs.specs, chunk.steps, dispatches);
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
        buffers.copy_to_readback(&mut encoder);
        self.queue.submit([encoder.finish()]);
        let mapped: Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>> =
            Arc::new(Mutex::new(None));
        let m = mapped.clone();
        buffers
            .readback
            .map_async(wgpu::MapMode::Read, .., move |r| {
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
        let view = buffers
            .readback
            .get_mapped_range(..)
            .map_err(|e| GpuError::Other(e.to_string()))?;
        let (finals, band_finals) = view.split_at(buffers.states_bytes as usize);
        let finals = M::states_from_bytes(finals);
        let band_finals: &[BandState<f32>] = bytemuck::cast_slice(band_finals);
        // A run that neither reached its end nor diverged was cut short by the device: an error,
        // never a silently shortened run.
        if let Some((i, (step, spec))) = finals
            .iter()
            .zip(&inputs.specs)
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
            .zip(finals.iter().zip(&inputs.specs))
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
        buffers.readback.unmap();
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
