//! Opening a GPU: instance, adapter, device and queue, with typed errors that say what was
//! tried. `LIMNER_BACKENDS` (`vulkan`, `gl`, `vulkan,gl`, `all`) picks the wgpu backends.

use bevy_ecs::prelude::*;
use limner_engine::{LimnerError, Result};
use std::sync::{Arc, Mutex, PoisonError};

/// The wgpu backend flags, re-exported for callers of [`parse_backends`].
pub use wgpu::Backends;

/// The device the GPU backend renders with.
#[derive(Resource, Clone)]
pub struct GpuContext {
    /// The wgpu device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says about itself.
    pub info: wgpu::AdapterInfo,
    /// Whether the device copies depth textures into buffers (not on OpenGL: WebGPU's
    /// downlevel `DEPTH_TEXTURE_AND_BUFFER_COPIES`).
    pub(crate) copies_depth: bool,
    /// Errors wgpu reported asynchronously (validation, out of memory, device lost).
    reported: Arc<Mutex<Vec<LimnerError>>>,
}

impl std::fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GpuContext({})", self.adapter_name())
    }
}

/// The backends `LIMNER_BACKENDS` names, or `None` when it is unset.
pub(crate) fn backends_from_env() -> Result<Option<wgpu::Backends>> {
    match std::env::var("LIMNER_BACKENDS") {
        Err(_) => Ok(None),
        Ok(list) => parse_backends(&list).map(Some),
    }
}

/// Parses a comma-separated list of `vulkan`, `gl`, `metal`, `dx12` or `all`.
pub fn parse_backends(list: &str) -> Result<wgpu::Backends> {
    let mut backends = wgpu::Backends::empty();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        backends |= match name.to_ascii_lowercase().as_str() {
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "gl" | "gles" | "opengl" => wgpu::Backends::GL,
            "metal" => wgpu::Backends::METAL,
            "dx12" => wgpu::Backends::DX12,
            "all" => wgpu::Backends::all(),
            _ => {
                return Err(LimnerError::InvalidParameter {
                    name: "LIMNER_BACKENDS",
                    value: list.to_string(),
                    expected: "a comma-separated list of vulkan, gl, metal, dx12, all",
                });
            }
        };
    }
    if backends.is_empty() {
        return Err(LimnerError::InvalidParameter {
            name: "LIMNER_BACKENDS",
            value: list.to_string(),
            expected: "at least one backend",
        });
    }
    Ok(backends)
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl GpuContext {
    /// This device, reading each frame's depth back through a color target, as it is read
    /// on a device that cannot copy depth into buffers (OpenGL): that path, tested on any
    /// device.
    pub fn reading_depth_through_color(mut self) -> Self {
        self.copies_depth = false;
        self
    }

    /// Whether the backend renders into multisampled targets that may also be bound, as
    /// the multisampled depth resolve needs (not wgpu's OpenGL backend, gfx-rs/wgpu#6084).
    pub fn renders_bindable_multisampled(&self) -> bool {
        self.info.backend != wgpu::Backend::Gl
    }

    /// A 2D render target of `width × height` pixels, `samples` per pixel, one mip level,
    /// usable as `usage` too (every frame-sized target of the backend is made here).
    pub(crate) fn render_target(
        &self,
        label: &str,
        format: wgpu::TextureFormat,
        (width, height): (u32, u32),
        samples: u32,
        usage: wgpu::TextureUsages,
    ) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
            view_formats: &[],
        })
    }

    /// Opens the best adapter among the backends `LIMNER_BACKENDS` names; when it is unset,
    /// Vulkan first (a GPU, or lavapipe) and GL if Vulkan has no adapter.
    pub fn new() -> Result<Self> {
        if let Some(backends) = backends_from_env()? {
            return Self::with_backends(backends);
        }
        match Self::with_backends(wgpu::Backends::VULKAN) {
            Err(LimnerError::NoGpuAdapter {
                backends: vk,
                adapters: vk_seen,
            }) => Self::with_backends(wgpu::Backends::GL).map_err(|e| match e {
                LimnerError::NoGpuAdapter { backends, adapters } => LimnerError::NoGpuAdapter {
                    backends: format!("{vk}, then {backends}"),
                    adapters: format!("{vk_seen}; {adapters}"),
                },
                other => other,
            }),
            other => other,
        }
    }

    /// Opens the best adapter among `backends`.
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let seen: Vec<String> = pollster::block_on(instance.enumerate_adapters(backends))
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
            })
            .collect();
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| LimnerError::NoGpuAdapter {
            backends: format!("{backends:?} ({e})"),
            adapters: if seen.is_empty() {
                "none".into()
            } else {
                seen.join(", ")
            },
        })?;
        let info = adapter.get_info();
        let copies_depth = adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::DEPTH_TEXTURE_AND_BUFFER_COPIES);
        let name = format!("{} ({:?})", info.name, info.backend);
        // Timestamp queries time the shadow passes where the adapter has them (optional:
        // without them the CPU time recording a pass is reported instead);
        // `LIMNER_GPU_TIMESTAMPS=0` leaves them off.
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY)
            && std::env::var("LIMNER_GPU_TIMESTAMPS").map_or(true, |v| v != "0");
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("limner"),
            required_features: if timestamps {
                wgpu::Features::TIMESTAMP_QUERY
            } else {
                wgpu::Features::empty()
            },
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| LimnerError::Gpu {
            adapter: name.clone(),
            message: format!("requesting a device: {e}"),
        })?;
        let reported = Arc::new(Mutex::new(Vec::new()));
        {
            let reported = reported.clone();
            let adapter = name.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                let error = match e {
                    wgpu::Error::OutOfMemory { .. } => LimnerError::GpuOutOfMemory {
                        adapter: adapter.clone(),
                        message: e.to_string(),
                    },
                    other => LimnerError::Gpu {
                        adapter: adapter.clone(),
                        message: other.to_string(),
                    },
                };
                lock(&reported).push(error);
            }));
        }
        {
            let reported = reported.clone();
            let adapter = name.clone();
            device.set_device_lost_callback(move |reason, message| {
                lock(&reported).push(LimnerError::Gpu {
                    adapter: adapter.clone(),
                    message: format!("device lost ({reason:?}): {message}"),
                });
            });
        }
        Ok(Self {
            device,
            queue,
            info,
            copies_depth,
            reported,
        })
    }

    /// `"name (backend)"` of the adapter.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// Errors wgpu reported since the last call.
    pub fn take_errors(&self) -> Vec<LimnerError> {
        std::mem::take(&mut *lock(&self.reported))
    }

    /// An error about this adapter.
    pub fn error(&self, message: impl Into<String>) -> LimnerError {
        LimnerError::Gpu {
            adapter: self.adapter_name(),
            message: message.into(),
        }
    }
}
