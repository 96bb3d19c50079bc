//! The data the stages hand each other, one resource per hand-over (see ARCHITECTURE.md).
//! Each is rebuilt every frame into buffers kept from the previous one.
//!
//! This is also the API of systems of one's own: a system added to a stage
//! (`App::add_systems`) runs after that stage's built-in systems and may read whatever the
//! stages so far wrote (`Res<VisibilityBuffer>`, `Res<ColorBuffer>`, ...). The mutators
//! (`VisibilityBuffer::begin_frame`, `ColorBuffer::prepare`, ...) are public only because
//! the stages live in another crate (`limner-systems`); they belong to the stage that owns
//! each resource. A system that writes a resource takes on the contract stated on its
//! type: most buffers are cleared only where the last frame drew, so their row spans
//! ([`RowSpan`]) must cover every pixel that differs from the cleared value.

use crate::assets::Handle;
use crate::camera::Viewport;
use crate::error::LimnerError;
use crate::light::ShadowSettings;
use crate::material::Material;
use crate::mesh::Mesh;
use bevy_ecs::prelude::*;
use glam::{Affine3A, Mat3A, Mat4, Vec3, Vec4};

/// Bits of sub-pixel precision in screen-space vertex positions (Vulkan's usual 8).
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed point.
pub const SUBPIXEL_ONE: i32 = 1 << SUBPIXEL_BITS;

/// Which view the schedule's current run renders. `App::render` runs the view stages
/// (Visibility to Output) once per view: first every active camera with a texture target,
/// then the frame's camera. Modeling and Transform run in the first pass only.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewPass {
    /// The camera of this pass (`None`: the frame's camera, chosen by Visibility).
    pub camera: Option<Entity>,
    /// This pass's number in the frame, from 0.
    pub index: u32,
    /// Passes in the frame.
    pub count: u32,
}

impl Default for ViewPass {
    fn default() -> Self {
        Self {
            camera: None,
            index: 0,
            count: 1,
        }
    }
}

impl ViewPass {
    /// Whether this is the frame's first pass (the one Modeling and Transform run in).
    pub fn is_first(&self) -> bool {
        self.index == 0
    }
}

/// The camera's view of this frame, written by Visibility (`None` when no valid camera).
#[derive(Resource, Debug, Default, Clone, Copy, PartialEq)]
pub struct ActiveView(pub Option<View>);

/// What the active camera sees: its matrices, position and viewport.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// The camera entity.
    pub camera: Entity,
    /// World to view.
    pub view: Mat4,
    /// View to clip (depth 0..1).
    pub projection: Mat4,
    /// World to clip.
    pub view_projection: Mat4,
    /// Camera position in world space.
    pub eye: Vec3,
    /// Camera viewing direction in world space (unit).
    pub forward: Vec3,
    /// Whether the projection is orthographic (the view vector is then constant).
    pub orthographic: bool,
    /// Pixels drawn into.
    pub viewport: Viewport,
    /// Linear color of uncovered pixels.
    pub clear_color: Vec4,
}

/// One mesh instance that passed frustum culling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// The entity drawn.
    pub entity: Entity,
    /// Its mesh.
    pub mesh: Handle<Mesh>,
    /// Its material (`None`: the default material).
    pub material: Option<Handle<Material>>,
    /// Model to world.
    pub world: Affine3A,
}

/// Entities that survived frustum culling, in a deterministic order (by entity).
#[derive(Resource, Debug, Default, Clone)]
pub struct VisibleSet {
    /// The draws of this frame.
    pub draws: Vec<Draw>,
}

/// One depth-only view of the scene from a shadow-casting light: a directional light's
/// cascade, a spot light's cone or one face of a point light's cube. Written by Visibility,
/// rendered by Projection and Rasterization into a [`ShadowMap`], read by Shading.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowView {
    /// World to the map's clip space (depth 0..1).
    pub view_projection: Mat4,
    /// Texels per side of its map.
    pub size: u32,
    /// World size of one texel: everywhere for orthographic views, at unit distance from
    /// the light for perspective ones (scale by the distance along the view's axis).
    pub texel: f32,
    /// Whether the projection is orthographic (directional lights).
    pub orthographic: bool,
    /// Unit viewing direction of the map (the axis perspective texel sizes scale along).
    pub forward: Vec3,
    /// The light's position (perspective views).
    pub origin: Vec3,
    /// The mesh instances whose bounds meet the view's frustum, in entity order.
    pub casters: Vec<Draw>,
}

