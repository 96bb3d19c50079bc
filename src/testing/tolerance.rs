//! How far an image may be from its reference: a list of bounds, every one of which must
//! hold. The names (`exact`, `max_channel`, `pixels_over`, `flip_mean`, `and`) are a public
//! contract: tests outside this repository use them.

use limner_engine::{LimnerError, Result};
use std::fmt;

/// One bound of a [`Tolerance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// Every channel of every pixel equal.
    Exact,
    /// The largest per-channel difference (over R, G, B and A) is at most this.
    MaxChannel(u8),
    /// At most `share` (0..=1) of the pixels have a channel differing by more than
    /// `threshold`.
    PixelsOver {
        /// Per-channel difference a pixel may have and still count as equal.
        threshold: u8,
        /// Largest allowed share of pixels over the threshold.
        share: f64,
    },
    /// The mean ꟻLIP error (NVIDIA's perceptual metric, 0 = identical, 1 = opposite; of
    /// the RGB channels) is at most this.
    FlipMean(f32),
}

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Bound::Exact => f.write_str("exact"),
            Bound::MaxChannel(m) => write!(f, "max_channel({m})"),
            Bound::PixelsOver { threshold, share } => {
                write!(f, "pixels_over({threshold}, {share})")
            }
            Bound::FlipMean(m) => write!(f, "flip_mean({m})"),
        }
    }
}

/// The bounds an image comparison must meet, all of them (`a.and(b)`). Each bound is
/// inclusive: a measured value equal to the bound passes, anything past it fails.
///
/// ```
/// use limner::testing::Tolerance;
/// let t = Tolerance::max_channel(8).and(Tolerance::pixels_over(2, 0.001));
/// assert_eq!(t.to_string(), "max_channel(8) and pixels_over(2, 0.001)");
/// assert_eq!("max_channel:8,pixels_over:2:0.001".parse::<Tolerance>().unwrap(), t);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerance {
    bounds: Vec<Bound>,
}

impl Tolerance {
    /// Byte-identical images.
    pub fn exact() -> Self {
        Self::of(Bound::Exact)
    }

    /// No channel of any pixel differs by more than `max`.
    pub fn max_channel(max: u8) -> Self {
        Self::of(Bound::MaxChannel(max))
    }

    /// At most `share` of the pixels (0..=1) have a channel differing by more than
    /// `threshold`. `share` outside 0..=1 (or NaN) is clamped to 0..=1 (NaN to 0).
    pub fn pixels_over(threshold: u8, share: f64) -> Self {
        let share = if share.is_nan() {
            0.0
        } else {
            share.clamp(0.0, 1.0)
        };
        Self::of(Bound::PixelsOver { threshold, share })
    }

    /// The mean ꟻLIP error over the image is at most `mean` (see [`Bound::FlipMean`]).
    pub fn flip_mean(mean: f32) -> Self {
        Self::of(Bound::FlipMean(if mean.is_nan() { 0.0 } else { mean }))
    }

    /// Both this tolerance's bounds and `other`'s.
    pub fn and(mut self, other: Tolerance) -> Self {
        self.bounds.extend(other.bounds);
        self
    }

    /// The bounds, in the order they were combined.
    pub fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn of(bound: Bound) -> Self {
        Self {
            bounds: vec![bound],
        }
    }
}

impl Default for Tolerance {
    /// [`Tolerance::exact`].
    fn default() -> Self {
        Self::exact()
    }
}

impl fmt::Display for Tolerance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, b) in self.bounds.iter().enumerate() {
            if i > 0 {
                f.write_str(" and ")?;
            }
            write!(f, "{b}")?;
        }
        Ok(())
    }
}

/// The syntax of `limner diff --tolerance`: bounds separated by commas, each `exact`,
/// `max_channel:N`, `pixels_over:THRESHOLD:SHARE` or `flip_mean:M` (`-` may stand for `_`).
impl std::str::FromStr for Tolerance {
    type Err = LimnerError;

    fn from_str(s: &str) -> Result<Self> {
        let invalid = || LimnerError::InvalidParameter {
            name: "tolerance",
            value: s.to_string(),
            expected: "comma-separated bounds: exact, max_channel:N (0-255), \
                       pixels_over:THRESHOLD:SHARE (0-255, 0-1), flip_mean:M",
        };
        let mut bounds = Vec::new();
        for part in s.split(',').map(str::trim) {
            let part = part.replace('-', "_");
            let mut fields = part.split(':');
            let name = fields.next().unwrap_or_default();
            let args: Vec<&str> = fields.collect();
            let t = match (name, args.as_slice()) {
                ("exact", []) => Tolerance::exact(),
                ("max_channel", [m]) => Tolerance::max_channel(m.parse().map_err(|_| invalid())?),
                ("pixels_over", [t, share]) => {
                    let share: f64 = share.parse().map_err(|_| invalid())?;
                    if !(0.0..=1.0).contains(&share) {
                        return Err(invalid());
                    }
                    Tolerance::pixels_over(t.parse().map_err(|_| invalid())?, share)
                }
                ("flip_mean", [m]) => {
                    let m: f32 = m.parse().map_err(|_| invalid())?;
                    if !(m >= 0.0 && m.is_finite()) {
                        return Err(invalid());
                    }
                    Tolerance::flip_mean(m)
                }
                _ => return Err(invalid()),
            };
            bounds.extend(t.bounds);
        }
        Ok(Self { bounds })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_what_it_prints_and_refuses_the_rest() {
        let t: Tolerance = "exact, max-channel:3,pixels_over:2:0.5,flip_mean:0.1"
            .parse()
            .unwrap();
        assert_eq!(
            t,
            Tolerance::exact()
                .and(Tolerance::max_channel(3))
                .and(Tolerance::pixels_over(2, 0.5))
                .and(Tolerance::flip_mean(0.1))
        );
        for bad in [
            "",
            "max_channel",
            "max_channel:256",
            "pixels_over:2:1.5",
            "flip_mean:-1",
            "fuzzy",
        ] {
            assert!(bad.parse::<Tolerance>().is_err(), "{bad:?} parsed");
        }
    }
}
