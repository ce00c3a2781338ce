// Per-run metric accumulation: twin of src/metrics/mod.rs.

struct Sample {
    accel_mps2: f32,
    travel_from_static_m: f32,
    stop_contact: bool,
    contact_force_n: f32,
    damper_power_w: f32,
    damper_dp_pa: f32,
    gas_pressure_pa: f32,
    valve_clipped: bool,
    valve_open: bool,
}

struct Accumulator {
    samples: u32,
    accel_sq: KahanSum,
    accel_peak: f32,
    travel_max: f32,
    travel_min: f32,
    travel_sq: KahanSum,
    stop_contacts: u32,
    stop_samples: u32,
    in_contact: u32,
    contact_dev_sq: KahanSum,
    airborne_samples: u32,
    power: KahanSum,
    dp_max: f32,
    pressure_max: f32,
    clipped_samples: u32,
    open_samples: u32,
}

fn accumulator_sample(a: ptr<function, Accumulator>, s: Sample, static_contact_force_n: f32) {
    (*a).samples = (*a).samples + 1u;
    (*a).accel_sq = kahan_add((*a).accel_sq, s.accel_mps2 * s.accel_mps2);
    (*a).accel_peak = max((*a).accel_peak, abs(s.accel_mps2));
    (*a).travel_max = max((*a).travel_max, s.travel_from_static_m);
    (*a).travel_min = min((*a).travel_min, s.travel_from_static_m);
    (*a).travel_sq = kahan_add((*a).travel_sq, s.travel_from_static_m * s.travel_from_static_m);
    if (s.stop_contact) {
        (*a).stop_samples = (*a).stop_samples + 1u;
        if ((*a).in_contact == 0u) {
            (*a).stop_contacts = (*a).stop_contacts + 1u;
        }
    }
    (*a).in_contact = u32(s.stop_contact);
    let dev = s.contact_force_n - static_contact_force_n;
    (*a).contact_dev_sq = kahan_add((*a).contact_dev_sq, dev * dev);
    if (s.contact_force_n <= 0.0) {
        (*a).airborne_samples = (*a).airborne_samples + 1u;
    }
    (*a).power = kahan_add((*a).power, s.damper_power_w);
    (*a).dp_max = max((*a).dp_max, s.damper_dp_pa);
    (*a).pressure_max = max((*a).pressure_max, s.gas_pressure_pa);
    if (s.valve_clipped) {
        (*a).clipped_samples = (*a).clipped_samples + 1u;
    }
    if (s.valve_open) {
        (*a).open_samples = (*a).open_samples + 1u;
    }
}
