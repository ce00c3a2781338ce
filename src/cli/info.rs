//! `hydrogas info`: the GPU adapters wgpu sees and the CPU engine's resources.

use super::common::{print_json, thread_pool};
use hydrogas::engine::gpu::{adapters, pipeline_cache_dir, AdapterSummary, PIPELINE_CACHE_DIR_ENV};
use hydrogas::engine::lanes::LaneWidth;
use hydrogas::error::Result;

/// What `hydrogas info` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Worker threads (default: all cores; at most four per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the adapters and the CPU engine as one JSON object.
    #[arg(long)]
    json: bool,
}

/// What `info` reports, as `--json` prints it.
#[derive(serde::Serialize)]
struct Info {
    gpu_adapters: Vec<AdapterSummary>,
    /// The pipeline cache's directory, None when off.
    gpu_pipeline_cache: Option<std::path::PathBuf>,
    cpu_threads: usize,
    /// f32 and f64 runs per lane group of the CPU engine.
    cpu_lanes: usize,
    cpu_lanes_f64: usize,
    cpu_lane_width: String,
}

pub fn info(a: &Args) -> Result<()> {
    let gpu_adapters = super::quiet::without_driver_messages(super::quiet::on(), adapters);
    let pool = thread_pool(a.threads)?;
    let width = LaneWidth::detect();
    let info = Info {
        gpu_adapters,
        gpu_pipeline_cache: pipeline_cache_dir(),
        cpu_threads: pool.current_num_threads(),
        cpu_lanes: width.lanes::<f32>(),
        cpu_lanes_f64: width.lanes::<f64>(),
        cpu_lane_width: width.describe(),
    };
    if a.json {
        return print_json(&info);
    }
    if info.gpu_adapters.is_empty() {
        say!("gpu adapters: none (the GPU engine needs a Vulkan, Metal or DX12 adapter; lavapipe is one)");
    }
    for (i, a) in info.gpu_adapters.iter().enumerate() {
        say!("gpu adapter {i}: {}", a.name);
        say!(
            "  type {}, backend {}, driver {}",
            a.device_type,
            a.backend,
            a.driver
        );
        say!("  SHADER_F64 {}", if a.shader_f64 { "yes" } else { "no" });
        say!(
            "  max storage binding {} B, workgroups per dimension {}, invocations per workgroup {}",
            a.max_storage_buffer_binding_size,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup
        );
    }
    match &info.gpu_pipeline_cache {
        Some(dir) => say!(
            "gpu pipeline cache: {} ({PIPELINE_CACHE_DIR_ENV} moves it; empty or off: none)",
            dir.display()
        ),
        None => say!(
            "gpu pipeline cache: off ({PIPELINE_CACHE_DIR_ENV} empty or off, or no cache directory)"
        ),
    }
    say!(
        "cpu engine: {} threads (rayon); f32 runs {} per lane group, f64 runs {}, {}",
        info.cpu_threads,
        info.cpu_lanes,
        info.cpu_lanes_f64,
        match width {
            LaneWidth::Avx512 => "compiled for AVX-512 (one 512-bit register per value)",
            LaneWidth::Avx2 =>
                "compiled for AVX2 (one 256-bit register per f32 value, two per f64)",
            LaneWidth::Portable => "without AVX2 (the compiler's baseline vectors)",
        }
    );
    Ok(())
}
