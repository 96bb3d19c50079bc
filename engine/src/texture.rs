//! Images sampled by materials: RGBA8 texels tagged sRGB or linear, with a sampler.

use crate::error::{LimnerError, Result};
use std::path::Path;

/// How texel values are to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorSpace {
    /// sRGB-encoded color (photos, color maps): decoded to linear when sampled.
    #[default]
    Srgb,
    /// Linear data used as it is.
    Linear,
}

/// What happens to texture coordinates outside `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WrapMode {
    /// Tile: only the fractional part counts.
    #[default]
    Repeat,
    /// Hold the edge texel.
    ClampToEdge,
    /// Tile, flipping every other copy.
    MirroredRepeat,
}

/// How texels are combined into one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FilterMode {
    /// The texel whose area contains the sample point.
    Nearest,
    /// Weighted mean of the four texels around the sample point.
    #[default]
    Linear,
}

/// Sampling state of a texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sampler {
    /// Wrap along u (x).
    pub wrap_u: WrapMode,
    /// Wrap along v (y).
    pub wrap_v: WrapMode,
    /// Filter when magnifying or minifying (no mipmaps yet).
    pub filter: FilterMode,
}

/// An RGBA8 image, row 0 at the top (texture coordinate v = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<[u8; 4]>,
    /// How the texel bytes encode color.
    pub color_space: ColorSpace,
    /// How the texture is sampled.
    pub sampler: Sampler,
}

/// Largest texture side accepted.
pub const MAX_TEXTURE_SIDE: u32 = 16384;

impl Texture {
    /// A texture from tightly packed RGBA8 rows, top row first.
    pub fn from_rgba8(
        width: u32,
        height: u32,
        data: &[u8],
        color_space: ColorSpace,
    ) -> Result<Self> {
        if width == 0 || height == 0 || width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
            return Err(LimnerError::InvalidSize {
                width,
                height,
                max: MAX_TEXTURE_SIDE,
            });
        }
        let expected = width as usize * height as usize * 4;
        if data.len() != expected {
            return Err(LimnerError::TextureDataLength {
                len: data.len(),
                expected,
                width,
                height,
            });
        }
        let texels = data
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        Ok(Self {
            width,
            height,
            texels,
            color_space,
            sampler: Sampler::default(),
        })
    }

    /// A `cells × cells` checkerboard of two sRGB colors, each cell `cell_size` texels wide.
    pub fn checker(cells: u32, cell_size: u32, a: [u8; 4], b: [u8; 4]) -> Result<Self> {
        let side = cells.saturating_mul(cell_size);
        let mut data = Vec::with_capacity(side as usize * side as usize * 4);
        for y in 0..side {
            for x in 0..side {
                let odd = (x / cell_size.max(1) + y / cell_size.max(1)) % 2 == 1;
                data.extend_from_slice(if odd { &b } else { &a });
            }
        }
        Self::from_rgba8(side, side, &data, ColorSpace::Srgb)
    }

    /// Loads a PNG (or other format the `image` crate was built with) as an sRGB texture.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let img = crate::limits::open_image(path)?;
        let rgba = img.to_rgba8();
        Self::from_rgba8(rgba.width(), rgba.height(), rgba.as_raw(), ColorSpace::Srgb)
    }

    /// Replaces the texels with tightly packed RGBA8 rows of the same size.
    pub fn set_rgba8(&mut self, data: &[u8]) -> Result<()> {
        let expected = self.texels.len() * 4;
        if data.len() != expected {
            return Err(LimnerError::TextureDataLength {
                len: data.len(),
                expected,
                width: self.width,
                height: self.height,
            });
        }
        for (texel, c) in self.texels.iter_mut().zip(data.chunks_exact(4)) {
            *texel = [c[0], c[1], c[2], c[3]];
        }
        Ok(())
    }

    /// Returns this texture with a different sampler.
    pub fn with_sampler(mut self, sampler: Sampler) -> Self {
        self.sampler = sampler;
        self
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, top row first.
    pub fn texels(&self) -> &[[u8; 4]] {
        &self.texels
    }

    /// The texel at column `x`, row `y` (both must be in range).
    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        self.texels[y as usize * self.width as usize + x as usize]
    }
}
