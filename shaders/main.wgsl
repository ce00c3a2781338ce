// The entry point of every model: one invocation per run, advancing its state by at most
// `chunk.steps` steps per dispatch (short dispatches keep GPU watchdogs quiet); the state stays
// in `states` between dispatches. `ModelParams`, `ModelRunState` and `model_advance` name the
// model's structs and advance function (written by src/engine/shaders.rs); twin of the CPU
// engine's stop-checked loop (`advance_with_bands` in src/engine/setup.rs).

@group(0) @binding(0) var<storage, read> designs: array<ModelParams>;
@group(0) @binding(1) var<storage, read> run_specs: array<RunSpec>;
@group(0) @binding(2) var<storage, read> terrain_bank: array<f32>;
@group(0) @binding(3) var<storage, read_write> states: array<ModelRunState>;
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
    model_advance(p, spec.road, spec.dt_s, &run, step_end, spec.metrics_from_step, spec.design, &bands);
    states[i] = run;
    if (SEAT_BANDS) {
        band_states[i] = bands;
    }
}
