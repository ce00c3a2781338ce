//! `hydrogas info`: the GPU adapters wgpu sees and the CPU engine's resources.

use super::thread_pool;
use hydrogas::engine::gpu::{adapters, pipeline_cache_dir, PIPELINE_CACHE_DIR_ENV};
use hydrogas::error::Result;

pub fn info(threads: Option<usize>) -> Result<()> {
    let list = adapters();
    if list.is_empty() {
        println!("gpu adapters: none (the GPU engine needs a Vulkan, Metal or DX12 adapter; lavapipe is one)");
    }
    for (i, a) in list.iter().enumerate() {
        println!("gpu adapter {i}: {}", a.name);
        println!(
            "  type {}, backend {}, driver {}",
            a.device_type, a.backend, a.driver
        );
        println!("  SHADER_F64 {}", if a.shader_f64 { "yes" } else { "no" });
        println!(
            "  max storage binding {} B, workgroups per dimension {}, invocations per workgroup {}",
            a.max_storage_buffer_binding_size,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup
        );
    }
    match pipeline_cache_dir() {
        Some(dir) => println!(
            "gpu pipeline cache: {} ({PIPELINE_CACHE_DIR_ENV} moves it; empty or off: none)",
            dir.display()
        ),
        None => println!(
            "gpu pipeline cache: off ({PIPELINE_CACHE_DIR_ENV} empty or off, or no cache directory)"
        ),
    }
    let pool = thread_pool(threads)?;
    let width = hydrogas::engine::lanes::LaneWidth::detect();
    println!(
        "cpu engine: {} threads (rayon); f32 runs {} per lane group, {}",
        pool.current_num_threads(),
        width.lanes(),
        match width {
            hydrogas::engine::lanes::LaneWidth::Avx512 => {
                "compiled for AVX-512 (one 512-bit register per group)"
            }
            hydrogas::engine::lanes::LaneWidth::Avx2 => {
                "compiled for AVX2 (one 256-bit register per group)"
            }
            hydrogas::engine::lanes::LaneWidth::Portable => {
                "without AVX2 (the compiler's baseline vectors)"
            }
        }
    );
    Ok(())
}
