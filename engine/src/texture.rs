//! Images sampled by materials: RGBA8 texels tagged sRGB or linear, with a sampler and a
//! mip chain ([`crate::mipmap`]) built on first use.

use crate::error::{LimnerError, Result};
use crate::mipmap::{MipLevel, build_chain, level_count, level_size};
use bevy_ecs::prelude::Resource;
use std::path::Path;
use std::sync::{Arc, OnceLock};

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

/// How mip levels are combined when a texture is minified (Vulkan's `VkSamplerMipmapMode`,
/// plus no mipmaps at all: glTF's plain `NEAREST`/`LINEAR` minification filters).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MipmapMode {
    /// Level 0 only.
    None,
    /// The level nearest the level of detail.
    Nearest,
    /// The two levels around the level of detail, blended (trilinear with linear filters).
    #[default]
    Linear,
}

/// Sampling state of a texture. The level of detail `λ = log₂ ρ` (ρ: the longer of the
/// pixel's texel-space footprint axes) picks the filter: `λ ≤ 0` magnifies, else minifies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sampler {
    /// Wrap along u (x).
    pub wrap_u: WrapMode,
    /// Wrap along v (y).
    pub wrap_v: WrapMode,
    /// Filter when magnifying (and when minifying, unless `min_filter` says otherwise).
    pub filter: FilterMode,
    /// Filter within a level when minifying; `None`: the same as `filter`.
    pub min_filter: Option<FilterMode>,
    /// Between mip levels when minifying.
    pub mipmap: MipmapMode,
    /// Largest anisotropy (1 to 16; 1: isotropic). Used only when every filter is linear,
    /// as wgpu requires; [`TextureFiltering::anisotropy`] raises it for all textures.
    pub max_anisotropy: u8,
}

impl Default for Sampler {
    /// Repeat, linear filters, trilinear mipmaps, no anisotropy.
    fn default() -> Self {
        Self {
            wrap_u: WrapMode::Repeat,
            wrap_v: WrapMode::Repeat,
            filter: FilterMode::Linear,
            min_filter: None,
            mipmap: MipmapMode::Linear,
            max_anisotropy: 1,
        }
    }
}

impl Sampler {
    /// The minification filter.
    pub fn min(&self) -> FilterMode {
        self.min_filter.unwrap_or(self.filter)
    }

    /// Whether every filter is linear (anisotropic filtering needs it).
    pub fn all_linear(&self) -> bool {
        self.filter == FilterMode::Linear
            && self.min() == FilterMode::Linear
            && self.mipmap == MipmapMode::Linear
    }

    /// The anisotropy this sampler uses under the app's `filtering` (1 to 16).
    pub fn anisotropy(&self, filtering: &TextureFiltering) -> u8 {
        if self.all_linear() {
            self.max_anisotropy.max(filtering.anisotropy).clamp(1, 16)
        } else {
            1
        }
    }

    /// Whether samples need a level of detail (pixel footprint) under `filtering`: mip
    /// levels in use, different filters for magnifying and minifying, or anisotropy.
    pub fn needs_lod(&self, filtering: &TextureFiltering) -> bool {
        (filtering.mipmaps && self.mipmap != MipmapMode::None)
            || self.min() != self.filter
            || self.anisotropy(filtering) > 1
    }

    /// Whether this sampler reads mip levels under `filtering`.
    pub fn uses_mipmaps(&self, filtering: &TextureFiltering) -> bool {
        filtering.mipmaps && self.mipmap != MipmapMode::None
    }
}

/// The app's texture filtering settings, honored by both backends (a resource).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextureFiltering {
    /// Sample mip levels as the samplers say (on by default); off: every texture is read
    /// from level 0 only (its minification filter still applies).
    pub mipmaps: bool,
    /// Anisotropy for every texture whose filters are all linear (1: as each sampler says;
    /// at most 16).
    pub anisotropy: u8,
}

impl Default for TextureFiltering {
    fn default() -> Self {
        Self {
            mipmaps: true,
            anisotropy: 1,
        }
    }
}

/// A texture's mip levels below the base: given explicitly, or built on first use (one
/// cache per color space, so changing `Texture::color_space` never reads a stale chain).
#[derive(Debug, Clone, Default)]
struct MipCache {
    explicit: Option<Arc<[MipLevel]>>,
    srgb: OnceLock<Arc<[MipLevel]>>,
    linear: OnceLock<Arc<[MipLevel]>>,
}

/// An RGBA8 image, row 0 at the top (texture coordinate v = 0).
#[derive(Debug, Clone)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<[u8; 4]>,
    /// How the texel bytes encode color.
    pub color_space: ColorSpace,
    /// How the texture is sampled.
    pub sampler: Sampler,
    mips: MipCache,
}

