//! The GPU engine's pipelines, one per model and `SEAT_BANDS`, each compiled when a run first
//! needs it, through its file in the pipeline cache when there is one.

use super::cache::CacheFile;
use super::engine::GpuEngine;
use super::error::GpuError;
use std::time::Instant;

impl GpuEngine {
    /// The pipeline of shader `label` (from `source`) with `SEAT_BANDS` set to `bands`,
    /// compiled the first time a run asks for it.
    pub(super) fn pipeline(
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
            .map(|dir| CacheFile::new(dir, &self.info, &name, &source, &constants));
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
}
