#!/usr/bin/env python3
"""The quarter-car workload of `hydrogas bench`, written as a JAX script: a peer to time the
tool's CPU engine against, and to check it against.

The model is the tool's (DESIGN §3.1–3.3, §3.6, §3.7), ported function by function from
`src/model/hsu.rs`, `src/model/control.rs`, `src/model/quarter_car/mod.rs`,
`src/terrain/mod.rs`, `src/metrics/mod.rs` and `src/real.rs`, in the same operation order;
with XLA kept from FMA contraction and algebraic rewrites (`--arithmetic tool`, the default)
it computes the tool's bits in f32 and in f64. The workload is `src/bench.rs`'s `bench_plan`:
on-off sky-hook with the ideal valve, the paper's sine course (seven 4 m waves of 0.15 m, no
lead-in, 20 m lead-out) at 40 km/h, dt = 0.5 ms, N runs with Csky evenly over 0–30 000 N s/m,
S RK4 steps each. The runs are a `vmap`ped batch, the steps a `lax.scan` under `jit` (or
`pmap` over one host device per core). The seat's comfort filters (Wk, VDV, MTVV, absorbed
power, shock) that the tool also integrates every step are not computed here.

    python3 quarter_car_jax.py --runs 4098 --steps 6000 --precision f64
    python3 quarter_car_jax.py --runs 64 --steps 2000 --precision f64 --check out.arrow
    python3 quarter_car_jax.py --runs 64 --steps 2000 --write-study study.toml
"""

import argparse
import json
import math
import os
import sys
import time
from types import SimpleNamespace

# How the runs use the cores, measured on the 2-core machine of README.md: plain `jit` (XLA's
# own threads) ran 4098 runs x 1000 steps in 2.6-3.1 s, `pmap` over two host devices in 11-13 s.
DEFAULT_PARALLEL = "jit"

# XLA's defaults contract a*b + c into FMA and rewrite a/sqrt(b) as a*rsqrt(b), a few ulp per
# step away from the tool's arithmetic, which has neither; these flags turn both off (AVX is
# the widest ISA without FMA) so that f32 and f64 compute the tool's bits.
TOOL_ARITHMETIC_XLA_FLAGS = "--xla_cpu_max_isa=AVX --xla_disable_hlo_passes=algsimp"

G_MPS2 = 9.80665  # standard gravity (DESIGN §2)
REST_VELOCITY_MPS = 1e-4  # control.rs: the laws' dead-band on velocity
RELIEF_NEWTON_ITERATIONS = 8  # hsu.rs
F64_INTEGER_BIAS = 4503599627370496.0  # 2^52, real.rs

def study_toml(runs, steps):
    """The study text `bench_plan` writes for `runs` runs of `steps` steps (`src/bench.rs`)."""
    duration_s = repr(steps * 0.0005).removesuffix(".0")  # Rust's Display of an f64
    return f"""[study]
name = "bench"
model = "quarter-car"
seed = 1
[simulation]
dt_s = 0.0005
speed_kmh = 40.0
duration_s = {duration_s}
[control]
law = "skyhook-on-off"
actuator = "ideal"
[terrain]
kind = "sine"
wavelength_m = 4.0
amplitude_m = 0.15
waves = 7
lead_in_m = 0.0
lead_out_m = 20.0
[exposure]
bands = false
[sweep]
"control.csky_ns_per_m" = {{ from = 0, to = 30000, steps = {runs} }}
"""


def cli():
    a = argparse.ArgumentParser(description="JAX peer of the quarter-car `hydrogas bench`")
    a.add_argument("--runs", type=int, default=4098, help="runs (Csky over 0-30000 N s/m)")
    a.add_argument("--steps", type=int, default=6000, help="RK4 steps of 0.5 ms per run")
    a.add_argument("--precision", choices=["f32", "f64"], default="f32")
    a.add_argument("--parallel", choices=["jit", "pmap"], default=DEFAULT_PARALLEL,
                   help=f"jit: XLA's threads; pmap: a host device per core ({DEFAULT_PARALLEL})")
    a.add_argument("--devices", type=int, default=os.cpu_count(), help="host devices for pmap")
    a.add_argument("--arithmetic", choices=["tool", "xla"], default="tool",
                   help="tool: XLA without FMA and algebraic rewrites, the tool's bits (default); "
                        "xla: XLA's defaults")
    a.add_argument("--pow", choices=["model", "libm"], default="model",
                   help="the gas law's x^n: the tool's exp2(n log2 x) (model) or XLA's pow")
    a.add_argument("--unroll", type=int, default=1, help="steps per scan iteration")
    a.add_argument("--check", metavar="RESULTS.arrow",
                   help="compare with `hydrogas run` of the same study, same precision")
    a.add_argument("--write-study", metavar="STUDY.toml", help="write the study and exit")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    return a.parse_args()


args = cli()
if args.write_study:
    with open(args.write_study, "w") as f:
        f.write(study_toml(args.runs, args.steps))
    sys.exit(0)
