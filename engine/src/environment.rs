//! Image-based lighting: the light arriving from every direction, as an equirectangular
//! (latitude-longitude) HDR image, and the [`Environment`] resource that lights a scene
//! with one.
//!
//! Direction `d` (unit, world space) maps to the image coordinates
//! `u = ½ + atan2(d.x, −d.z) / 2π`, `v = acos(d.y) / π`: the image's center column looks
//! down −Z (where the default camera looks), its top row is +Y, and `u` grows towards +X.
//! The Shading stage prefilters the image once per environment (`limner_systems::lighting::ibl`).

use crate::error::{LimnerError, Result};
use bevy_ecs::prelude::*;
use glam::Vec3;
use std::path::Path;
use std::sync::Arc;

/// The largest width accepted for an environment image (its height may be at most this
/// too); larger files are refused before their pixels are decoded.
pub const MAX_ENVIRONMENT_SIDE: u32 = 16_384;

/// An equirectangular image of linear RGB radiance, row-major from the top row (+Y).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentMap {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl EnvironmentMap {
    /// An image of `width × height` texels; every texel must be finite and ≥ 0.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<Self> {
        check_size(width, height)?;
        let expected = width as usize * height as usize;
        if texels.len() != expected {
            return Err(LimnerError::InvalidParameter {
                name: "environment texels",
                value: format!("{} texels for {width}x{height}", texels.len()),
                expected: "width × height texels",
            });
        }
        if let Some((i, t)) = texels
            .iter()
            .enumerate()
            .find(|(_, t)| !(t.is_finite() && t.min_element() >= 0.0))
        {
            return Err(LimnerError::InvalidParameter {
                name: "environment texel",
                value: format!("{t} at {i}"),
                expected: "finite and >= 0 in every channel",
            });
        }
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    /// The same radiance from every direction (a small image: it is constant).
    pub fn uniform(radiance: Vec3) -> Result<Self> {
        Self::new(8, 4, vec![radiance; 32])
    }

    /// An image whose texel `(x, y)` is `f` of the unit direction through its center.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(Vec3) -> Vec3) -> Result<Self> {
        check_size(width, height)?;
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                let u = (x as f32 + 0.5) / width as f32;
                let v = (y as f32 + 0.5) / height as f32;
                texels.push(f(direction_of(u, v)));
            }
        }
        Self::new(width, height, texels)
    }

    /// Reads a Radiance HDR (`.hdr`) or OpenEXR (`.exr`) file (the format from its
    /// contents). Like every image, its header's size is checked before any pixel is
    /// decoded ([`crate::limits::decode_image`]): sides beyond [`MAX_ENVIRONMENT_SIDE`] or
    /// more than [`crate::limits::MAX_IMAGE_PIXELS`] texels are refused with a typed error.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| LimnerError::Io {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Decodes an HDR or EXR file's bytes (as [`open`](Self::open) does); `path` names it
    /// in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let format = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| LimnerError::Io {
                path: path.to_owned(),
                message: e.to_string(),
            })?
            .format();
        let format = match format {
            Some(f @ (image::ImageFormat::Hdr | image::ImageFormat::OpenExr)) => f,
            other => {
                return Err(LimnerError::Image {
                    path: path.to_owned(),
                    message: format!(
                        "not a Radiance HDR or OpenEXR image (detected: {})",
                        other.map_or("unknown".to_owned(), |f| format!("{f:?}"))
                    ),
                });
            }
        };
        let image = crate::limits::decode_image(path, "environment map", bytes, Some(format))?;
        let (width, height) = (image.width(), image.height());
        check_size(width, height)?;
        let rgb = image.into_rgb32f();
        let texels = rgb
            .pixels()
            .map(|p| Vec3::new(p.0[0], p.0[1], p.0[2]).max(Vec3::ZERO))
            .map(|t| if t.is_finite() { t } else { Vec3::ZERO })
            .collect();
        Self::new(width, height, texels)
    }

    /// Width in texels (longitude).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels (latitude).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major from the top (+Y) row.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The texel `(x, y)`.
    pub fn texel(&self, x: u32, y: u32) -> Vec3 {
        self.texels[y as usize * self.width as usize + x as usize]
    }

    /// Writes the image as a Radiance HDR file (what `tests/assets` holds).
    pub fn save_hdr(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let pixels: Vec<image::Rgb<f32>> = self
            .texels
            .iter()
            .map(|t| image::Rgb(t.to_array()))
            .collect();
        let file = std::fs::File::create(path).map_err(|e| LimnerError::Io {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
            .encode(&pixels, self.width as usize, self.height as usize)
            .map_err(|e| LimnerError::from_image(path, e))
    }
}

/// The unit direction at image coordinates `(u, v)` in `[0, 1]²` (the inverse of the
/// mapping in the module docs).
pub fn direction_of(u: f32, v: f32) -> Vec3 {
    let phi = (u - 0.5) * std::f32::consts::TAU;
    let theta = v * std::f32::consts::PI;
    let (sin_t, cos_t) = theta.sin_cos();
    Vec3::new(sin_t * phi.sin(), cos_t, -sin_t * phi.cos())
}

/// The image coordinates `(u, v)` of unit direction `d` (see the module docs).
pub fn coordinates_of(d: Vec3) -> (f32, f32) {
    let u = 0.5 + d.x.atan2(-d.z) / std::f32::consts::TAU;
    let v = d.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI;
    (u, v)
}

fn check_size(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_ENVIRONMENT_SIDE || height > MAX_ENVIRONMENT_SIDE {
        return Err(LimnerError::InvalidSize {
            width,
            height,
            max: MAX_ENVIRONMENT_SIDE,
        });
    }
    Ok(())
}

/// Lights the scene with an environment map: the metallic-roughness model gets its
/// diffuse irradiance and prefiltered specular reflections (split-sum), the classic models
/// its mean radiance as extra ambient light; optionally the map is the background.
/// Absent (the default), shading is what it was without one.
#[derive(Resource, Debug, Clone)]
pub struct Environment {
    /// The radiance map (shared: prefiltering keys its cache on this allocation).
    pub map: Arc<EnvironmentMap>,
    /// Multiplier on the map's radiance.
    pub intensity: f32,
    /// Pixels that show no surface show the environment in their view direction (instead
    /// of the camera's clear color).
    pub background: bool,
}

impl Environment {
    /// Lights with `map` at intensity 1, not drawn as the background.
    pub fn new(map: EnvironmentMap) -> Self {
        Self {
            map: Arc::new(map),
            intensity: 1.0,
            background: false,
        }
    }

    /// Reads the map from a `.hdr` or `.exr` file ([`EnvironmentMap::open`]).
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        Ok(Self::new(EnvironmentMap::open(path)?))
    }

    /// The same, with the map drawn as the background.
    pub fn with_background(mut self, background: bool) -> Self {
        self.background = background;
        self
    }

    /// The same, with the radiance scaled by `intensity`.
    pub fn with_intensity(mut self, intensity: f32) -> Self {
        self.intensity = intensity;
        self
    }

    /// Checks the intensity (finite, ≥ 0).
    pub fn validate(&self) -> Result<()> {
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(LimnerError::InvalidParameter {
                name: "environment intensity",
                value: self.intensity.to_string(),
                expected: "finite and >= 0",
            });
        }
        Ok(())
    }

    /// The neutral studio environment files without lights are lit by: a soft grey
    /// gradient, brighter overhead than underfoot, generated here (64 × 32).
    pub fn neutral() -> Self {
        let map = EnvironmentMap::from_fn(64, 32, |d| {
            let t = d.y;
            let sky = Vec3::splat(0.32).lerp(Vec3::splat(0.5), t.max(0.0));
            let ground = Vec3::splat(0.32).lerp(Vec3::splat(0.12), (-t).max(0.0).sqrt());
            if t >= 0.0 { sky } else { ground }
        })
        .expect("a valid generated map");
        Self::new(map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_coordinates_are_inverse() {
        for (u, v) in [(0.5, 0.5), (0.25, 0.3), (0.9, 0.75), (0.01, 0.99)] {
            let (u2, v2) = coordinates_of(direction_of(u, v));
            assert!((u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5, "{u},{v}");
        }
        assert!((direction_of(0.5, 0.5) - Vec3::NEG_Z).length() < 1e-6);
        assert!((direction_of(0.75, 0.5) - Vec3::X).length() < 1e-6);
        assert!((direction_of(0.5, 0.0) - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn bad_files_and_sizes_are_typed_errors() {
        let path = Path::new("x.hdr");
        assert!(matches!(
            EnvironmentMap::from_bytes(b"not an image", path),
            Err(LimnerError::Image { .. })
        ));
        // Radiance headers claiming huge sizes, no pixels: refused by the image limits
        // before anything is decoded or allocated. Sides beyond the limit:
        for (w, h) in [(80000, 40000), (100_000, 100_000)] {
            let header = format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {h} +X {w}\n");
            assert!(
                matches!(
                    EnvironmentMap::from_bytes(header.as_bytes(), path),
                    Err(LimnerError::InvalidSize { width, height, max })
                        if (width, height, max) == (w, h, crate::limits::MAX_IMAGE_SIDE)
                ),
                "{w}x{h}"
            );
        }
        // Sides within the limit, too many texels (2²⁸ of 12 bytes each: 3 GiB).
        let header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16384 +X 16384\n";
        assert!(matches!(
            EnvironmentMap::from_bytes(header, path),
            Err(LimnerError::LimitExceeded { needed, limit, .. })
                if needed == 1 << 28 && limit == crate::limits::MAX_IMAGE_PIXELS
        ));
        // A truncated body.
        let header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n\x01\x02";
        assert!(matches!(
            EnvironmentMap::from_bytes(header, path),
            Err(LimnerError::Image { .. } | LimnerError::Io { .. })
        ));
        assert!(matches!(
            EnvironmentMap::new(2, 1, vec![Vec3::NAN, Vec3::ONE]),
            Err(LimnerError::InvalidParameter { .. })
        ));
        assert!(EnvironmentMap::open("/nonexistent/sky.hdr").is_err());
    }

    #[test]
    fn hdr_files_round_trip() {
        let map = EnvironmentMap::from_fn(16, 8, |d| Vec3::new(d.x.abs(), d.y.max(0.0) * 4.0, 0.5))
            .unwrap();
        let dir = std::env::temp_dir().join(format!("limner-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("round.hdr");
        map.save_hdr(&path).unwrap();
        let back = EnvironmentMap::open(&path).unwrap();
        assert_eq!((back.width(), back.height()), (16, 8));
        for (a, b) in map.texels().iter().zip(back.texels()) {
            // RGBE keeps 8 bits of mantissa per channel, shared exponent.
            assert!((*a - *b).abs().max_element() <= a.max_element() / 64.0 + 1e-6);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
