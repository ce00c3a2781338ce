//! The adapters wgpu can see, hardware first, and what is said about each.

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
    pub(super) fn of(adapter: &wgpu::Adapter) -> Self {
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

pub(super) fn sorted_adapters() -> Vec<wgpu::Adapter> {
    let mut found = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    found.sort_by_key(|a| a.get_info().device_type == wgpu::DeviceType::Cpu);
    found
}

/// Every adapter wgpu can see, hardware first.
pub fn adapters() -> Vec<AdapterSummary> {
    sorted_adapters().iter().map(AdapterSummary::of).collect()
}