impl PartialEq for Texture {
    /// Images, color spaces, samplers and explicit levels equal (built chains follow).
    fn eq(&self, other: &Self) -> bool {
        self.width == other.width
            && self.height == other.height
            && self.texels == other.texels
            && self.color_space == other.color_space
            && self.sampler == other.sampler
            && self.mips.explicit == other.mips.explicit
    }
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
        check_rgba8_len(data, width, height)?;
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
            mips: MipCache::default(),
        })
    }

    /// This texture with its mip levels given rather than built: `levels[k]` is level
    /// `k + 1`, tightly packed RGBA8 rows of that level's size
    /// ([`crate::mipmap::level_size`]); all levels down to 1×1.
    pub fn with_mip_levels(mut self, levels: &[&[u8]]) -> Result<Self> {
        let count = level_count(self.width, self.height) as usize - 1;
        if levels.len() != count {
            return Err(LimnerError::InvalidParameter {
                name: "mip levels",
                value: levels.len().to_string(),
                expected: "one per level below the base, down to 1×1",
            });
        }
        let mut chain = Vec::with_capacity(count);
        for (k, data) in levels.iter().enumerate() {
            let (width, height) = level_size(self.width, self.height, k as u32 + 1);
            check_rgba8_len(data, width, height)?;
            chain.push(MipLevel {
                width,
                height,
                texels: data
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect(),
            });
        }
        self.mips = MipCache {
            explicit: Some(chain.into()),
            ..MipCache::default()
        };
        Ok(self)
    }

    /// The mip levels below the base (level `k + 1` at index `k`): the ones given, or built
    /// from the texels in the current color space on the first call after they changed.
    pub fn mip_levels(&self) -> &[MipLevel] {
        if let Some(levels) = &self.mips.explicit {
            return levels;
        }
        let cache = match self.color_space {
            ColorSpace::Srgb => &self.mips.srgb,
            ColorSpace::Linear => &self.mips.linear,
        };
        cache.get_or_init(|| {
            build_chain(self.width, self.height, &self.texels, self.color_space).into()
        })
    }

    /// How many levels the full chain has, the base included.
    pub fn level_count(&self) -> u32 {
        level_count(self.width, self.height)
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
        check_rgba8_len(data, self.width, self.height)?;
        for (texel, c) in self.texels.iter_mut().zip(data.chunks_exact(4)) {
            *texel = [c[0], c[1], c[2], c[3]];
        }
        // The levels no longer match: built again when next needed (given ones too).
        self.mips = MipCache::default();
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

/// Checks that `data` holds exactly the tightly packed RGBA8 rows of a `width × height`
/// image.
fn check_rgba8_len(data: &[u8], width: u32, height: u32) -> Result<()> {
    let expected = width as usize * height as usize * 4;
    if data.len() != expected {
        return Err(LimnerError::TextureDataLength {
            len: data.len(),
            expected,
            width,
            height,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_follow_the_texels_and_the_color_space() {
        let mut t = Texture::from_rgba8(2, 2, &[255; 16], ColorSpace::Srgb).unwrap();
        assert_eq!(t.level_count(), 2);
        assert_eq!(t.mip_levels()[0].texels(), &[[255; 4]]);
        // New texels (a camera writing its picture): the chain is built again from them.
        let half: Vec<u8> = [[0, 0, 0, 255], [255; 4], [0, 0, 0, 255], [255; 4]].concat();
        t.set_rgba8(&half).unwrap();
        assert_eq!(t.mip_levels()[0].texels(), &[[188, 188, 188, 255]]);
        // The same texels read as linear data average as bytes.
        t.color_space = ColorSpace::Linear;
        assert_eq!(t.mip_levels()[0].texels(), &[[128, 128, 128, 255]]);
        t.color_space = ColorSpace::Srgb;
        assert_eq!(t.mip_levels()[0].texels(), &[[188, 188, 188, 255]]);
    }

    #[test]
    fn given_levels_are_checked_and_kept_until_the_texels_change() {
        let base = Texture::from_rgba8(4, 2, &[9; 32], ColorSpace::Srgb).unwrap();
        // 4×2 → 2×1 → 1×1.
        let (l1, l2) = ([1u8; 8], [2u8; 4]);
        let t = base.clone().with_mip_levels(&[&l1, &l2]).unwrap();
        assert_eq!(t.mip_levels()[1].texels(), &[[2; 4]]);
        assert_ne!(t, base);
        assert!(matches!(
            base.clone().with_mip_levels(&[&l1]),
            Err(LimnerError::InvalidParameter { .. })
        ));
        assert!(matches!(
            base.clone().with_mip_levels(&[&l2, &l2]),
            Err(LimnerError::TextureDataLength { .. })
        ));
        let mut t = t;
        t.set_rgba8(&[9; 32]).unwrap();
        assert_eq!(t.mip_levels()[1].texels(), &[[9; 4]]);
        assert_eq!(t, base);
    }

    #[test]
    fn samplers_say_when_they_need_a_level_of_detail() {
        let on = TextureFiltering::default();
        let off = TextureFiltering {
            mipmaps: false,
            ..on
        };
        let s = Sampler::default();
        assert!(s.needs_lod(&on) && s.uses_mipmaps(&on));
        assert!(!s.needs_lod(&off) && !s.uses_mipmaps(&off));
        let plain = Sampler {
            mipmap: MipmapMode::None,
            ..s
        };
        assert!(!plain.needs_lod(&on));
        let split = Sampler {
            min_filter: Some(FilterMode::Nearest),
            ..plain
        };
        assert!(split.needs_lod(&off));
        assert_eq!(
            split.anisotropy(&TextureFiltering {
                anisotropy: 8,
                ..on
            }),
            1
        );
        assert_eq!(
            s.anisotropy(&TextureFiltering {
                anisotropy: 8,
                ..off
            }),
            8
        );
        assert!(s.needs_lod(&TextureFiltering {
            anisotropy: 8,
            ..off
        }));
    }
}