/// How a light's shadow views are laid out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightShadowKind {
    /// A directional light's cascades; cascade `i` covers camera view depths up to
    /// `splits[i]` (along the camera's forward axis, from its eye).
    Cascades {
        /// Far end of each cascade (unused entries are 0).
        splits: [f32; 4],
    },
    /// A spot light's single perspective map.
    Spot,
    /// A point light's six cube faces (+X, −X, +Y, −Y, +Z, −Z), centred at `position`.
    Cube {
        /// The light's position.
        position: Vec3,
    },
}

/// One shadow-casting light and its views.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightShadow {
    /// The light entity.
    pub light: Entity,
    /// Its shadow settings.
    pub settings: ShadowSettings,
    /// How its views are laid out.
    pub kind: LightShadowKind,
    /// Index of its first view in [`ShadowViews::views`].
    pub first_view: u32,
    /// How many views it has (cascades, 1 or 6).
    pub view_count: u32,
}

/// The frame's shadow views, written by Visibility for every valid shadow-casting light
/// (in entity order) when there is a camera view.
#[derive(Resource, Debug, Default, Clone)]
pub struct ShadowViews {
    /// The shadow-casting lights.
    pub lights: Vec<LightShadow>,
    /// Their views, light after light.
    pub views: Vec<ShadowView>,
}

impl ShadowViews {
    /// The shadow of light `entity`, if it casts one this frame.
    pub fn of(&self, entity: Entity) -> Option<u32> {
        self.lights
            .binary_search_by_key(&entity, |l| l.light)
            .ok()
            .map(|i| i as u32)
    }
}

/// Output of Projection for the shadow views: per view, its casters' triangles in the
/// map's screen space (24.8 fixed point, positive area; both faces kept, as both cast).
#[derive(Resource, Debug, Default, Clone)]
pub struct ShadowGeometry {
    /// One triangle list per [`ShadowViews::views`] entry.
    pub views: Vec<Vec<ScreenTriangle>>,
}

/// One rendered shadow map: the nearest caster depth per texel (1.0 where none).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct ShadowMap {
    /// Texels per side.
    pub size: u32,
    /// Row-major depth, y down like the screen.
    pub depth: Vec<f32>,
    /// Triangles rasterized into it this frame.
    pub triangles: u64,
    /// Texels inside a triangle that reached the depth test.
    pub fragments: u64,
    /// Of those, nearer than what the texel held (written into the map): what an
    /// occlusion query counts, and what the GPU backend reports ([`DeviceShadowStats`]).
    pub fragments_passed: u64,
}

/// Output of Rasterization for the shadow views: one depth map per view.
#[derive(Resource, Debug, Default, Clone)]
pub struct ShadowMaps {
    /// Parallel to [`ShadowViews::views`].
    pub maps: Vec<ShadowMap>,
}

/// How a shadow view's time was measured ([`crate::profiler::ShadowViewProfile`]).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub enum ShadowTiming {
    /// The CPU pipeline: the workers' busy time on the view's tasks (projection,
    /// rasterization).
    #[default]
    Workers,
    /// The GPU backend with timestamp queries: the device's time for the view's depth pass
    /// (its vertex and depth work), from the pass's begin and end timestamps.
    DeviceTimestamps,
    /// The GPU backend on a device without timestamp queries: the CPU time recording the
    /// view's depth pass (not the device's work).
    Encoding,
}

/// One shadow view's depth pass as the GPU backend measured it.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct DeviceShadowView {
    /// Caster triangles drawn into the map (the meshes' triangles; the device clips them).
    pub triangles: u64,
    /// Texels whose depth test passed (an occlusion query over the pass: one sample per
    /// texel, the maps are not multisampled); `None` where the device's queries only say
    /// whether any sample passed (wgpu's GL backend).
    pub fragments_passed: Option<u64>,
    /// CPU time spent preparing its casters' instances, nanoseconds.
    pub prepare_ns: u64,
    /// Time of its depth pass, nanoseconds, measured as `timing` says.
    pub pass_ns: u64,
    /// What `pass_ns` measures.
    pub timing: ShadowTiming,
}

