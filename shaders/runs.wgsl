// What the entry points share: a run's description and the dispatch's chunk (twins of
// `RunSpec` and `Chunk` in src/engine/gpu/runs.rs).

struct RunSpec {
    design: u32,
    road: BankRoad,
    dt_s: f32,
    steps: u32,
    metrics_from_step: u32,
}

struct Chunk {
    runs: u32,
    steps: u32,
    row_width: u32,
    // 1.0, copied into `opaque_one` (real.wgsl).
    one: f32,
}
