// Ride comfort at the seat: ISO 2631-1 Wk weighting, VDV, MTVV, absorbed power and the NRMM
// shock measure as filter states advanced every step. Twin of src/metrics/comfort.rs.

struct Svf {
    k: f32,
    a1: f32,
    a2: f32,
    a3: f32,
    m_high: f32,
    m_band: f32,
    m_low: f32,
}

struct SvfState {
    ic1: f32,
    ic2: f32,
}

struct OnePole {
    g: f32,
    m_high: f32,
    m_low: f32,
}

struct ComfortFilters {
    wk: array<Svf, 4>,
    absorbed: Svf,
    absorbed_pole: OnePole,
    shock: array<Svf, 2>,
    mtvv_decay: f32,
    mtvv_gain: f32,
    dt_s: f32,
}

struct ComfortState {
    wk: array<SvfState, 4>,
    absorbed: SvfState,
    absorbed_pole: f32,
    shock: array<SvfState, 2>,
    samples: u32,
    aw_sq: KahanSum,
    aw_4: KahanSum,
    aw_peak: f32,
    running_ms: f32,
    running_ms_max: f32,
    power: KahanSum,
    shock_peak: f32,
}

struct SvfOut {
    y: f32,
    state: SvfState,
}

// One sample through a trapezoidal state-variable filter (the Rust twin updates in place).
fn svf_tick(f: Svf, s: SvfState, x: f32) -> SvfOut {
    let v3 = x - s.ic2;
    let v1 = f.a1 * s.ic1 + f.a2 * v3;
    let v2 = s.ic2 + f.a2 * s.ic1 + f.a3 * v3;
    let next = SvfState(v1 + v1 - s.ic1, v2 + v2 - s.ic2);
    let high = x - f.k * v1 - v2;
    return SvfOut(f.m_high * high + f.m_band * v1 + f.m_low * v2, next);
}

// One sample through a one-pole section: (output, next state).
fn one_pole_tick(f: OnePole, s: f32, x: f32) -> vec2<f32> {
    let v = (x - s) * f.g;
    let low = v + s;
    return vec2<f32>(f.m_high * (x - low) + f.m_low * low, low + v);
}

struct ComfortStep {
    state: ComfortState,
    // The Wk-weighted acceleration a_w of this step, m/s².
    aw: f32,
}

// Feeds one step's seat acceleration (the run is active); sums and peaks take it when sampled.
// Returns the new state and a_w (the Rust twin updates in place and returns a_w).
fn comfort_sample(f: ComfortFilters, c0: ComfortState, accel_mps2: f32, sampled: bool) -> ComfortStep {
    var c = c0;
    var aw = accel_mps2;
    for (var i = 0u; i < 4u; i = i + 1u) {
        let o = svf_tick(f.wk[i], c.wk[i], aw);
        aw = o.y;
        c.wk[i] = o.state;
    }
    let b = svf_tick(f.absorbed, c.absorbed, accel_mps2);
    c.absorbed = b.state;
    let ap = one_pole_tick(f.absorbed_pole, c.absorbed_pole, b.y);
    c.absorbed_pole = ap.y;
    var shock = accel_mps2;
    for (var i = 0u; i < 2u; i = i + 1u) {
        let o = svf_tick(f.shock[i], c.shock[i], shock);
        shock = o.y;
        c.shock[i] = o.state;
    }
    let aw2 = aw * aw;
    c.running_ms = f.mtvv_decay * c.running_ms + f.mtvv_gain * aw2;
    if (sampled) {
        c.samples = c.samples + 1u;
        c.aw_sq = kahan_add(c.aw_sq, aw2);
        c.aw_4 = kahan_add(c.aw_4, aw2 * aw2);
        c.aw_peak = max(c.aw_peak, abs(aw));
        c.running_ms_max = max(c.running_ms_max, c.running_ms);
        c.power = kahan_add(c.power, ap.x * ap.x);
        c.shock_peak = max(c.shock_peak, abs(shock));
    }
    return ComfortStep(c, aw);
}