/// The GPU backend's measurements of its shadow passes, written by its Output stage after
/// the frame's readback: parallel to [`ShadowViews::views`] (empty on the CPU pipeline,
/// whose [`ShadowMaps`] and profiler tasks hold the same).
#[derive(Resource, Debug, Default, Clone)]
pub struct DeviceShadowStats {
    /// One entry per shadow view rendered this pass.
    pub views: Vec<DeviceShadowView>,
}

/// A triangle in screen space, ready to rasterize: 24.8 fixed-point pixel coordinates
/// (y down), clip-space depth and `1/w` per vertex. Projection orders the vertices so the
/// signed area is positive (clockwise on screen); the rasterizer skips any other triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenTriangle {
    /// x of each vertex in 1/256 pixel.
    pub x: [i32; 3],
    /// y of each vertex in 1/256 pixel.
    pub y: [i32; 3],
    /// Depth `z/w` in `[0, 1]` per vertex.
    pub z: [f32; 3],
    /// `1/w` per vertex (for perspective-correct interpolation).
    pub inv_w: [f32; 3],
}

/// How a screen triangle's vertices relate to its mesh triangle's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corners {
    /// Screen vertex `i` is mesh vertex `i`.
    Same,
    /// Screen vertices 1 and 2 are mesh vertices 2 and 1 (reordered for positive area).
    Swapped,
    /// Clipping made new vertices: their barycentric weights over the mesh triangle are
    /// [`ProjectedGeometry::clip_weights`]`[i]`.
    Clipped(u32),
}

/// Where a screen triangle came from, so that later stages can rebuild its attributes.
/// Kept small (32 bytes): most triangles are not clipped and need no weights of their own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TriangleSource {
    /// Index into [`ProjectedGeometry::draws`].
    pub draw: u32,
    /// Index of the triangle in its mesh's triangle list.
    pub triangle: u32,
    /// The mesh triangle's vertex indices (`mesh.indices()[3 · triangle ..][..3]`, into the
    /// mesh's vertex attributes), which Projection has at hand: a reader of a million small
    /// triangles' attributes would otherwise wait on the mesh's index buffer for nearly
    /// every one.
    pub vertices: [u32; 3],
    /// How the screen vertices map to the mesh triangle's.
    pub corners: Corners,
    /// Whether the triangle faces away from the camera (only kept for double-sided materials).
    pub back_facing: bool,
}

/// A draw as the Projection stage prepared it: where its world-space vertices start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawRecord {
    /// The entity.
    pub entity: Entity,
    /// Its mesh.
    pub mesh: Handle<Mesh>,
    /// Offset of its first vertex in `world_positions` / `world_normals`.
    pub first_vertex: u32,
    /// The world matrix mirrors (negative determinant): winding and face normals flip.
    pub mirrored: bool,
    /// Model to world (for attributes transformed per pixel, like tangents).
    pub world: Affine3A,
}

/// One visible draw resolved for the frame: its mesh (present in `Assets<Mesh>`) and a copy
/// of its material (the default material when it has none) whose texture slots all point at
/// textures that exist: a slot whose texture handle dangles is emptied here and reported,
/// once. Parallel to [`ProjectedGeometry::draws`].
#[derive(Debug, Clone, PartialEq)]
pub struct DrawEntry {
    /// The mesh.
    pub mesh: Handle<Mesh>,
    /// The material's constants and its resolved texture slots (its alpha mode too).
    pub material: Material,
}

/// Output of Projection for every later stage: each visible draw's mesh, material constants,
/// resolved texture slots and alpha mode, looked up once per frame with its errors
/// reported once (Rasterization's alpha test, Shading, Texturing and the blend pass read it).
#[derive(Resource, Debug, Default, Clone)]
pub struct DrawTable {
    /// Parallel to [`ProjectedGeometry::draws`].
    pub draws: Vec<DrawEntry>,
}

