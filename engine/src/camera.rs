//! The camera: projection, viewport and clear color. Its `GlobalTransform` places it; it looks
//! down its local −Z with +Y up (right-handed, glTF's convention).

use crate::assets::Handle;
use crate::error::{LimnerError, Result};
use crate::texture::Texture;
use bevy_ecs::prelude::*;
use glam::{Mat4, Vec4};

/// How view space maps to clip space (depth 0..1, wgpu's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// A pinhole camera.
    Perspective {
        /// Vertical field of view in radians, in `(0, π)`.
        fov_y: f32,
        /// Distance to the near plane, `> 0`.
        near: f32,
        /// Distance to the far plane, `> near`.
        far: f32,
    },
    /// Parallel projection.
    Orthographic {
        /// Height of the view volume in world units (its width follows the aspect ratio).
        height: f32,
        /// Distance to the near plane (may be 0 or negative).
        near: f32,
        /// Distance to the far plane, `> near`.
        far: f32,
    },
}

/// A rectangle of the render target in pixels (origin top-left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width in pixels, `> 0`.
    pub width: u32,
    /// Height in pixels, `> 0`.
    pub height: u32,
}

/// Where a camera's picture goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CameraTarget {
    /// The frame `App::render` returns.
    #[default]
    Frame,
    /// An offscreen texture (its size is the view's size): rendered before the frame, so
    /// that the frame's draws can sample it (mirrors, monitors, picture in picture). Its
    /// texels are the camera's sRGB (or linear, as `OutputEncoding` says) RGBA8 picture.
    Texture(Handle<Texture>),
}

/// A camera component. Every active camera yields a view: those with a texture target are
/// rendered first, by `order` (then entity), each into its texture; then the active camera
/// with a frame target and the lowest `order` (then the lowest entity) renders the frame.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
#[require(crate::Transform)]
pub struct Camera {
    /// The projection.
    pub projection: Projection,
    /// Part of the target to draw into; `None` is the whole target.
    pub viewport: Option<Viewport>,
    /// Linear RGBA color of pixels no geometry covers.
    pub clear_color: Vec4,
    /// Inactive cameras are ignored.
    pub active: bool,
    /// Among active cameras the lowest order renders (frame targets), or renders first
    /// (texture targets).
    pub order: i32,
    /// Where the picture goes.
    pub target: CameraTarget,
    /// A fixed width/height ratio (glTF's `aspectRatio`): the view is then the largest
    /// centered rectangle of that ratio inside the viewport (letterboxed), so the picture
    /// is never stretched. `None` follows the viewport.
    pub aspect_ratio: Option<f32>,
}

impl Camera {
    /// A perspective camera; checks `fov_y ∈ (0, π)`, `near > 0`, `far > near`.
    pub fn perspective(fov_y: f32, near: f32, far: f32) -> Result<Self> {
        Self::with_projection(Projection::Perspective { fov_y, near, far })
    }

    /// An orthographic camera showing `height` world units vertically; checks `far > near`.
    pub fn orthographic(height: f32, near: f32, far: f32) -> Result<Self> {
        Self::with_projection(Projection::Orthographic { height, near, far })
    }

    fn with_projection(projection: Projection) -> Result<Self> {
        let camera = Self {
            projection,
            viewport: None,
            clear_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            active: true,
            order: 0,
            target: CameraTarget::Frame,
            aspect_ratio: None,
        };
        camera.validate()?;
        Ok(camera)
    }

    /// Returns the camera with another clear color (linear RGBA).
    pub fn with_clear_color(mut self, clear_color: Vec4) -> Self {
        self.clear_color = clear_color;
        self
    }

    /// Returns the camera rendering into `target`.
    pub fn with_target(mut self, target: CameraTarget) -> Self {
        self.target = target;
        self
    }

    /// Returns the camera with another order.
    pub fn with_order(mut self, order: i32) -> Self {
        self.order = order;
        self
    }

    /// Returns the camera drawing only into `viewport`.
    pub fn with_viewport(mut self, viewport: Viewport) -> Self {
        self.viewport = Some(viewport);
        self
    }

    /// Checks the projection parameters and the clear color.
    pub fn validate(&self) -> Result<()> {
        let err = |msg: String| Err(LimnerError::InvalidCamera(msg));
        if !self.clear_color.is_finite() {
            return err(format!("clear color {:?} is not finite", self.clear_color));
        }
        match self.projection {
            Projection::Perspective { fov_y, near, far } => {
                if !(fov_y > 0.0 && fov_y < std::f32::consts::PI) {
                    return err(format!("vertical fov {fov_y} rad is outside (0, π)"));
                }
                if !(near > 0.0 && near.is_finite()) {
                    return err(format!("near {near} must be finite and > 0"));
                }
                if !(far > near && far.is_finite()) {
                    return err(format!("far {far} must be finite and > near {near}"));
                }
            }
            Projection::Orthographic { height, near, far } => {
                if !(height > 0.0 && height.is_finite()) {
                    return err(format!(
                        "orthographic height {height} must be finite and > 0"
                    ));
                }
                if !(near.is_finite() && far.is_finite() && far > near) {
                    return err(format!("far {far} must be finite and > near {near}"));
                }
            }
        }
        if let Some(v) = self.viewport
            && (v.width == 0 || v.height == 0)
        {
            return err(format!("viewport {v:?} is empty"));
        }
        Ok(())
    }

    /// The view-to-clip matrix for a viewport of the given aspect ratio (width / height).
    pub fn projection_matrix(&self, aspect: f32) -> Result<Mat4> {
        self.validate()?;
        if !(aspect > 0.0 && aspect.is_finite()) {
            return Err(LimnerError::InvalidCamera(format!(
                "aspect ratio {aspect} must be finite and > 0"
            )));
        }
        Ok(match self.projection {
            Projection::Perspective { fov_y, near, far } => {
                glam::camera::rh::proj::directx::perspective(fov_y, aspect, near, far)
            }
            Projection::Orthographic { height, near, far } => {
                let (hw, hh) = (0.5 * height * aspect, 0.5 * height);
                glam::camera::rh::proj::directx::orthographic(-hw, hw, -hh, hh, near, far)
            }
        })
    }

    /// The viewport within a `width × height` target, clamped to it.
    pub fn viewport_in(&self, width: u32, height: u32) -> Viewport {
        let full = Viewport {
            x: 0,
            y: 0,
            width,
            height,
        };
        let area = match self.viewport {
            None => full,
            Some(v) => {
                let x = v.x.min(width);
                let y = v.y.min(height);
                Viewport {
                    x,
                    y,
                    width: v.width.min(width - x),
                    height: v.height.min(height - y),
                }
            }
        };
        match self.aspect_ratio {
            Some(aspect) if aspect.is_finite() && aspect > 0.0 && area.height > 0 => {
                letterbox(area, aspect)
            }
            _ => area,
        }
    }

    /// Returns this camera with a fixed aspect ratio (see [`Camera::aspect_ratio`]).
    pub fn with_aspect_ratio(mut self, aspect: f32) -> Self {
        self.aspect_ratio = Some(aspect);
        self
    }
}

/// The largest rectangle of ratio `aspect` centered in `area` (at least one pixel each way).
fn letterbox(area: Viewport, aspect: f32) -> Viewport {
    let (w, h) = (area.width as f32, area.height as f32);
    let (width, height) = if w / h > aspect {
        (
            ((h * aspect).round() as u32).clamp(1, area.width),
            area.height,
        )
    } else {
        (
            area.width,
            ((w / aspect).round() as u32).clamp(1, area.height),
        )
    };
    Viewport {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    }
}
