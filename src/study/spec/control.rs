//! `[control]`: the semi-active law, the actuator and the PID valve (DESIGN §3.2).

use super::range::Checker;
use serde::{Deserialize, Serialize};

/// Semi-active control law (DESIGN §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    Passive,
    SkyhookOnOff,
    SkyhookContinuous,
    Groundhook,
    Hybrid,
    Add,
    ShAdd,
}

/// How the valve delivers the desired force (DESIGN §3.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Actuator {
    Ideal,
    PidValve,
}

/// `[control]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    pub law: Law,
    pub actuator: Actuator,
    /// Valve opening of the passive unit (and minimum-damping fallback is u = 1).
    pub u_passive: f64,
    /// Sky-hook gain, N s/m (paper: 15000).
    pub csky_ns_per_m: f64,
    /// Ground-hook gain, N s/m.
    pub cground_ns_per_m: f64,
    /// Hybrid blend α: 1 is pure sky-hook, 0 pure ground-hook.
    pub hybrid_alpha: f64,
    /// Lower clip of the requested damping coefficient, N s/m.
    pub c_min_ns_per_m: f64,
    /// Upper clip, and the "on" value of ADD and SH-ADD, N s/m.
    pub c_max_ns_per_m: f64,
    /// SH-ADD crossover frequency α, rad/s.
    pub sh_add_crossover_rad_per_s: f64,
    pub pid: Pid,
}

impl Default for Control {
    fn default() -> Self {
        Control {
            law: Law::Passive,
            actuator: Actuator::Ideal,
            u_passive: 0.5,
            csky_ns_per_m: 15_000.0,
            cground_ns_per_m: 15_000.0,
            hybrid_alpha: 0.5,
            c_min_ns_per_m: 0.0,
            c_max_ns_per_m: 60_000.0,
            // Near the body mode of the default unit (about 1.1 Hz).
            sh_add_crossover_rad_per_s: 7.0,
            pid: Pid::default(),
        }
    }
}

/// `[control.pid]`: the PID valve actuator.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pid {
    /// Proportional gain on the normalised force error.
    pub kp: f64,
    /// Integral gain, 1/s.
    pub ki: f64,
    /// Derivative gain, s.
    pub kd: f64,
    /// Feed-forward opening u_ff.
    pub u_ff: f64,
    /// Controller sample rate, Hz (zero-order hold between samples).
    pub sample_rate_hz: f64,
    /// First-order valve time constant τ_v, s.
    pub valve_time_constant_s: f64,
    /// Force that normalises the error, N.
    pub force_ref_n: f64,
}

impl Default for Pid {
    fn default() -> Self {
        Pid {
            kp: 2.0,
            ki: 20.0,
            kd: 0.0,
            u_ff: 0.5,
            sample_rate_hz: 500.0,
            // Proportional damper valves respond in 5–20 ms.
            valve_time_constant_s: 0.01,
            force_ref_n: 10_000.0,
        }
    }
}

impl Control {
    /// Checks the law's gains and the PID valve against their physical ranges (in the order [`Model::validate`](super::Model::validate) reports
    /// them).
    pub(super) fn check(&self, c: &mut Checker) {
        let k = self;
        c.unit_interval("control.u_passive", k.u_passive);
        c.non_negative("control.csky_ns_per_m", k.csky_ns_per_m, "damping in N s/m");
        c.non_negative(
            "control.cground_ns_per_m",
            k.cground_ns_per_m,
            "damping in N s/m",
        );
        c.unit_interval("control.hybrid_alpha", k.hybrid_alpha);
        c.non_negative(
            "control.c_min_ns_per_m",
            k.c_min_ns_per_m,
            "damping in N s/m",
        );
        c.check(
            "control.c_max_ns_per_m",
            k.c_max_ns_per_m,
            k.c_max_ns_per_m >= k.c_min_ns_per_m,
            "a damping at least c_min_ns_per_m",
        );
        c.non_negative(
            "control.sh_add_crossover_rad_per_s",
            k.sh_add_crossover_rad_per_s,
            "frequency in rad/s",
        );
        let p = &k.pid;
        c.non_negative("control.pid.kp", p.kp, "gain");
        c.non_negative("control.pid.ki", p.ki, "gain in 1/s");
        c.non_negative("control.pid.kd", p.kd, "gain in s");
        c.unit_interval("control.pid.u_ff", p.u_ff);
        c.positive("control.pid.sample_rate_hz", p.sample_rate_hz, "rate in Hz");
        c.positive(
            "control.pid.valve_time_constant_s",
            p.valve_time_constant_s,
            "time in s",
        );
        c.positive("control.pid.force_ref_n", p.force_ref_n, "force in N");
    }
}