XLA_FLAGS = os.environ.get("XLA_FLAGS", "")
if args.arithmetic == "tool":
    XLA_FLAGS += " " + TOOL_ARITHMETIC_XLA_FLAGS
if args.parallel == "pmap":
    XLA_FLAGS += f" --xla_force_host_platform_device_count={args.devices}"
os.environ["XLA_FLAGS"] = XLA_FLAGS.strip()

import jax  # noqa: E402  (after XLA_FLAGS)

# The parameters are prepared in f64 as the tool prepares them (its static equilibrium is an
# f64 Newton), so x64 is on; an f32 run keeps every array f32.
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax import lax  # noqa: E402

# --- real.rs: the comparisons as WGSL defines them, and the model's own pow ----------------


def rmax(a, b):
    return jnp.where(a < b, b, a)


def rmin(a, b):
    return jnp.where(b < a, b, a)


def clamp(x, lo, hi):
    return rmin(rmax(x, lo), hi)


def sign(x):
    one = x.dtype.type(1)
    return jnp.where(x > 0, one, jnp.where(x < 0, -one, 0 * one))


def bits(x, t):
    return lax.bitcast_convert_type(x, t)


LOG2_E, LN_2, SQRT_2 = 1.4426950408889634, 0.6931471805599453, 1.4142135623730951


def model_log2_f32(x):
    """log2 x from the exponent bits and ln m = 2 atanh((m − 1)/(m + 1)), m ∈ [√½, √2)."""
    f = np.float32
    b = bits(x, jnp.uint32)
    e0 = ((b >> 23) & 0xFF).astype(jnp.int32) - 127
    m0 = bits((b & 0x007FFFFF) | 0x3F800000, jnp.float32)
    high = m0 > f(SQRT_2)
    m = jnp.where(high, m0 * f(0.5), m0)
    ex = jnp.where(high, e0 + 1, e0)
    t = (m - f(1)) / (m + f(1))
    t2 = t * t
    series = f(1) + t2 * (f(1) / f(3) + t2 * (f(1) / f(5) + t2 * (f(1) / f(7)
                                                             + t2 * (f(1) / f(9)))))
    return ex.astype(jnp.float32) + f(2) * t * series * f(LOG2_E)


def model_exp2_f32(y):
    """2^y = 2^k e^((y − k) ln 2), k = round(y), Taylor to g^7/7!, 2^k from its bits."""
    f = np.float32
    y = jnp.clip(y, f(-126), f(126))
    k = jnp.floor(y + f(0.5))
    g = (y - k) * f(LN_2)
    poly = f(1) + g * (f(1) + g * (f(1) / f(2) + g * (f(1) / f(6) + g * (f(1) / f(24) + g * (
        f(1) / f(120) + g * (f(1) / f(720) + g * (f(1) / f(5040))))))))
    biased = bits(k + f(127.0 + 8388608.0), jnp.uint32) & 0xFF
    return poly * bits(biased << 23, jnp.float32)


def model_pow_f32(x, e):
    """x^e = 2^(e log2 x) for x > 0: the shaders' `model_pow` (real.rs)."""
    return model_exp2_f32(e * model_log2_f32(x))


INV_ODD = [1.0 / (2 * k + 1) for k in range(11)]
INV_FACTORIAL = [1.0 / math.factorial(k) for k in range(14)]


def expm1_reduced_f64(g):
    """e^g − 1 for |g| ≤ ln2/2: Taylor to g^13/13!, Estrin's scheme."""
    c = INV_FACTORIAL
    g2 = g * g
    g4 = g2 * g2
    g8 = g4 * g4
    a = [c[2 * i + 1] + c[2 * i + 2] * g for i in range(6)]
    b0, b1, b2 = a[0] + a[1] * g2, a[2] + a[3] * g2, a[4] + a[5] * g2
    return g * ((b0 + b1 * g4) + (b2 + c[13] * g4) * g8)


def exp2_integer_f64(k):
    """2^k for an integer k held as f64, from its biased exponent bits."""
    biased = bits(k + (F64_INTEGER_BIAS + 1023.0), jnp.uint64) & 0x7FF
    return bits(biased << 52, jnp.float64)


