//! Simulation time, advanced by `App::update` and read by animation systems.

use bevy_ecs::prelude::*;

/// The clock. `delta` is the time since the previous rendered frame; `elapsed` the total.
///
/// In fixed-timestep mode ([`Time::set_fixed_step`], `App::set_fixed_timestep`) the clock
/// moves in whole steps of a fixed length: `App::update(dt)` banks `dt`, each whole step
/// in the bank advances the clock, and `elapsed` is always `steps · step`. Systems that
/// integrate over time step through [`Time::substeps`], so a frame at a given time is the
/// same whatever frame rate was used to get there (30 updates of 1/30 s and 60 of 1/60 s
/// make the same 60 steps of 1/60 s).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Default)]
pub struct Time {
    delta: f32,
    elapsed: f64,
    pending: f32,
    frame: u64,
    fixed: Option<FixedStep>,
}

/// The state of fixed-timestep mode.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FixedStep {
    /// Seconds per step.
    step: f64,
    /// Time banked towards the next step.
    bank: f64,
    /// Steps taken since the mode was set.
    steps: u64,
    /// Steps banked for the next frame.
    pending_steps: u64,
    /// Steps this frame.
    frame_steps: u64,
    /// `elapsed` when the mode was set.
    origin: f64,
}

/// A bank within this share of a step counts as a whole step: time steps written as
/// `f32` fractions (1/30, 1/60) fall a rounding error short of whole multiples.
const STEP_SLACK: f64 = 1e-4;

impl Time {
    /// Seconds between the previous frame and this one.
    pub fn delta(&self) -> f32 {
        self.delta
    }

    /// Seconds since the start (as of this frame).
    pub fn elapsed(&self) -> f64 {
        self.elapsed
    }

    /// `elapsed` as `f32`, for animation formulas.
    pub fn elapsed_f32(&self) -> f32 {
        self.elapsed as f32
    }

    /// Number of frames rendered before this one.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// The fixed step in seconds, if the clock is in fixed-timestep mode.
    pub fn fixed_step(&self) -> Option<f64> {
        self.fixed.map(|f| f.step)
    }

    /// Switches fixed-timestep mode on with steps of `step` seconds (`None`: off, the
    /// default, where the clock follows every `update` exactly). Time already elapsed is
    /// kept; steps count from here.
    pub fn set_fixed_step(&mut self, step: Option<f64>) {
        self.fixed = step.map(|step| FixedStep {
            step,
            bank: 0.0,
            steps: 0,
            pending_steps: 0,
            frame_steps: 0,
            origin: self.elapsed,
        });
    }

    /// The time steps this frame covers, for systems that integrate (turn by a rate ×
    /// dt): in fixed-timestep mode one fixed step per step taken (possibly none), else
    /// `delta` once. Applying them one by one gives the same result at the same time
    /// whatever the frame rate.
    pub fn substeps(&self) -> impl Iterator<Item = f32> + use<> {
        let (dt, n) = match self.fixed {
            Some(f) => (f.step as f32, f.frame_steps),
            None => (self.delta, 1),
        };
        (0..n).map(move |_| dt)
    }

    /// Advances the clock by `dt` seconds; it takes effect at the next frame.
    pub(crate) fn advance(&mut self, dt: f32) {
        match &mut self.fixed {
            None => {
                self.pending += dt;
                self.elapsed += f64::from(dt);
            }
            Some(f) => {
                f.bank += f64::from(dt);
                let whole = (f.bank / f.step + STEP_SLACK).floor().max(0.0);
                f.bank = (f.bank - whole * f.step).max(0.0);
                f.steps += whole as u64;
                f.pending_steps += whole as u64;
                self.elapsed = f.origin + f.steps as f64 * f.step;
            }
        }
    }

    /// Starts a frame: the accumulated advance becomes `delta`.
    pub(crate) fn begin_frame(&mut self) {
        match &mut self.fixed {
            None => {
                self.delta = self.pending;
                self.pending = 0.0;
            }
            Some(f) => {
                f.frame_steps = f.pending_steps;
                f.pending_steps = 0;
                self.delta = (f.frame_steps as f64 * f.step) as f32;
            }
        }
    }

    /// Ends a frame.
    pub(crate) fn end_frame(&mut self) {
        self.frame += 1;
    }
}
