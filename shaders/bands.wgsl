// The seat's 1/3-octave bands, 1 to 80 Hz, unweighted and Wk-weighted: three bilinear band-pass
// sections per band (a third-order Butterworth), advanced every step. Twin of
// src/metrics/bands.rs.

struct BandFilters {
    sections: array<array<Svf, 3>, 20>,
}

struct BandState {
    raw: array<array<SvfState, 3>, 20>,
    weighted: array<array<SvfState, 3>, 20>,
    raw_sq: array<KahanSum, 20>,
    weighted_sq: array<KahanSum, 20>,
    samples: u32,
}

// Whether the runs carry band filters (`[exposure] bands`): the engine sets it per pipeline.
// Every pipeline shares one bind-group layout, so when it is false the two band buffers hold one
// zeroed element each, which the pipeline never reads.
override SEAT_BANDS: bool = false;

@group(0) @binding(5) var<storage, read> band_filters: array<BandFilters>;
@group(0) @binding(6) var<storage, read_write> band_states: array<BandState>;

// Feeds one step's seat acceleration and its weighted a_w to design `design`'s bands (the run is
// active); the band sums take the sample when sampled. The Rust twin takes the filters by
// reference; here they are read in place from `band_filters`.
fn bands_sample(design: u32, b: ptr<function, BandState>, accel_mps2: f32, aw_mps2: f32, sampled: bool) {
    for (var k = 0u; k < 20u; k = k + 1u) {
        var y = accel_mps2;
        var yw = aw_mps2;
        for (var j = 0u; j < 3u; j = j + 1u) {
            let f = band_filters[design].sections[k][j];
            let o = svf_tick(f, (*b).raw[k][j], y);
            y = o.y;
            (*b).raw[k][j] = o.state;
            let ow = svf_tick(f, (*b).weighted[k][j], yw);
            yw = ow.y;
            (*b).weighted[k][j] = ow.state;
        }
        if (sampled) {
            (*b).raw_sq[k] = kahan_add((*b).raw_sq[k], y * y);
            (*b).weighted_sq[k] = kahan_add((*b).weighted_sq[k], yw * yw);
        }
    }
    if (sampled) {
        (*b).samples = (*b).samples + 1u;
    }
}
