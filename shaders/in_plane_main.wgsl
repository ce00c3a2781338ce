// Entry point of the in-plane engine: one invocation per run, a chunk of steps per dispatch,
// the state in `states` between dispatches (as quarter_car_main.wgsl).

@group(0) @binding(0) var<storage, read> designs: array<InPlaneParams>;
@group(0) @binding(1) var<storage, read> run_specs: array<RunSpec>;
@group(0) @binding(2) var<storage, read> terrain_bank: array<f32>;
@group(0) @binding(3) var<storage, read_write> states: array<InPlaneRunState>;
@group(0) @binding(4) var<uniform> chunk: Chunk;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * chunk.row_width;
    if (i >= chunk.runs) {
        return;
    }
    opaque_one = chunk.one;
    let spec = run_specs[i];
    var run = states[i];
    if (run.step >= spec.steps || run.diverged != 0u) {
        return;
    }
    let p = designs[spec.design];
    let step_end = min(spec.steps, run.step + chunk.steps);
    var bands: BandState;
    if (SEAT_BANDS) {
        bands = band_states[i];
    }
    in_plane_advance(p, spec.road, spec.dt_s, &run, step_end, spec.metrics_from_step, spec.design, &bands);
    states[i] = run;
    if (SEAT_BANDS) {
        band_states[i] = bands;
    }
}
