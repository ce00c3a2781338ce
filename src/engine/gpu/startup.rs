//! Where the GPU engine's start-up went, and what the pipeline cache did.

use super::cache::CacheUse;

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
