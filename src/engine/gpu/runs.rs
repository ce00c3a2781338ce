//! The structs the shaders share with the GPU engine: a run's slice of the terrain bank and its
//! spec, and a dispatch's chunk of steps (`shaders/terrain.wgsl`, `shaders/runs.wgsl`).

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
