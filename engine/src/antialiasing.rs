//! The frame's anti-aliasing setting: multisampling (4× at Vulkan's standard sample
//! locations) and supersampling (N×N, the reference mode). One resource for the whole app,
//! read by Visibility (the supersampled viewport), Rasterization, Shading, Texturing and
//! Output, and by the GPU backend; every view of a frame uses it.

use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;

/// Vulkan's standard 4-sample locations within a pixel, `(x, y)` from its top-left corner
/// (y down), in 1/256 pixel: exact in the rasterizer's 24.8 fixed point.
pub const STANDARD_SAMPLES_4: [(i32, i32); 4] = [(96, 32), (224, 96), (32, 160), (160, 224)];

/// Most supersampling per axis.
pub const MAX_SUPERSAMPLING: u32 = 4;

/// How edges are anti-aliased (`Antialiasing::default()`: not at all, one sample per pixel).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct Antialiasing {
    samples: u32,
    supersampling: u32,
}

impl Default for Antialiasing {
    fn default() -> Self {
        Self::NONE
    }
}

impl Antialiasing {
    /// One sample per pixel, no supersampling.
    pub const NONE: Antialiasing = Antialiasing {
        samples: 1,
        supersampling: 1,
    };

    /// `samples` per pixel (1 or 4) and `supersampling`² pixels rendered per frame pixel
    /// (1 to [`MAX_SUPERSAMPLING`]).
    pub fn new(samples: u32, supersampling: u32) -> Result<Self> {
        if samples != 1 && samples != 4 {
            return Err(LimnerError::InvalidParameter {
                name: "msaa",
                value: samples.to_string(),
                expected: "1 or 4 samples per pixel",
            });
        }
        if !(1..=MAX_SUPERSAMPLING).contains(&supersampling) {
            return Err(LimnerError::InvalidParameter {
                name: "ssaa",
                value: supersampling.to_string(),
                expected: "1 to 4 (N×N samples per pixel)",
            });
        }
        Ok(Self {
            samples,
            supersampling,
        })
    }

    /// 4× multisampling (`samples` 4) or none (1).
    pub fn msaa(samples: u32) -> Result<Self> {
        Self::new(samples, 1)
    }

    /// N×N supersampling.
    pub fn ssaa(n: u32) -> Result<Self> {
        Self::new(1, n)
    }

    /// Samples per pixel of the rasterizer (1 or 4).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Pixels rendered per frame pixel along each axis (1 to 4).
    pub fn supersampling(&self) -> u32 {
        self.supersampling
    }

    /// Whether multisampling is on.
    pub fn multisampled(&self) -> bool {
        self.samples > 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_checked() {
        assert_eq!(Antialiasing::new(4, 2).unwrap().samples(), 4);
        assert!(Antialiasing::msaa(2).is_err());
        assert!(Antialiasing::msaa(8).is_err());
        assert!(Antialiasing::ssaa(0).is_err());
        assert!(Antialiasing::ssaa(5).is_err());
        assert_eq!(Antialiasing::ssaa(3).unwrap().supersampling(), 3);
    }
}