/// Output of Projection: world-space vertices (transformed once per frame) and the
/// clipped, culled, screen-space triangle stream.
#[derive(Resource, Debug, Default, Clone)]
pub struct ProjectedGeometry {
    /// One record per visible draw.
    pub draws: Vec<DrawRecord>,
    /// World-space positions of every visible vertex, draw after draw.
    pub world_positions: Vec<Vec3>,
    /// World-space unit normals, parallel to `world_positions`.
    pub world_normals: Vec<Vec3>,
    /// Triangles to rasterize, in draw order.
    pub triangles: Vec<ScreenTriangle>,
    /// Parallel to `triangles`: where each came from.
    pub sources: Vec<TriangleSource>,
    /// For clipped triangles ([`Corners::Clipped`]): each screen vertex's barycentric
    /// weights over its mesh triangle's three vertices.
    pub clip_weights: Vec<[Vec3; 3]>,
}

impl ProjectedGeometry {
    /// For each screen vertex of a triangle, its barycentric weights over the mesh
    /// triangle's vertices.
    #[inline]
    pub fn corner_weights(&self, source: &TriangleSource) -> [Vec3; 3] {
        match source.corners {
            Corners::Same => [Vec3::X, Vec3::Y, Vec3::Z],
            Corners::Swapped => [Vec3::X, Vec3::Z, Vec3::Y],
            Corners::Clipped(i) => self.clip_weights[i as usize],
        }
    }
}

/// Marks a visibility-buffer pixel no triangle covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// The columns `[start, end)` of one row that may hold anything but the cleared value. The
/// per-pixel stages skip the rest of the row, and each frame only clears what the previous
/// frame touched: most of a typical frame is background that stays background.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RowSpan {
    /// First column.
    pub start: u32,
    /// One past the last column (`start` when empty).
    pub end: u32,
}

impl RowSpan {
    /// No column.
    pub const EMPTY: RowSpan = RowSpan { start: 0, end: 0 };

    /// The whole row.
    pub fn full(width: u32) -> Self {
        Self {
            start: 0,
            end: width,
        }
    }

    /// The columns from `start` to `end` (empty if `start >= end`).
    pub fn between(start: u32, end: u32) -> Self {
        if start < end {
            Self { start, end }
        } else {
            Self::EMPTY
        }
    }

    /// Whether it has no column.
    pub fn is_empty(self) -> bool {
        self.start >= self.end
    }

    /// The smallest span holding both.
    pub fn union(self, other: RowSpan) -> Self {
        match (self.is_empty(), other.is_empty()) {
            (true, _) => other,
            (_, true) => self,
            _ => Self {
                start: self.start.min(other.start),
                end: self.end.max(other.end),
            },
        }
    }

    /// Its columns as indices into a row.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end.max(self.start) as usize
    }

    /// The columns of `self` that are not in `inner`: at most two ranges, left and right.
    pub fn outside(self, inner: RowSpan) -> [std::ops::Range<usize>; 2] {
        if inner.is_empty() || self.is_empty() {
            return [self.range(), 0..0];
        }
        let (start, end) = (self.start as usize, self.end as usize);
        let left_end = (inner.start as usize).clamp(start, end);
        let right_start = (inner.end as usize).clamp(start, end);
        [start..left_end, right_start..end]
    }
}

/// Output of Rasterization: per pixel the nearest depth, which triangle covers it and the
/// perspective-correct barycentrics `(b1, b2)` of the pixel center (`b0 = 1 − b1 − b2`).
/// Outside each row's [`spans`](Self::spans) entry every pixel is cleared (depth 1,
/// [`NO_TRIANGLE`]), so readers may skip it. Barycentrics mean something only where a
/// triangle is: elsewhere they keep whatever an earlier frame left (clearing them would
/// write 8 bytes per pixel for nothing).
///
/// The depth buffer is shared, not copied, with the [`Frame`](crate::Frame): Output hands
/// the frame a reference to this frame's buffer ([`shared_depth`](Self::shared_depth)), and
/// Rasterization draws the next frame into a second buffer it keeps, so that no stage
/// writes what another stage owns. Each buffer remembers where it was drawn, and is
/// cleared only there when its turn comes again.
#[derive(Resource, Debug, Default, Clone)]
pub struct VisibilityBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// This frame's depth per pixel (1.0 cleared), shared with the frame Output publishes.
    depth: DepthPlane,
    /// The other depth buffer: last frame's (or none yet), drawn into next frame.
    spare: DepthPlane,
    /// Index into [`ProjectedGeometry::triangles`], or [`NO_TRIANGLE`].
    pub triangle: Vec<u32>,
    /// Perspective-correct barycentrics of screen vertices 1 and 2 (where
    /// [`triangle`](Self::triangle) is not [`NO_TRIANGLE`]).
    pub barycentrics: Vec<[f32; 2]>,
    /// Per row, the columns that hold triangles (a writer outside them must widen them).
    /// Under multisampling, every pixel with a covered sample (edge pixels too).
    pub spans: Vec<RowSpan>,
    /// Per-sample visibility under multisampling (empty with one sample per pixel).
    pub samples: SampleBuffer,
}

