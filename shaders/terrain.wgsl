// Terrain lookup: twin of src/terrain/mod.rs `terrain_sample`. Profiles live one after the
// other in the bank `terrain_bank` (declared by the entry point); a road names its slice.

struct BankRoad {
    offset: u32,
    len: u32,
    cells_per_m: f32,
    speed_mps: f32,
}

fn terrain_sample(road: BankRoad, x_m: f32) -> vec2<f32> {
    let last = road.len - 1u;
    let cell = max(x_m * road.cells_per_m, 0.0);
    if (cell >= f32(last)) {
        return vec2<f32>(terrain_bank[road.offset + last], 0.0);
    }
    let i = min(u32(cell), last - 1u);
    let frac = min(cell - f32(i), 1.0);
    let z0 = terrain_bank[road.offset + i];
    let z1 = terrain_bank[road.offset + i + 1u];
    let slope = (z1 - z0) * road.cells_per_m;
    return vec2<f32>(z0 + frac * (z1 - z0), slope);
}
