//! A digital twin of the arm, for testing live control without hardware (`ancf follow
//! --twin REAL.toml`).
//!
//! The twin is a *different* robot (the "real" arm: its own EI, chamber coefficients,
//! perhaps an unmodelled payload) driven by the pressures the board puts out. Between
//! measurements the regulators' pressures follow the board's setpoints through a
//! first-order lag (time constant τ; an SMC ITV1050 is about 0.1 s; τ = 0 applies them at
//! once), integrated exactly for a piecewise-constant setpoint:
//! `p ← u + (p − u)·e^(−Δt/τ)`. The arm is quasi-static: at each measurement it is the
//! equilibrium of the lagged pressures (a forward solve warm-started from the last one, so
//! it stays on its branch). A "measured" tip adds motion-capture noise: independent normal
//! errors of the given standard deviation on x and y, from a seeded generator, so runs
//! repeat exactly.
//!
//! The twin applies the signed setpoints the board accepted, quantised to the board's
//! 0.1 kPa. Optionally it models the solenoid valves' switch (`--twin-switch-ms`, default 0:
//! none): when a section's setpoint changes sign, the other chamber's valve has to open
//! (and the first one vent) before pressure builds again, so for the dead time that
//! section's regulator input is 0 (the chamber pressure decays through the lag towards 0;
//! with τ = 0 it is 0), then the new setpoint applies. The chamber a section is on is the
//! sign of its last non-zero setpoint; a zero setpoint switches nothing, and a sign change
//! during a switch restarts it. (The real board vents a section for about 0.3 s when its
//! sign changes, its chamber-switching sequence.)

use std::sync::Arc;

use ancf_core::MAX_SECTIONS;

use crate::error::{Error, Result};
use crate::forward::{Actuation, ForwardRequest};
use crate::input::Names;
use crate::model::{Model, Sol};

/// How the twin behaves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwinOptions {
    /// Payload the real arm carries that the controller's model does not know, kg.
    pub payload_kg: f64,
    /// Regulator time constant, s (0: pressures apply at once).
    pub tau_s: f64,
    /// Standard deviation of the measurement noise on each of x and y, m.
    pub noise_m: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Chamber-switch dead time, s: a section whose setpoint changes sign gets 0 for this
    /// long, then the new setpoint (0: switching is instantaneous).
    pub switch_s: f64,
}

impl Default for TwinOptions {
    fn default() -> Self {
        TwinOptions {
            payload_kg: 0.0,
            tau_s: 0.0,
            noise_m: 0.0,
            seed: 1,
            switch_s: 0.0,
        }
    }
}

/// The simulated arm: its lagged pressures, its equilibrium and its noise generator.
#[derive(Debug)]
pub struct Twin {
    model: Arc<Model>,
    opts: TwinOptions,
    pressures_kpa: [f64; MAX_SECTIONS],
    /// The chamber each section is on: the sign of its last non-zero setpoint (0: none yet).
    chamber: [i8; MAX_SECTIONS],
    /// What is left of each section's chamber switch, s.
    switch_left_s: [f64; MAX_SECTIONS],
    solution: Sol,
    rng: u64,
}