/// Rasterization's per-sample output under 4× multisampling. Each sample has its own
/// depth and triangle while a band is rasterized (in a worker's scratch planes, which stay
/// in its caches); what outlives the band is kept here: the [`VisibilityBuffer`]'s per-pixel
/// fields describe the pixels whose four samples show one triangle (shaded once, as without
/// multisampling), the others, the *edge pixels*, are listed in [`edges`](Self::edges) with
/// their samples' triangles for Shading to shade once per distinct triangle and weight by
/// sample count; the frame's depth (the `VisibilityBuffer`'s) is the nearest of each
/// pixel's four samples. Only a frame with blended draws keeps every sample's depth
/// ([`depth_at`](Self::depth_at)), which the blend pass tests its fragments against.
#[derive(Debug, Default, Clone)]
pub struct SampleBuffer {
    /// Samples per pixel: 4, or 0 while unused.
    pub count: u32,
    /// Width in pixels.
    pub width: u32,
    /// Rows per band.
    pub band_rows: u32,
    /// Per band: each pixel's four sample depths side by side, pixels row-major (1.0
    /// where nothing was drawn); empty in a frame without blended draws.
    pub depth: Vec<Vec<f32>>,
    /// Per band, its edge pixels in row-major order.
    pub edges: Vec<Vec<EdgePixel>>,
}

/// A pixel whose samples do not all show one triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgePixel {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
    /// Each sample's triangle ([`NO_TRIANGLE`] where uncovered).
    pub triangles: [u32; 4],
}

impl SampleBuffer {
    /// Sizes the buffer for `count` samples of `width × height` pixels in bands of
    /// `band_rows`.
    pub fn prepare(&mut self, count: u32, width: u32, height: u32, band_rows: u32) {
        let bands = height.div_ceil(band_rows) as usize;
        (self.count, self.width, self.band_rows) = (count, width, band_rows);
        self.depth.resize_with(bands, Vec::new);
        self.edges.resize_with(bands, Vec::new);
    }

    /// Whether every sample's depth is kept this frame.
    pub fn keeps_depth(&self) -> bool {
        self.depth.first().is_some_and(|band| !band.is_empty())
    }

    /// The depth of sample `s` of pixel `(x, y)` (1.0 where nothing was drawn, and in a
    /// frame that keeps no sample depths).
    #[inline]
    pub fn depth_at(&self, x: u32, y: u32, s: u32) -> f32 {
        let (band, row) = (y / self.band_rows, y % self.band_rows);
        let pixel = (row * self.width + x) as usize;
        self.depth
            .get(band as usize)
            .and_then(|d| d.get(4 * pixel + s as usize))
            .copied()
            .unwrap_or(1.0)
    }

    /// Releases everything (multisampling turned off).
    pub fn release(&mut self) {
        *self = SampleBuffer::default();
    }
}

/// One of Rasterization's two depth buffers and, per row, the columns where it may be
/// below 1.0 (what must be cleared before it is drawn into again).
#[derive(Debug, Default, Clone)]
struct DepthPlane {
    depth: std::sync::Arc<Vec<f32>>,
    dirty: Vec<RowSpan>,
}

