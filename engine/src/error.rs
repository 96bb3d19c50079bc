//! Typed errors for everything a user can get wrong: sizes, parameters, meshes, handles, files.

use std::path::PathBuf;

/// Every error limner reports. Library code returns these instead of panicking on user input.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum LimnerError {
    /// A render target or texture with a zero or absurdly large side.
    #[error("invalid size {width}x{height}: both sides must be in 1..={max}")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// Largest side accepted.
        max: u32,
    },
    /// A mesh attribute holds NaN or an infinity.
    #[error("mesh {attribute}[{index}] is not finite ({value})")]
    NonFiniteVertex {
        /// Which attribute (`positions`, `normals`, `uvs`, `colors`).
        attribute: &'static str,
        /// Vertex index.
        index: usize,
        /// The offending value, printed.
        value: String,
    },
    /// A triangle index points past the vertex array.
    #[error(
        "mesh indices[{position}] = {value} is out of range (the mesh has {vertex_count} vertices)"
    )]
    IndexOutOfRange {
        /// Position in the index array.
        position: usize,
        /// The index found there.
        value: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// The index array is not a whole number of triangles.
    #[error("mesh has {len} indices, which is not a multiple of 3 (triangle list)")]
    IndicesNotTriangles {
        /// Length of the index array.
        len: usize,
    },
    /// A line list whose index array has an odd length.
    #[error("line mesh has {len} indices, which is not a multiple of 2 (line list)")]
    IndicesNotLines {
        /// Length of the index array.
        len: usize,
    },
    /// A per-vertex attribute array does not match the position count.
    #[error(
        "mesh attribute {attribute} has {len} entries but the mesh has {vertex_count} vertices"
    )]
    AttributeLength {
        /// Which attribute.
        attribute: &'static str,
        /// Its length.
        len: usize,
        /// Number of positions.
        vertex_count: usize,
    },
    /// A camera whose parameters describe no valid projection.
    #[error("invalid camera: {0}")]
    InvalidCamera(String),
    /// A parameter outside its documented range (a light's range, a shape's segment count, ...).
    #[error("invalid parameter {name} = {value}: {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, printed.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// A transform (or the product of a hierarchy of them) with NaN or infinite entries.
    #[error("entity {entity} has a non-finite transform")]
    NonFiniteTransform {
        /// The entity, printed.
        entity: String,
    },
    /// A component refers to an asset that is not in its store.
    #[error(
        "missing {kind} asset: handle {index} is not in the store (referenced by entity {entity})"
    )]
    MissingAsset {
        /// Asset kind: `mesh`, `material` or `texture`.
        kind: &'static str,
        /// The handle's index.
        index: u32,
        /// The entity (or material) that referred to it, printed.
        entity: String,
    },
    /// Texture data whose length does not match its size.
    #[error("texture data has {len} bytes, expected {expected} for {width}x{height} RGBA8")]
    TextureDataLength {
        /// Bytes given.
        len: usize,
        /// Bytes expected.
        expected: usize,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// The scene has no active camera to render from.
    #[error("the scene has no active Camera entity with a Transform")]
    NoCamera,
    /// A time step that is negative, NaN or infinite.
    #[error("invalid time step {0}: it must be finite and >= 0")]
    InvalidTimeStep(f32),
    /// No GPU adapter could be found for the GPU backend.
    #[error(
        "no GPU adapter found (backends tried: {backends}; adapters seen: {adapters}); install a Vulkan driver (e.g. mesa-vulkan-drivers for lavapipe) or set LIMNER_BACKENDS=gl"
    )]
    NoGpuAdapter {
        /// The wgpu backends that were tried.
        backends: String,
        /// Every adapter that was enumerated, with its backend (may be empty).
        adapters: String,
    },
    /// The GPU device could not be created, was lost, or reported a validation error.
    #[error("GPU error on {adapter}: {message}")]
    Gpu {
        /// The adapter in use.
        adapter: String,
        /// What went wrong.
        message: String,
    },
    /// The GPU ran out of memory.
    #[error("GPU out of memory on {adapter}: {message}")]
    GpuOutOfMemory {
        /// The adapter in use.
        adapter: String,
        /// What was being allocated.
        message: String,
    },
    /// A texture format or size the GPU cannot use.
    #[error("GPU cannot use this texture on {adapter}: {message}")]
    GpuUnsupportedTexture {
        /// The adapter in use.
        adapter: String,
        /// Which texture and why.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A scene file (glTF) that cannot be loaded: names the file and the glTF path of the
    /// offending element, e.g. `meshes[3].primitives[0].indices`.
    #[error("{path}: {location}: {message}")]
    Scene {
        /// The file.
        path: PathBuf,
        /// JSON path inside the file (`(file)` when it concerns the whole file).
        location: String,
        /// What is wrong.
        message: String,
    },
    /// Encoding or decoding an image failed.
    #[error("{path}: image error: {message}")]
    Image {
        /// The file.
        path: PathBuf,
        /// What the image codec said.
        message: String,
    },
    /// A curve or surface given fewer control points than its degree needs.
    #[error("{shape} needs at least {min} control points, got {got}")]
    TooFewControlPoints {
        /// The kind of curve or surface.
        shape: &'static str,
        /// Control points given (along one direction for surfaces).
        got: usize,
        /// The least it accepts.
        min: usize,
    },
    /// A control point holding NaN or an infinity.
    #[error("{shape} control point {index} is not finite ({value})")]
    NonFiniteControlPoint {
        /// The kind of curve or surface.
        shape: &'static str,
        /// Its index in the control net (row-major for surfaces).
        index: usize,
        /// The offending point, printed.
        value: String,
    },
    /// A rational weight that is not finite and > 0 (a weight ≤ 0 can put a pole on the curve).
    #[error("{shape} weight {index} = {value} must be finite and > 0")]
    InvalidWeight {
        /// The kind of curve or surface.
        shape: &'static str,
        /// Its index.
        index: usize,
        /// The weight given.
        value: f32,
    },
    /// A curve degree outside what the shape accepts (degree 0 describes no curve).
    #[error("{shape} degree {degree} is invalid: {expected}")]
    InvalidDegree {
        /// The kind of curve or surface.
        shape: &'static str,
        /// The degree given.
        degree: usize,
        /// What is accepted.
        expected: &'static str,
    },
    /// A knot vector that is not finite and non-decreasing, or whose length does not match.
    #[error("{shape} knot vector is invalid: {message}")]
    InvalidKnotVector {
        /// The kind of curve or surface.
        shape: &'static str,
        /// What is wrong, with the offending index and values.
        message: String,
    },
    /// An L-system symbol that has neither a rule nor a turtle meaning (strict mode).
    #[error("L-system symbol {symbol:?} at {position} in {place} is unknown (strict mode)")]
    UnknownSymbol {
        /// The symbol.
        symbol: char,
        /// Its position (in chars) in the axiom or rule body.
        position: usize,
        /// `axiom` or `rule for 'X'`.
        place: String,
    },
    /// Several errors reported in one frame ([`crate::App::render`] returns a lone error as
    /// itself), in the order the stages reported them.
    #[error("{} errors in this frame: {}", .0.len(), numbered(.0))]
    Several(Vec<LimnerError>),
    /// A frame, texture or scene larger than the stated limit (see docs/RELIABILITY.md):
    /// refused before anything of that size is allocated.
    #[error("{what} needs {needed} {unit}, more than the limit of {limit} {unit}")]
    LimitExceeded {
        /// What was too large (`render target color+depth`, `image images[2]`, ...).
        what: String,
        /// How much it needs.
        needed: u64,
        /// The limit.
        limit: u64,
        /// The unit of both (`bytes`, `triangles`, `pixels`).
        unit: &'static str,
    },
}

/// `1) first; 2) second; ...`, for [`LimnerError::Several`].
fn numbered(errors: &[LimnerError]) -> String {
    let mut out = String::new();
    for (i, e) in errors.iter().enumerate() {
        if i > 0 {
            out.push_str("; ");
        }
        out.push_str(&format!("{}) {e}", i + 1));
    }
    out
}

/// `Result` with [`LimnerError`].
pub type Result<T, E = LimnerError> = std::result::Result<T, E>;

impl LimnerError {
    /// An `image` crate error about `path`: I/O errors as [`LimnerError::Io`], the rest
    /// (decoding, encoding, unsupported formats) as [`LimnerError::Image`].
    pub fn from_image(path: &std::path::Path, e: image::ImageError) -> Self {
        match e {
            image::ImageError::IoError(io) => LimnerError::Io {
                path: path.to_owned(),
                message: io.to_string(),
            },
            other => LimnerError::Image {
                path: path.to_owned(),
                message: other.to_string(),
            },
        }
    }
}