impl Twin {
    /// A twin at rest (vented) on `model` (the real arm's robot file).
    pub fn new(model: Arc<Model>, opts: TwinOptions) -> Result<Self> {
        if !(opts.payload_kg.is_finite() && opts.payload_kg >= 0.0) {
            return Err(Error::invalid(format!(
                "--twin-payload-kg: {} kg; give a mass of 0 or more",
                opts.payload_kg
            )));
        }
        if !(opts.tau_s.is_finite() && opts.tau_s >= 0.0) {
            return Err(Error::invalid(format!(
                "--twin-tau-s: {} s; give a time constant of 0 or more",
                opts.tau_s
            )));
        }
        if !(opts.noise_m.is_finite() && opts.noise_m >= 0.0) {
            return Err(Error::invalid(format!(
                "--twin-noise-mm: {} mm; give a standard deviation of 0 or more",
                opts.noise_m * 1e3
            )));
        }
        if !(opts.switch_s.is_finite() && opts.switch_s >= 0.0) {
            return Err(Error::invalid(format!(
                "--twin-switch-ms: {} ms; give a dead time of 0 or more",
                opts.switch_s * 1e3
            )));
        }
        let s = model.sections();
        let zeros = [0.0; MAX_SECTIONS];
        let req = ForwardRequest::new(Actuation::PressuresKpa(&zeros[..s]), Names::Flags)
            .with_payload_kg(opts.payload_kg);
        let solution = model
            .forward(&req)
            .map_err(|e| e.context("twin at rest"))?
            .solution;
        Ok(Twin {
            model,
            opts,
            pressures_kpa: zeros,
            chamber: [0; MAX_SECTIONS],
            switch_left_s: [0.0; MAX_SECTIONS],
            solution,
            rng: opts.seed ^ 0x9E37_79B9_7F4A_7C15,
        })
    }

    /// Sections of the twin.
    pub fn sections(&self) -> usize {
        self.model.sections()
    }

    /// Lets `dt_s` pass with the board's setpoints `setpoint_kpa` (signed kPa, one per
    /// section) held, then finds the arm's equilibrium.
    pub fn advance(&mut self, dt_s: f64, setpoint_kpa: &[f64]) -> Result<()> {
        let s = self.sections();
        if setpoint_kpa.len() != s {
            return Err(Error::invalid(format!(
                "twin: {} pressures for {s} sections",
                setpoint_kpa.len()
            )));
        }
        let dt_s = dt_s.max(0.0);
        for (i, &u) in setpoint_kpa.iter().enumerate() {
            let sign = if u > 0.0 {
                1
            } else if u < 0.0 {
                -1
            } else {
                0
            };
            if sign != 0 && sign != self.chamber[i] {
                if self.chamber[i] != 0 {
                    self.switch_left_s[i] = self.opts.switch_s;
                }
                self.chamber[i] = sign;
            }
            // The lag, exact for a piecewise-constant input: 0 for what is left of the
            // switch within this step, then the setpoint (no split at all without a switch,
            // so a zero dead time changes nothing).
            // A switch that ends within a nanosecond of the step's end ends with it (the
            // steps' sum need not hit the dead time exactly).
            let left = self.switch_left_s[i];
            let dead = if left <= 0.0 {
                0.0
            } else if left >= dt_s - 1e-9 {
                dt_s
            } else {
                left
            };
            self.switch_left_s[i] = if left > dt_s + 1e-9 { left - dt_s } else { 0.0 };
            let live = dt_s - dead;
            let (keep_dead, keep_live) = (self.keep(dead), self.keep(live));
            let p = &mut self.pressures_kpa[i];
            if dead > 0.0 {
                *p *= keep_dead;
            }
            if dead == 0.0 || live > 0.0 {
                *p = u + (*p - u) * keep_live;
            }
        }
        let mut req = ForwardRequest::new(
            Actuation::PressuresKpa(&self.pressures_kpa[..s]),
            Names::Flags,
        )
        .with_payload_kg(self.opts.payload_kg);
        req.start = Some(&self.solution);
        let warm = self.model.forward(&req);
        let solved = match warm {
            Ok(f) => f,
            Err(_) => {
                req.start = None;
                self.model.forward(&req).map_err(|e| e.context("twin"))?
            }
        };
        self.solution = solved.solution;
        Ok(())
    }

    /// The lag's factor `e^(−t/τ)` over `t` s (0 without a lag).
    fn keep(&self, t_s: f64) -> f64 {
        if self.opts.tau_s > 0.0 {
            (-t_s / self.opts.tau_s).exp()
        } else {
            0.0
        }
    }

