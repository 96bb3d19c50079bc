//! Probes: asserting on a frame without a reference image. The color and depth at a
//! pixel, and which pixels an entity covers (its mask and screen-space bounding box).

use limner_engine::prelude::*;
use limner_engine::{LimnerError, Result};

/// The RGBA8 color at column `x`, row `y` (a typed error outside the frame).
pub fn color_at(frame: &Frame, x: u32, y: u32) -> Result<[u8; 4]> {
    frame.pixel(x, y).ok_or_else(|| outside(frame, x, y))
}

/// The depth (0 near .. 1 far or empty) at column `x`, row `y`.
pub fn depth_at(frame: &Frame, x: u32, y: u32) -> Result<f32> {
    frame.depth_at(x, y).ok_or_else(|| outside(frame, x, y))
}

/// Pixels where something was drawn (depth < 1).
pub fn covered_pixels(frame: &Frame) -> usize {
    frame.depth().iter().filter(|&&d| d < 1.0).count()
}

fn outside(frame: &Frame, x: u32, y: u32) -> LimnerError {
    LimnerError::InvalidParameter {
        name: "pixel",
        value: format!("({x}, {y})"),
        expected: if frame.width() == 0 {
            "inside the frame"
        } else {
            "inside the frame (0..width, 0..height)"
        },
    }
}

/// An inclusive rectangle of pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Leftmost column.
    pub min_x: u32,
    /// Topmost row.
    pub min_y: u32,
    /// Rightmost column.
    pub max_x: u32,
    /// Bottom row.
    pub max_y: u32,
}

impl PixelRect {
    /// Columns covered.
    pub fn width(&self) -> u32 {
        self.max_x - self.min_x + 1
    }

    /// Rows covered.
    pub fn height(&self) -> u32 {
        self.max_y - self.min_y + 1
    }

    /// The center, in pixel coordinates (pixel centers at `x + ½`).
    pub fn center(&self) -> (f32, f32) {
        (
            (self.min_x + self.max_x + 1) as f32 / 2.0,
            (self.min_y + self.max_y + 1) as f32 / 2.0,
        )
    }
}

/// Which pixels of a frame belong to something: one flag per pixel, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PixelMask {
    /// Width of the frame.
    pub width: u32,
    /// Height of the frame.
    pub height: u32,
    /// `width × height` flags.
    pub bits: Vec<bool>,
}

impl PixelMask {
    /// Whether pixel (`x`, `y`) is set (false outside).
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width && y < self.height && self.bits[(y * self.width + x) as usize]
    }

    /// Pixels set.
    pub fn count(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    /// The smallest rectangle holding every set pixel (`None` if none is).
    pub fn bounds(&self) -> Option<PixelRect> {
        let mut rect: Option<PixelRect> = None;
        for (i, _) in self.bits.iter().enumerate().filter(|(_, b)| **b) {
            let (x, y) = (i as u32 % self.width, i as u32 / self.width);
            let r = rect.get_or_insert(PixelRect {
                min_x: x,
                min_y: y,
                max_x: x,
                max_y: y,
            });
            r.min_x = r.min_x.min(x);
            r.max_x = r.max_x.max(x);
            r.max_y = y;
        }
        rect
    }
}

/// The pixels where `entity`'s mesh is the nearest surface in the scene as it is now, on
/// either backend: the frame is rendered with and without the entity's `Mesh3d`, and the
/// pixels whose depth changes are its own. The mesh is put back and the frame rendered
/// once more, so `app.frame()` afterwards is the scene's. Rendering does not advance
/// `Time` (no `update` is made), but it does count frames (`Time::frame`).
pub fn entity_mask(app: &mut App, entity: Entity) -> Result<PixelMask> {
    let mesh = app
        .world()
        .get_entity(entity)
        .ok()
        .and_then(|e| e.get::<Mesh3d>().cloned())
        .ok_or_else(|| LimnerError::InvalidParameter {
            name: "entity",
            value: format!("{entity}"),
            expected: "an entity with a Mesh3d",
        })?;
    let with = app.render()?.depth().to_vec();
    app.world_mut().entity_mut(entity).remove::<Mesh3d>();
    let without = app.render().map(|f| f.depth().to_vec());
    app.world_mut().entity_mut(entity).insert(mesh);
    let without = without?;
    let frame = app.render()?;
    Ok(PixelMask {
        width: frame.width(),
        height: frame.height(),
        bits: with.iter().zip(&without).map(|(a, b)| a != b).collect(),
    })
}

/// The screen-space bounding box of [`entity_mask`] (`None` when it covers no pixel).
pub fn entity_bounds(app: &mut App, entity: Entity) -> Result<Option<PixelRect>> {
    Ok(entity_mask(app, entity)?.bounds())
}