/// Rasterization's writable view of the [`VisibilityBuffer`] for one frame
/// ([`VisibilityBuffer::begin_frame`]).
pub struct VisibilityBufferMut<'a> {
    /// Depth per pixel; below 1.0 at most inside [`depth_dirty`](Self::depth_dirty).
    pub depth: &'a mut [f32],
    /// Per row, the columns where [`depth`](Self::depth) may be below 1.0: an earlier
    /// frame's on entry; the writer must leave them covering what it drew.
    pub depth_dirty: &'a mut [RowSpan],
    /// See [`VisibilityBuffer::triangle`].
    pub triangle: &'a mut [u32],
    /// See [`VisibilityBuffer::barycentrics`].
    pub barycentrics: &'a mut [[f32; 2]],
    /// See [`VisibilityBuffer::spans`]: last frame's on entry.
    pub spans: &'a mut [RowSpan],
    /// See [`VisibilityBuffer::samples`].
    pub samples: &'a mut SampleBuffer,
}

impl VisibilityBuffer {
    /// Starts a frame of `width × height` pixels: takes the depth buffer the frame does not
    /// show (the older one), sized, and hands out the buffers to draw into, keeping
    /// allocations and (where the size is unchanged) the old contents, which the
    /// rasterizer clears where their spans say, each band of rows in parallel. A new size
    /// marks every row as needing its clear.
    pub fn begin_frame(&mut self, width: u32, height: u32) -> VisibilityBufferMut<'_> {
        let n = width as usize * height as usize;
        let rows = height as usize;
        let resized = (width, height) != (self.width, self.height)
            || self.triangle.len() != n
            || self.spans.len() != rows;
        std::mem::swap(&mut self.depth, &mut self.spare);
        self.width = width;
        self.height = height;
        self.triangle.resize(n, NO_TRIANGLE);
        self.barycentrics.resize(n, [0.0; 2]);
        if resized {
            self.spans.clear();
            self.spans.resize(rows, RowSpan::full(width));
            for plane in [&mut self.depth, &mut self.spare] {
                plane.dirty.clear();
                plane.dirty.resize(rows, RowSpan::full(width));
            }
        }
        // Unique unless a caller still holds a frame from two frames ago: then it keeps
        // its copy and this one is copied once.
        let depth = std::sync::Arc::make_mut(&mut self.depth.depth);
        if depth.len() != n || self.depth.dirty.len() != rows {
            depth.resize(n, 1.0);
            self.depth.dirty.clear();
            self.depth.dirty.resize(rows, RowSpan::full(width));
        }
        VisibilityBufferMut {
            depth,
            depth_dirty: &mut self.depth.dirty,
            triangle: &mut self.triangle,
            barycentrics: &mut self.barycentrics,
            spans: &mut self.spans,
            samples: &mut self.samples,
        }
    }

    /// Starts a frame with nothing drawn (depth 1, no triangle).
    pub fn begin_empty_frame(&mut self, width: u32, height: u32) {
        let b = self.begin_frame(width, height);
        b.depth.fill(1.0);
        b.triangle.fill(NO_TRIANGLE);
        b.spans.fill(RowSpan::EMPTY);
        b.depth_dirty.fill(RowSpan::EMPTY);
        b.samples.edges.iter_mut().for_each(Vec::clear);
    }

    /// This frame's depth per pixel, row-major (1.0 where nothing was drawn).
    pub fn depth(&self) -> &[f32] {
        &self.depth.depth
    }

    /// This frame's depth buffer, for the [`Frame`](crate::Frame) to show without a copy.
    pub fn shared_depth(&self) -> &std::sync::Arc<Vec<f32>> {
        &self.depth.depth
    }

    /// Bytes reserved by the depth buffers (for the memory tests).
    pub fn depth_capacity(&self) -> usize {
        self.depth.depth.capacity() + self.spare.depth.capacity()
    }
}

/// Linear RGBA per pixel (clear color where nothing was drawn): Shading writes the final
/// color of every opaque or alpha-tested surface (its textures applied); Texturing's blend
/// pass composes the blended draws into a [`BlendLayer`] of its own, which Output lays
/// over this buffer. Outside each row's
/// [`spans`](Self::spans) entry every pixel is [`clear`](Self::clear), so Output encodes that
/// part once per frame instead of per pixel.
#[derive(Resource, Debug, Default, Clone)]
pub struct ColorBuffer {
    /// Linear RGBA, row-major.
    pub color: Vec<Vec4>,
    /// Per row, the columns that may differ from `clear` (a writer outside them must widen
    /// them).
    pub spans: Vec<RowSpan>,
    /// The color of every pixel outside the spans.
    pub clear: Vec4,
}

