//! Easing curves: maps of the unit interval onto itself (`f(0) = 0`, `f(1) = 1`) that shape
//! how a keyframe segment moves between its keys: slow in, slow out, overshoot.
//! Formulas as in Robert Penner's easing functions (the families every animation tool has).

use std::f32::consts::PI;

/// An easing curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ease {
    /// `t`.
    #[default]
    Linear,
    /// `t²`.
    InQuad,
    /// `1 − (1 − t)²`.
    OutQuad,
    /// Quadratic in, then out.
    InOutQuad,
    /// `t³`.
    InCubic,
    /// `1 − (1 − t)³`.
    OutCubic,
    /// Cubic in, then out.
    InOutCubic,
    /// `1 − cos(πt/2)`.
    InSine,
    /// `sin(πt/2)`.
    OutSine,
    /// `(1 − cos πt) / 2`.
    InOutSine,
    /// `2^(10t − 10)` (0 at 0).
    InExpo,
    /// `1 − 2^(−10t)` (1 at 1).
    OutExpo,
    /// Exponential in, then out.
    InOutExpo,
    /// Pulls back before moving (overshoots below 0).
    InBack,
    /// Overshoots past 1, then settles.
    OutBack,
    /// Back in, then out.
    InOutBack,
}

impl Ease {
    /// The curve at `t` (clamped to 0..=1).
    pub fn apply(self, t: f32) -> f32 {
        let t = t.clamp(0.0, 1.0);
        const C1: f32 = 1.70158;
        const C2: f32 = C1 * 1.525;
        const C3: f32 = C1 + 1.0;
        match self {
            Ease::Linear => t,
            Ease::InQuad => t * t,
            Ease::OutQuad => 1.0 - (1.0 - t) * (1.0 - t),
            Ease::InOutQuad => {
                if t < 0.5 {
                    2.0 * t * t
                } else {
                    1.0 - (-2.0 * t + 2.0).powi(2) / 2.0
                }
            }
            Ease::InCubic => t * t * t,
            Ease::OutCubic => 1.0 - (1.0 - t).powi(3),
            Ease::InOutCubic => {
                if t < 0.5 {
                    4.0 * t * t * t
                } else {
                    1.0 - (-2.0 * t + 2.0).powi(3) / 2.0
                }
            }
            Ease::InSine => 1.0 - (t * PI / 2.0).cos(),
            Ease::OutSine => (t * PI / 2.0).sin(),
            Ease::InOutSine => -((PI * t).cos() - 1.0) / 2.0,
            Ease::InExpo => {
                if t == 0.0 {
                    0.0
                } else {
                    2f32.powf(10.0 * t - 10.0)
                }
            }
            Ease::OutExpo => {
                if t == 1.0 {
                    1.0
                } else {
                    1.0 - 2f32.powf(-10.0 * t)
                }
            }
            Ease::InOutExpo => {
                if t == 0.0 || t == 1.0 {
                    t
                } else if t < 0.5 {
                    2f32.powf(20.0 * t - 10.0) / 2.0
                } else {
                    (2.0 - 2f32.powf(-20.0 * t + 10.0)) / 2.0
                }
            }
            Ease::InBack => C3 * t * t * t - C1 * t * t,
            Ease::OutBack => 1.0 + C3 * (t - 1.0).powi(3) + C1 * (t - 1.0).powi(2),
            Ease::InOutBack => {
                if t < 0.5 {
                    (2.0 * t).powi(2) * ((C2 + 1.0) * 2.0 * t - C2) / 2.0
                } else {
                    ((2.0 * t - 2.0).powi(2) * ((C2 + 1.0) * (t * 2.0 - 2.0) + C2) + 2.0) / 2.0
                }
            }
        }
    }

    /// Every curve, for tests and pickers.
    pub const ALL: [Ease; 16] = [
        Ease::Linear,
        Ease::InQuad,
        Ease::OutQuad,
        Ease::InOutQuad,
        Ease::InCubic,
        Ease::OutCubic,
        Ease::InOutCubic,
        Ease::InSine,
        Ease::OutSine,
        Ease::InOutSine,
        Ease::InExpo,
        Ease::OutExpo,
        Ease::InOutExpo,
        Ease::InBack,
        Ease::OutBack,
        Ease::InOutBack,
    ];
}