    /// The pressures the regulators put into the chambers now, kPa.
    pub fn pressures_kpa(&self) -> &[f64] {
        &self.pressures_kpa[..self.sections()]
    }

    /// The arm's true tip position, m.
    pub fn true_tip_m(&self) -> [f64; 2] {
        let t = self.solution.tip();
        [t.x_m, t.y_m]
    }

    /// A measurement of the tip: the true tip plus the noise, m.
    pub fn measure(&mut self) -> [f64; 2] {
        let [x, y] = self.true_tip_m();
        if self.opts.noise_m == 0.0 {
            return [x, y];
        }
        let (nx, ny) = self.normal_pair();
        [x + self.opts.noise_m * nx, y + self.opts.noise_m * ny]
    }

    /// Two independent standard normal numbers (Box–Muller on splitmix64).
    fn normal_pair(&mut self) -> (f64, f64) {
        let mut uniform = || {
            self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.rng;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u1, u2) = (uniform(), uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        (r * a.cos(), r * a.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::Robot;

    fn twin(opts: TwinOptions) -> Twin {
        Twin::new(Model::new(Robot::paper()).unwrap(), opts).unwrap()
    }

    #[test]
    fn without_lag_the_twin_is_the_forward_solve() {
        let mut t = twin(TwinOptions::default());
        t.advance(0.01, &[120.0, -80.0]).unwrap();
        let m = Model::new(Robot::paper()).unwrap();
        let f = m
            .forward(&ForwardRequest::new(
                Actuation::PressuresKpa(&[120.0, -80.0]),
                Names::Keys,
            ))
            .unwrap();
        let tip = f.solution.tip();
        let [x, y] = t.true_tip_m();
        assert!((x - tip.x_m).abs() < 1e-9 && (y - tip.y_m).abs() < 1e-9);
        assert_eq!(t.measure(), t.true_tip_m());
    }

    #[test]
    fn the_lag_is_first_order() {
        let mut t = twin(TwinOptions {
            tau_s: 0.1,
            ..TwinOptions::default()
        });
        t.advance(0.1, &[100.0, 0.0]).unwrap();
        let expect = 100.0 * (1.0 - (-1.0f64).exp());
        assert!((t.pressures_kpa()[0] - expect).abs() < 1e-9);
        // Two half steps are one whole step.
        let mut u = twin(TwinOptions {
            tau_s: 0.1,
            ..TwinOptions::default()
        });
        u.advance(0.05, &[100.0, 0.0]).unwrap();
        u.advance(0.05, &[100.0, 0.0]).unwrap();
        assert!((u.pressures_kpa()[0] - expect).abs() < 1e-9);
    }

    #[test]
    fn a_sign_change_holds_the_section_at_zero_for_the_dead_time() {
        // Hand-computed: τ = 0.1 s, a 50 ms switch.
        let mut t = twin(TwinOptions {
            tau_s: 0.1,
            switch_s: 0.05,
            ..TwinOptions::default()
        });
        let e = |x: f64| x.exp();
        // From rest: no valve to switch, the lag only (section 2 stays at 0 all along).
        t.advance(0.1, &[100.0, 0.0]).unwrap();
        let p0 = 100.0 * (1.0 - e(-1.0));
        assert!((t.pressures_kpa()[0] - p0).abs() < 1e-12);
        // The sign changes: 50 ms of input 0, then 50 ms of −50 kPa.
        t.advance(0.1, &[-50.0, 0.0]).unwrap();
        let p1 = p0 * e(-0.5);
        let p2 = -50.0 + (p1 + 50.0) * e(-0.5);
        assert!(
            (t.pressures_kpa()[0] - p2).abs() < 1e-12,
            "{:?}",
            t.pressures_kpa()
        );
        // The switch is over: the lag alone.
        t.advance(0.02, &[-50.0, 0.0]).unwrap();
        let p3 = -50.0 + (p2 + 50.0) * e(-0.2);
        assert!((t.pressures_kpa()[0] - p3).abs() < 1e-12);
        assert_eq!(t.pressures_kpa()[1], 0.0);
    }

    #[test]
    fn without_lag_the_dead_time_spans_steps_and_restarts() {
        let mut t = twin(TwinOptions {
            switch_s: 0.03,
            ..TwinOptions::default()
        });
        let mut trace = Vec::new();
        for u in [
            80.0, 80.0, -40.0, -40.0, -40.0, -40.0, 0.0, -40.0, 60.0, -40.0, -40.0, -40.0, -40.0,
        ] {
            t.advance(0.01, &[u, 0.0]).unwrap();
            trace.push(t.pressures_kpa()[0]);
        }
        // + at once from rest; the switch to − holds 0 for three 10 ms steps; a zero setpoint
        // switches nothing (the chamber stays −); + then − again restarts the switch.
        let expect = [
            80.0, 80.0, 0.0, 0.0, 0.0, -40.0, 0.0, -40.0, 0.0, 0.0, 0.0, 0.0, -40.0,
        ];
        assert_eq!(trace, expect);
        // And the arm is the forward solve of the held pressures: vented at a held 0.
        let m = Model::new(Robot::paper()).unwrap();
        let f = m
            .forward(&ForwardRequest::new(
                Actuation::PressuresKpa(&[-40.0, 0.0]),
                Names::Keys,
            ))
            .unwrap();
        let tip = f.solution.tip();
        let [x, y] = t.true_tip_m();
        assert!((x - tip.x_m).abs() < 1e-9 && (y - tip.y_m).abs() < 1e-9);
    }

    #[test]
    fn a_zero_dead_time_changes_nothing() {
        let opts = TwinOptions {
            tau_s: 0.07,
            ..TwinOptions::default()
        };
        let (mut a, mut b) = (twin(opts), twin(opts));
        for (k, u) in [[90.0, -30.0], [-60.0, 40.0], [0.0, -20.0], [75.5, 10.0]]
            .iter()
            .enumerate()
        {
            let dt = 0.01 * (k + 1) as f64;
            a.advance(dt, u).unwrap();
            // The old formula, written out.
            let keep = (-dt / 0.07f64).exp();
            for (p, u) in b.pressures_kpa[..2].iter_mut().zip(u) {
                *p = u + (*p - u) * keep;
            }
            assert_eq!(a.pressures_kpa(), &b.pressures_kpa[..2]);
        }
    }

    #[test]
    fn noise_has_the_given_spread_and_repeats() {
        let opts = TwinOptions {
            noise_m: 2e-4,
            seed: 7,
            ..TwinOptions::default()
        };
        let (mut a, mut b) = (twin(opts), twin(opts));
        let truth = a.true_tip_m();
        let n = 20_000;
        let mut sq = 0.0;
        for _ in 0..n {
            let m = a.measure();
            assert_eq!(m, b.measure());
            sq += (m[0] - truth[0]).powi(2) + (m[1] - truth[1]).powi(2);
        }
        let sd = (sq / (2 * n) as f64).sqrt();
        assert!((sd - 2e-4).abs() < 5e-6, "{sd}");
    }

    #[test]
    fn bad_options_are_refused() {
        let m = Model::new(Robot::paper()).unwrap();
        for opts in [
            TwinOptions {
                tau_s: -1.0,
                ..TwinOptions::default()
            },
            TwinOptions {
                noise_m: f64::NAN,
                ..TwinOptions::default()
            },
            TwinOptions {
                payload_kg: -0.1,
                ..TwinOptions::default()
            },
            TwinOptions {
                switch_s: -0.01,
                ..TwinOptions::default()
            },
            TwinOptions {
                switch_s: f64::INFINITY,
                ..TwinOptions::default()
            },
        ] {
            assert!(Twin::new(m.clone(), opts).is_err());
        }
    }
}