impl ColorBuffer {
    /// Sizes the buffer for `height` rows of `width` pixels with `clear` outside the spans:
    /// after a change of size or clear color every pixel is reset to `clear` (spans empty);
    /// otherwise the contents are kept.
    pub fn prepare(&mut self, width: u32, height: u32, clear: Vec4) {
        let n = width as usize * height as usize;
        let same_clear =
            self.clear.to_array().map(f32::to_bits) == clear.to_array().map(f32::to_bits);
        if self.color.len() != n || self.spans.len() != height as usize || !same_clear {
            self.color.clear();
            self.color.resize(n, clear);
            self.spans.clear();
            self.spans.resize(height as usize, RowSpan::EMPTY);
            self.clear = clear;
        }
    }
}

/// Output of Texturing's blend pass: the blended (transparent) draws composed back to front
/// among themselves, per pixel, so that laying the layer over the opaque color gives what
/// composing each fragment over it in turn gives ("over" is associative). `rgb` is the
/// premultiplied color, `a` the transmittance (the product of every fragment's `1 − alpha`):
/// `final.rgb = layer.rgb + layer.a · opaque.rgb`, `final.a = 1 − layer.a + layer.a ·
/// opaque.a` ([`BlendLayer::over`]). Outside each row's [`spans`](Self::spans) entry every
/// pixel is [`BlendLayer::CLEAR`] (nothing blended); frames without blended draws leave the
/// layer empty and never allocate it.
#[derive(Resource, Debug, Default, Clone)]
pub struct BlendLayer {
    /// Premultiplied linear rgb and transmittance per pixel, row-major (empty until a
    /// frame blends something).
    pub layer: Vec<Vec4>,
    /// Per row, the columns where something was blended (empty: nothing in this row).
    pub spans: Vec<RowSpan>,
}

impl BlendLayer {
    /// A pixel with nothing blended: no color, everything behind shows through.
    pub const CLEAR: Vec4 = Vec4::new(0.0, 0.0, 0.0, 1.0);

    /// Composes a fragment of linear color `rgb` and opacity `alpha` in front of `layer`.
    #[inline]
    pub fn in_front(layer: Vec4, rgb: Vec3, alpha: f32) -> Vec4 {
        (rgb * alpha + layer.truncate() * (1.0 - alpha)).extend(layer.w * (1.0 - alpha))
    }

    /// The pixel `layer` laid over the opaque color `behind`.
    #[inline]
    pub fn over(layer: Vec4, behind: Vec4) -> Vec4 {
        (layer.truncate() + behind.truncate() * layer.w).extend(1.0 - layer.w + layer.w * behind.w)
    }

    /// The row spans, or none for a layer that holds nothing (never prepared).
    pub fn row(&self, y: usize) -> RowSpan {
        self.spans.get(y).copied().unwrap_or(RowSpan::EMPTY)
    }
}