def model_log2_f64(x):
    """log2 x: the exponent from the bits, ln m = 2 atanh t to t^21 (Estrin's scheme)."""
    b = bits(x, jnp.uint64)
    e0 = (bits(bits(jnp.float64(F64_INTEGER_BIAS), jnp.uint64) | ((b >> 52) & 0x7FF), jnp.float64)
          - (F64_INTEGER_BIAS + 1023.0))
    m0 = bits((b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000, jnp.float64)
    high = m0 > SQRT_2
    m = jnp.where(high, m0 * 0.5, m0)
    ex = jnp.where(high, e0 + 1.0, e0)
    t = (m - 1.0) / (m + 1.0)
    t2 = t * t
    c = INV_ODD
    t4 = t2 * t2
    t8 = t4 * t4
    t16 = t8 * t8
    a = [c[2 * i + 1] + c[2 * i + 2] * t2 for i in range(5)]
    series = (a[0] + a[1] * t4) + (a[2] + a[3] * t4) * t8 + a[4] * t16
    ln_m = 2.0 * t + 2.0 * t * (t2 * series)
    return ex + ln_m * LOG2_E


def model_pow_f64(x, e):
    """x^e = 2^(e log2 x) in f64, within 4 ulp of libm (real.rs `model_pow_f64`)."""
    y = jnp.clip(e * model_log2_f64(x), -1022.0, 1023.0)
    k = jnp.floor(y + 0.5)
    return (1.0 + expm1_reduced_f64((y - k) * LN_2)) * exp2_integer_f64(k)


def model_tanh(x):
    """The tool's tanh: 1 − 2/(2^(2x log2 e) + 1) in f32; from e^(−2|x|) − 1 in f64."""
    if x.dtype == jnp.float32:
        return 1 - 2 / (model_exp2_f32(2 * x * np.float32(LOG2_E)) + 1)
    u = -2.0 * jnp.minimum(jnp.abs(x), 40.0)
    k = jnp.floor(u * LOG2_E + 0.5)
    g = (u - k * 0.6931471803691238) - k * 1.9082149292705877e-10  # ln 2 in two parts
    two_k = exp2_integer_f64(k)
    em1 = two_k * expm1_reduced_f64(g) + (two_k - 1.0)
    t = -em1 / (2.0 + em1)
    return jnp.where(x < 0, -t, t)


# --- parameters: the defaults of src/study/spec, prepared as HsuParams::new etc. ----------


def orifice_conductance(area_m2, cd=0.7, rho_kg_per_m3=870.0):
    """g = C_d A sqrt(2/ρ), so that Q = g sqrt(Δp) (paper Eq. 5)."""
    return cd * area_m2 * math.sqrt(2.0 / rho_kg_per_m3)


def unit_params():
    """`HsuParams::new` of the default `[suspension]` (spec/suspension.rs), in f64."""
    arm, th_r, th_b, r, beta, rod, e = 0.56, -0.75, 0.20, 0.18, 0.9, 0.45, 0.0
    phi_r = th_r + beta
    h_r = r * math.sin(phi_r) - e
    g_port = orifice_conductance(200.0e-6)
    return dict(
        arm_length_m=arm, inv_arm_length_per_m=1.0 / arm, sin_arm_rebound=math.sin(th_r),
        cos_crank_phase=math.cos(beta), sin_crank_phase=math.sin(beta), crank_radius_m=r,
        rod_length_m=rod, piston_offset_m=e,
        piston_position_rebound_m=r * math.cos(phi_r) + math.sqrt(rod * rod - h_r * h_r),
        travel_max_m=arm * (math.sin(th_b) - math.sin(th_r)),
        piston_area_m2=math.pi * 0.07 * 0.07, precharge_pa=7.0e6, gas_volume_m3=2.47e-3,
        polytropic_index=1.4, ambient_pressure_pa=101325.0,
        g_bleed=orifice_conductance(2.0e-6), g_bump=orifice_conductance(18.0e-6),
        g_rebound=orifice_conductance(6.0e-6), g_valve_min=orifice_conductance(1.0e-6),
        g_valve_max=orifice_conductance(40.0e-6), g_port=g_port,
        inv_g_port_sq=1.0 / (g_port * g_port), g_relief_max=orifice_conductance(40.0e-6),
        relief_crack_pa=4.25e6, relief_full_pa=7.0e6, sqrt_relief_full_pa=math.sqrt(7.0e6),
        inv_relief_span_per_pa=1.0 / (7.0e6 - 4.25e6),
        bump_stop_stiffness_n_per_m=2.0e6, bump_stop_cubic_n_per_m3=2.0e9,
        rebound_stop_stiffness_n_per_m=2.0e6, rebound_stop_cubic_n_per_m3=2.0e9,
        stop_damping_ns_per_m=5000.0, seal_force_n=0.0,
        inv_friction_velocity_scale_s_per_m=1.0 / 0.01)


def cast(d, dtype):
    """R::from_f64 of every parameter: one rounding from f64."""
    return SimpleNamespace(**{k: dtype(v) for k, v in d.items()})


# --- hsu.rs ---------------------------------------------------------------------------------


def kinematics(p, travel_m):
    """sin θ = δ/L_a + sin θ_r, φ = θ + β; s(φ) = r cos φ + sqrt(l² − (r sin φ − e)²) (paper
    Eq. 1–3); x_p = s(φ_r) − s(φ), R = −s'(φ)/(L_a cos θ), extrapolated linearly on a stop."""
    travel_in = clamp(travel_m, 0, p.travel_max_m)
    sin_theta = clamp(travel_in * p.inv_arm_length_per_m + p.sin_arm_rebound, -1, 1)
    cos_theta = jnp.sqrt(1 - sin_theta * sin_theta)
    sin_phi = sin_theta * p.cos_crank_phase + cos_theta * p.sin_crank_phase
    cos_phi = cos_theta * p.cos_crank_phase - sin_theta * p.sin_crank_phase
    h = p.crank_radius_m * sin_phi - p.piston_offset_m
    root = jnp.sqrt(p.rod_length_m * p.rod_length_m - h * h)
    position_m = p.crank_radius_m * cos_phi + root
    slope_m = -p.crank_radius_m * sin_phi - h * p.crank_radius_m * cos_phi / root
    motion_ratio = -slope_m / (p.arm_length_m * cos_theta)
    compression_m = p.piston_position_rebound_m - position_m + motion_ratio * (travel_m - travel_in)
    return compression_m, motion_ratio


def gas_pressure_pa(p, compression_m, pow_fn):
    """p = p_0 (V_0/V)^n, V = V_0 − A_p x_p (polytropic)."""
    volume_m3 = p.gas_volume_m3 - p.piston_area_m2 * compression_m
    return p.precharge_pa * pow_fn(p.gas_volume_m3 / volume_m3, p.polytropic_index)


def damper_conductance(p, flow_m3ps, u):
    """Bleed ∥ check-valved bump/rebound passage ∥ g_v(u), in series with the port."""
    g_check = jnp.where(flow_m3ps > 0, p.g_bump, p.g_rebound)
    g_parallel = p.g_bleed + g_check + (p.g_valve_min + u * (p.g_valve_max - p.g_valve_min))
    return g_parallel / jnp.sqrt(1 + g_parallel * g_parallel * p.inv_g_port_sq)


def damper_pressure_drop_pa(p, flow_m3ps, g_eff):
    """Δp solving (g_eff + g_rv(Δp)) sqrt(Δp) = |Q|: closed, fully open, or Newton on
    h(y) = k y³ + (g_eff − k p_crack) y − |Q| from the bracket's top, y = sqrt(Δp)."""
    q = jnp.abs(flow_m3ps)
    y_closed = q / g_eff
    closed = y_closed * y_closed <= p.relief_crack_pa
    y_open = q / (g_eff + p.g_relief_max)
    is_open = y_open * y_open >= p.relief_full_pa
    y = rmin(y_closed, p.sqrt_relief_full_pa)
    k = p.g_relief_max * p.inv_relief_span_per_pa
    b = g_eff - k * p.relief_crack_pa
    for _ in range(RELIEF_NEWTON_ITERATIONS):
        y = y - (k * y * y * y + b * y - q) / (3 * k * y * y + b)
    y = jnp.where(closed, y_closed, jnp.where(is_open, y_open, y))
    return y * y


def unit_force(p, travel_m, rate_mps, u, pow_fn):
    """F_u = F_gas R + F_d + F_stop + F_friction on the hull; also Δp, p and stop contact."""
    compression_m, ratio = kinematics(p, travel_m)
    pressure_pa = gas_pressure_pa(p, compression_m, pow_fn)
    spring_n = (pressure_pa - p.ambient_pressure_pa) * p.piston_area_m2 * ratio
    flow_m3ps = p.piston_area_m2 * ratio * rate_mps
    dp_pa = damper_pressure_drop_pa(p, flow_m3ps, damper_conductance(p, flow_m3ps, u))
    damper_n = sign(flow_m3ps) * dp_pa * p.piston_area_m2 * ratio
    bump_m = travel_m - p.travel_max_m
    bump = (p.bump_stop_stiffness_n_per_m * bump_m
            + p.bump_stop_cubic_n_per_m3 * bump_m * bump_m * bump_m
            + p.stop_damping_ns_per_m * rate_mps)
    rebound_m = -travel_m
    rebound = (-(p.rebound_stop_stiffness_n_per_m * rebound_m
                 + p.rebound_stop_cubic_n_per_m3 * rebound_m * rebound_m * rebound_m)
               + p.stop_damping_ns_per_m * rate_mps)
    on_bump, on_rebound = bump_m > 0, rebound_m > 0
    stop_n = jnp.where(on_bump, rmax(bump, 0),
                       jnp.where(on_rebound, rmin(rebound, 0), bump.dtype.type(0)))
    total_n = spring_n + damper_n + stop_n
    if p.has_friction:  # F_c tanh(δ̇/v_ε); the tool skips it where F_c = 0
        scaled = rate_mps * p.inv_friction_velocity_scale_s_per_m
        total_n = total_n + p.seal_force_n * model_tanh(scaled)
    return total_n, damper_n, dp_pa, pressure_pa, on_bump | on_rebound


# --- control.rs: on-off sky-hook, ideal valve -----------------------------------------------


def skyhook_on_off_ideal(p, csky, travel_m, v_s, v_u):
    """c = Csky v_s/v_rel where v_s v_rel > 0 and |v_s| > 1e-4 m/s, else 0 (no force: the
    off state's c_min is 0 at the defaults); |F_des| = c |v_rel|; the valve opening that gives
    it by inverting Δp = Q²/g_eff², the port and the parallel passages. Returns (u, clipped,
    open) as `control_update` and `record_valve_limits` do."""
    v_rel = v_s - v_u
    on = (v_s * v_rel > 0) & (jnp.abs(v_s) > REST_VELOCITY_MPS)
    c = jnp.where(on, csky * v_s / v_rel, v_s.dtype.type(0))
    force_n = c * jnp.abs(v_rel)
    _, ratio = kinematics(p, travel_m)
    flow_m3ps = p.piston_area_m2 * ratio * -v_rel
    g_needed = jnp.abs(flow_m3ps) * jnp.sqrt(p.piston_area_m2 * ratio / force_n)
    g_parallel = g_needed / jnp.sqrt(1 - g_needed * g_needed * p.inv_g_port_sq)
    g_check = jnp.where(flow_m3ps > 0, p.g_bump, p.g_rebound)
    u_raw = (g_parallel - p.g_bleed - g_check - p.g_valve_min) / (p.g_valve_max - p.g_valve_min)
    is_open = (force_n <= 0) | (g_needed >= p.g_port)
    one = u_raw.dtype.type(1)
    u = jnp.where(is_open, one, clamp(u_raw, 0, one))
    u_raw = jnp.where(is_open, 2 * one, u_raw)
    opened = (force_n <= 0) & (u_raw >= 1)
    clipped = ((u_raw <= 0) | (u_raw >= 1)) & ~opened
    return u, clipped, opened


# --- terrain/mod.rs and quarter_car/mod.rs --------------------------------------------------


def sine_course(dtype, spacing_m=0.02, wavelength_m=4.0, amplitude_m=0.15, waves=7,
                lead_in_m=0.0, lead_out_m=20.0):
    """z(x) = A sin(2π s/λ) over `waves` periods from s = x − lead-in, 0 outside; sampled at
    x = i·spacing, ceil(length/spacing) + 2 samples, in f64 and then rounded."""
    n = math.ceil((lead_in_m + wavelength_m * waves + lead_out_m) / spacing_m) + 2
    z = []
    for i in range(n):
        s = i * spacing_m - lead_in_m
        z.append(0.0 if s <= 0.0 or s >= wavelength_m * waves
                 else amplitude_m * math.sin(2.0 * math.pi * s / wavelength_m))
    return np.array(z, dtype=dtype), dtype(1.0 / spacing_m)


def terrain_sample(z_m, cells_per_m, x_m):
    """(z, dz/dx) by linear interpolation of the stored samples; flat beyond the end."""
    last = z_m.shape[0] - 1
    cell = rmax(x_m * cells_per_m, 0)
    i = jnp.minimum(rmin(cell, last).astype(jnp.int32), last - 1)
    frac = rmin(cell - i.astype(cell.dtype), cell.dtype.type(1))
    z0, z1 = z_m[i], z_m[i + 1]
    beyond = cell >= last
    return (jnp.where(beyond, z_m[last], z0 + frac * (z1 - z0)),
            jnp.where(beyond, cell.dtype.type(0), (z1 - z0) * cells_per_m))


def libm_pow(x, e):
    """libm's pow, as Rust's f64::powf calls it."""
    return math.pow(float(x), float(e))


def static_travel_m(p64, load_n):
    """δ_s where the spring carries the load: safeguarded Newton on [0, δ_max] in f64, with
    libm's pow (`prepared_spring_force_n`: a design's preparation does not depend on the runs'
    arithmetic)."""
    def force(d):
        compression_m, ratio = kinematics(p64, jnp.float64(d))
        pressure = gas_pressure_pa(p64, compression_m, libm_pow)
        return float((pressure - p64.ambient_pressure_pa) * p64.piston_area_m2 * ratio)
    lo, hi = 0.0, float(p64.travel_max_m)
    d = 0.5 * (lo + hi)
    for _ in range(100):
        f = force(d) - load_n
        if abs(f) <= 1e-13 * load_n:
            break
        lo, hi = (lo, d) if f > 0.0 else (d, hi)
        h = 1e-7 * float(p64.travel_max_m)
        newton = d - f / ((force(d + h) - force(d - h)) / (2.0 * h))
        d = newton if lo < newton < hi else 0.5 * (lo + hi)
    return d


def prepare(dtype, dt_s):
    """QuarterCarParams::new of the default `[vehicle]` and `[suspension]`, and RunSetup's road
    and step: V = 40/3.6 m/s, dt, and RK4's dt/2 and dt/6 in R. Also the f64 static travel."""
    unit = unit_params()
    sprung_kg, unsprung_kg, kt, ct = 4100.0, 380.0, 3.0e6, 3000.0
    static_m = static_travel_m(cast(unit, np.float64), sprung_kg * G_MPS2)
    q = dict(unit, sprung_mass_kg=sprung_kg, unsprung_mass_kg=unsprung_kg,
             inv_sprung_mass_per_kg=1.0 / sprung_kg, inv_unsprung_mass_per_kg=1.0 / unsprung_kg,
             contact_stiffness_n_per_m=kt, contact_damping_ns_per_m=ct, gravity_mps2=G_MPS2,
             static_travel_m=static_m,
             static_contact_deflection_m=(sprung_kg + unsprung_kg) * G_MPS2 / kt,
             speed_mps=40.0 / 3.6, dt_s=dt_s)
    p = {k: dtype(v) for k, v in q.items()}
    p["road_z_m"], p["cells_per_m"] = sine_course(dtype)
    p["half_dt_s"], p["sixth_dt_s"] = dtype(0.5) * p["dt_s"], p["dt_s"] / dtype(6.0)
    p["static_contact_force_n"] = (p["sprung_mass_kg"] + p["unsprung_mass_kg"]) * p["gravity_mps2"]
    return p, static_m


def make_run(steps, metrics_from_step, pow_fn, unroll, has_friction):
    """One run as `quarter_car_advance` integrates it: per step the controller (zero-order
    hold over the step), classical RK4 with the road at t_k, t_k + dt/2, t_k+1 (t = k dt), the
    metrics sampled at the step's start (the k1 evaluation), and a stop at a non-finite state.
    The parameters come in as arguments, not constants: XLA folds chains of constant factors
    (v (k dt) / spacing into k · (v dt / spacing)), which moves a road sample across a cell."""

    def run(csky, params):
        p = SimpleNamespace(**params, has_friction=has_friction)
        dtype = p.dt_s.dtype.type

        def road(t_s):
            z, slope = terrain_sample(p.road_z_m, p.cells_per_m, p.speed_mps * t_s)
            return z, p.speed_mps * slope

        def derivative(x, road_zv, u):
            """m_s z̈_s = F_u − m_s g, m_u z̈_u = F_c − F_u − m_u g, with the unilateral
            F_c = max(0, k_t (z_r − z_u + d_t) + c_t (ż_r − ż_u)) (DESIGN §3.3)."""
            zs, vs, zu, vu = x
            travel_m = p.static_travel_m + zu - zs
            rate_mps = vu - vs
            total_n, damper_n, dp_pa, pressure_pa, stop = unit_force(p, travel_m, rate_mps, u,
                                                                     pow_fn)
            contact_n = rmax(p.contact_stiffness_n_per_m
                             * (road_zv[0] - zu + p.static_contact_deflection_m)
                             + p.contact_damping_ns_per_m * (road_zv[1] - vu), 0)
            a_s = total_n * p.inv_sprung_mass_per_kg - p.gravity_mps2
            a_u = (contact_n - total_n) * p.inv_unsprung_mass_per_kg - p.gravity_mps2
            outputs = (a_s, travel_m, rate_mps, contact_n, damper_n, dp_pa, pressure_pa, stop)
            return (vs, a_s, vu, a_u), outputs

        def kahan(s, x, m):
            """Kahan's compensated sum (kahan.rs), adding x where m."""
            y = x - s[1]
            t = s[0] + y
            return jnp.where(m, t, s[0]), jnp.where(m, (t - s[0]) - y, s[1])

        def step(carry, k):
            x, acc, live = carry
            zs, vs, zu, vu = x
            u, clipped, opened = skyhook_on_off_ideal(p, csky, p.static_travel_m + zu - zs, vs, vu)
            kr = k.astype(dtype)
            r0, rh = road(kr * p.dt_s), road((kr + dtype(0.5)) * p.dt_s)
            r1 = road((k + 1).astype(dtype) * p.dt_s)
            k1, out = derivative(x, r0, u)
            k2, _ = derivative(tuple(a + p.half_dt_s * b for a, b in zip(x, k1)), rh, u)
            k3, _ = derivative(tuple(a + p.half_dt_s * b for a, b in zip(x, k2)), rh, u)
            k4, _ = derivative(tuple(a + p.dt_s * b for a, b in zip(x, k3)), r1, u)
            nxt = tuple(a + p.sixth_dt_s * (b1 + 2 * b2 + 2 * b3 + b4)
                        for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
            a_s, travel_m, rate_mps, contact_n, damper_n, dp_pa, pressure_pa, stop = out
            m = live & (k >= metrics_from_step)
            tfs = travel_m - p.static_travel_m
            dev = contact_n - p.static_contact_force_n
            inc = lambda n, b: n + (m & b).astype(jnp.int32)  # noqa: E731
            keep = lambda new, old: jnp.where(m, new, old)  # noqa: E731
            acc = dict(
                samples=inc(acc["samples"], True),
                accel_sq=kahan(acc["accel_sq"], a_s * a_s, m),
                accel_peak=keep(rmax(acc["accel_peak"], jnp.abs(a_s)), acc["accel_peak"]),
                travel_max=keep(rmax(acc["travel_max"], tfs), acc["travel_max"]),
                travel_min=keep(rmin(acc["travel_min"], tfs), acc["travel_min"]),
                travel_sq=kahan(acc["travel_sq"], tfs * tfs, m),
                stop_samples=inc(acc["stop_samples"], stop),
                stop_contacts=inc(acc["stop_contacts"], stop & (acc["in_contact"] == 0)),
                in_contact=keep(stop.astype(jnp.int32), acc["in_contact"]),
                contact_dev_sq=kahan(acc["contact_dev_sq"], dev * dev, m),
                airborne_samples=inc(acc["airborne_samples"], contact_n <= 0),
                power=kahan(acc["power"], damper_n * rate_mps, m),
                dp_max=keep(rmax(acc["dp_max"], dp_pa), acc["dp_max"]),
                pressure_max=keep(rmax(acc["pressure_max"], pressure_pa), acc["pressure_max"]),
                clipped_samples=inc(acc["clipped_samples"], clipped),
                open_samples=inc(acc["open_samples"], opened))
            finite = live
            for v in nxt:
                finite = finite & (jnp.abs(v) <= jnp.finfo(dtype).max)
            x = tuple(jnp.where(finite, a, b) for a, b in zip(nxt, x))
            return (x, acc, finite), None

        i0, r0, k0 = jnp.int32(0), jnp.zeros((), dtype), (jnp.zeros((), dtype),) * 2
        acc = dict(samples=i0, accel_sq=k0, accel_peak=r0, travel_max=r0, travel_min=r0,
                   travel_sq=k0, stop_samples=i0, stop_contacts=i0, in_contact=i0,
                   contact_dev_sq=k0, airborne_samples=i0, power=k0, dp_max=r0,
                   pressure_max=r0, clipped_samples=i0, open_samples=i0)
        (x, acc, live), _ = lax.scan(step, ((r0,) * 4, acc, jnp.bool_(True)),
                                     jnp.arange(steps, dtype=jnp.int32), unroll=unroll)
        return {k: v[0] - v[1] if isinstance(v, tuple) else v for k, v in acc.items()}, live

    return run


def finish(acc, p):
    """`Accumulator::finish`: the metrics in f64 from the run's sums and extrema."""
    a = {k: np.asarray(v).astype(np.float64) for k, v in acc.items()}
    n = np.maximum(a["samples"], 1.0)
    static_m, travel_max_m = float(p.static_travel_m), float(p.travel_max_m)
    bump, rebound = a["travel_max"], -a["travel_min"]
    static_contact_n = float((p.sprung_mass_kg + p.unsprung_mass_kg) * p.gravity_mps2)
    return dict(
        accel_rms_mps2=np.sqrt(a["accel_sq"] / n), accel_peak_mps2=a["accel_peak"],
        sws_bump_max_m=bump, sws_rebound_max_m=rebound, sws_range_m=bump + rebound,
        sws_rms_m=np.sqrt(a["travel_sq"] / n),
        sws_used_fraction=np.maximum(bump / (travel_max_m - static_m), rebound / static_m),
        stop_time_fraction=a["stop_samples"] / n,
        contact_force_rms_ratio=np.sqrt(a["contact_dev_sq"] / n) / static_contact_n,
        airborne_fraction=a["airborne_samples"] / n, damper_power_mean_w=a["power"] / n,
        damper_dp_max_pa=a["dp_max"], gas_pressure_max_pa=a["pressure_max"],
        valve_clipped_fraction=a["clipped_samples"] / n,
        valve_open_fraction=a["open_samples"] / n, stop_contacts=a["stop_contacts"])


# Shares of the sampled steps: counts of steps on one side of a threshold, which a rounding
# difference moves by a whole step where the state crosses it. They are compared as shares (in
# f32 to a thousandth of the steps, at least one step), the others relative to their own size.
COUNTED = {"stop_time_fraction", "airborne_fraction", "valve_clipped_fraction",
           "valve_open_fraction"}


def check(path, metrics, static_m, csky64, steps, precision):
    """Per metric, the largest difference to the tool's result file of the same study."""
    import pyarrow.ipc

    def refuse(why):
        print(f"{path}: {why}", file=sys.stderr)
        sys.exit(2)

    with pyarrow.ipc.open_file(path) as f:
        t = f.read_all().sort_by("run_id")
    precision_of_file = (t.schema.metadata or {}).get(b"hydrogas.precision", b"?").decode()
    if precision_of_file != precision or t.num_rows != len(csky64):
        refuse(f"{t.num_rows} runs in {precision_of_file}, expected {len(csky64)} in {precision}")
    if not np.array_equal(t["control.csky_ns_per_m"].to_numpy(), csky64):
        refuse("its Csky values are not the sweep's")
    if set(t["status"].to_pylist()) != {"ok"} or set(t["steps"].to_pylist()) != {steps}:
        refuse(f"not every run is ok after {steps} steps")
    tolerance = 1e-9 if precision == "f64" else 1e-3
    counted_tolerance = tolerance if precision == "f64" else max(tolerance, 1.0 / steps) + 1e-12
    worst = {}
    for name, mine in dict(metrics, static_travel_m=np.full(len(csky64), static_m)).items():
        tool = t[name].to_numpy().astype(np.float64)
        scale = 1.0 if name in COUNTED else np.maximum(np.abs(tool), np.abs(mine))
        diff = np.where(scale > 0, np.abs(mine - tool) / np.where(scale > 0, scale, 1), 0.0)
        i = int(np.argmax(diff))
        limit = counted_tolerance if name in COUNTED else tolerance
        worst[name] = dict(max_diff=float(diff[i]), run=i, tool=float(tool[i]),
                           peer=float(mine[i]), ok=bool(diff[i] <= limit))
    return dict(file=path, tolerance=tolerance, counted_tolerance=counted_tolerance,
                metrics=worst, ok=all(w["ok"] for w in worst.values()))


def processor():
    try:
        with open("/proc/cpuinfo") as f:
            return next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        return "unknown"


def main():
    dtype = np.float32 if args.precision == "f32" else np.float64
    model_pow = model_pow_f32 if args.precision == "f32" else model_pow_f64
    pow_fn = {"libm": jnp.power, "model": model_pow}[args.pow]
    dt_s, duration_s = 0.0005, args.steps * 0.0005
    steps = math.ceil(duration_s / dt_s)
    p, static_m = prepare(dtype, dt_s)
    # The sweep { from = 0, to = 30000, steps = N }: from + (to − from) i/(N − 1), in f64.
    csky64 = np.array([0.0 + (30000.0 - 0.0) * (i / (args.runs - 1) if args.runs > 1 else 0.0)
                       for i in range(args.runs)])
    run = jax.vmap(make_run(steps, math.ceil(0.0 / dt_s), pow_fn, args.unroll,
                            p["seal_force_n"] > 0), in_axes=(0, None))
    csky = csky64.astype(dtype)
    if args.parallel == "pmap":
        devices = min(args.devices, jax.local_device_count())
        per = -(-args.runs // devices)
        csky = np.concatenate([csky, np.zeros(per * devices - args.runs, dtype)])
        csky = csky.reshape(devices, per)
        fn, used = jax.pmap(run, in_axes=(0, None)), f"{devices} host devices (pmap)"
    else:
        fn, used = jax.jit(run), f"1 device, XLA's threads (jit) on {os.cpu_count()} cores"
    t0 = time.perf_counter()
    compiled = fn.lower(csky, p).compile()
    t1 = time.perf_counter()
    acc, live = jax.block_until_ready(compiled(csky, p))
    t2 = time.perf_counter()
    acc = {k: np.asarray(v).reshape(-1)[: args.runs] for k, v in acc.items()}
    live = np.asarray(live).reshape(-1)[: args.runs]
    metrics = finish(acc, SimpleNamespace(**p))
    report = dict(peer="jax", jax=jax.__version__, precision=args.precision, runs=args.runs,
                  steps=steps, arithmetic=args.arithmetic, pow=args.pow,
                  parallel=args.parallel, devices=used, xla_flags=os.environ["XLA_FLAGS"],
                  processor=processor(), cores=os.cpu_count(), compile_s=t1 - t0,
                  run_s=t2 - t1, run_steps_per_s=args.runs * steps / (t2 - t1),
                  diverged=int((~live).sum()))
    if args.check:
        report["check"] = check(args.check, metrics, static_m, csky64, steps, args.precision)
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        r = report
        print(f"quarter-car peer: JAX {r['jax']}, {r['precision']}, "
              f"{r['runs']} runs x {steps} steps, "
              f"{r['arithmetic']} arithmetic, pow {r['pow']}, {used}\n"
              f"processor: {r['processor']} ({r['cores']} cores)\n"
              f"compile {r['compile_s']:.3f} s, run {r['run_s']:.3f} s (compile excluded): "
              f"{r['run_steps_per_s']:.4e} run-steps/s; {r['diverged']} diverged")
        if "check" in report:
            c = report["check"]
            print(f"check against {c['file']} (tolerance {c['tolerance']:g} relative; "
                  f"shares of steps {c['counted_tolerance']:.3g}): "
                  f"{'ok' if c['ok'] else 'FAILED'}")
            for name, w in c["metrics"].items():
                print(f"  {name:<26} {'' if w['ok'] else 'OVER '}max {w['max_diff']:.3e}  "
                      f"(run {w['run']}: tool {w['tool']:.17g}, peer {w['peer']:.17g})")
    if args.check and not report["check"]["ok"]:
        sys.exit(1)


if __name__ == "__main__":
    main()