/// Per-frame counters the stages record (reset at the start of every frame).
#[derive(Resource, Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct RenderStats {
    /// Meshes (re)built by the Modeling stage from changed curve, surface, L-system,
    /// terrain and wireframe components (0 in a frame where none changed).
    pub meshes_tessellated: u64,
    /// Mesh entities considered by Visibility.
    pub entities_submitted: u64,
    /// Of those, culled by the frustum test.
    pub entities_culled: u64,
    /// Triangles of the visible meshes entering Projection.
    pub triangles_in: u64,
    /// Triangles that crossed a clip plane and were clipped.
    pub triangles_clipped: u64,
    /// Triangles dropped entirely outside a clip plane.
    pub triangles_outside: u64,
    /// Triangles dropped as back faces.
    pub triangles_backface_culled: u64,
    /// Triangles dropped because they have zero area on screen (seen edge-on).
    pub triangles_degenerate: u64,
    /// Screen triangles handed to the rasterizer (after clipping).
    pub triangles_rasterized: u64,
    /// Pixels inside a triangle that reached the depth test.
    pub fragments_tested: u64,
    /// Of those, nearer than what was there.
    pub fragments_passed: u64,
    /// Pixels lit by Shading.
    pub pixels_shaded: u64,
    /// Texture lookups by Texturing (one per filtered sample).
    pub texture_samples: u64,
    /// Shadow views rendered (cascades, spot maps and cube faces).
    pub shadow_views: u64,
    /// Triangles rasterized into shadow maps, over all shadow views (on the GPU backend:
    /// the casters' triangles drawn into them).
    pub shadow_triangles: u64,
    /// Shadow-map texels inside a caster triangle that reached the depth test (CPU only:
    /// the GPU backend cannot count fragments that fail the test).
    pub shadow_fragments: u64,
    /// Of those, nearer than what the texel held, i.e. written into the map (both
    /// backends: the GPU backend counts them with an occlusion query per shadow view).
    pub shadow_fragments_passed: u64,
}

impl std::ops::AddAssign for RenderStats {
    /// Adds another view's counters (every field).
    fn add_assign(&mut self, other: RenderStats) {
        let RenderStats {
            meshes_tessellated: _,
            entities_submitted: _,
            entities_culled: _,
            triangles_in: _,
            triangles_clipped: _,
            triangles_outside: _,
            triangles_backface_culled: _,
            triangles_degenerate: _,
            triangles_rasterized: _,
            fragments_tested: _,
            fragments_passed: _,
            pixels_shaded: _,
            texture_samples: _,
            shadow_views: _,
            shadow_triangles: _,
            shadow_fragments: _,
            shadow_fragments_passed: _,
        } = other; // a new field must be added here too
        self.meshes_tessellated += other.meshes_tessellated;
        self.entities_submitted += other.entities_submitted;
        self.entities_culled += other.entities_culled;
        self.triangles_in += other.triangles_in;
        self.triangles_clipped += other.triangles_clipped;
        self.triangles_outside += other.triangles_outside;
        self.triangles_backface_culled += other.triangles_backface_culled;
        self.triangles_degenerate += other.triangles_degenerate;
        self.triangles_rasterized += other.triangles_rasterized;
        self.fragments_tested += other.fragments_tested;
        self.fragments_passed += other.fragments_passed;
        self.pixels_shaded += other.pixels_shaded;
        self.texture_samples += other.texture_samples;
        self.shadow_views += other.shadow_views;
        self.shadow_triangles += other.shadow_triangles;
        self.shadow_fragments += other.shadow_fragments;
        self.shadow_fragments_passed += other.shadow_fragments_passed;
    }
}

/// One view of a frame: which camera, where its picture went, its counters and time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewStats {
    /// The camera (`None`: no valid camera this pass).
    pub camera: Option<Entity>,
    /// Where its picture went.
    pub target: crate::camera::CameraTarget,
    /// The pass's counters (the frame's first pass also counts Modeling and Transform's).
    pub stats: RenderStats,
    /// Wall time of the pass, in nanoseconds.
    pub time_ns: u64,
}

/// The views of the last frame, in the order they rendered (texture targets first).
#[derive(Resource, Debug, Default, Clone)]
pub struct FrameViews(pub Vec<ViewStats>);

impl RenderStats {
    /// Average depth-tested fragments per shaded pixel (1.0: every covered pixel drawn once).
    pub fn overdraw(&self) -> f64 {
        if self.pixels_shaded == 0 {
            0.0
        } else {
            self.fragments_tested as f64 / self.pixels_shaded as f64
        }
    }
}

/// Errors the stages met while running the frame; `App::render` returns the first.
#[derive(Resource, Debug, Default, Clone)]
pub struct FrameErrors(pub Vec<LimnerError>);

impl FrameErrors {
    /// Records an error.
    pub fn push(&mut self, error: LimnerError) {
        self.0.push(error);
    }
}

/// The normal matrix of a model matrix: inverse transpose of its linear part, so normals
/// stay perpendicular under non-uniform scale.
pub fn normal_matrix(world: &Affine3A) -> Mat3A {
    world.matrix3.inverse().transpose()
}
