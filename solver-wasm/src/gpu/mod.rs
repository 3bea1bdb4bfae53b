//! GPU kernels through wgpu (feature `gpu`): WGSL sparse matrix-vector products, reductions and
//! vector updates for a mixed-precision PCG (`pcg`), and batched closest-point queries on the flat
//! layout of `bvh` (`closest`). The same WGSL runs natively (Vulkan, Metal, DX12; lavapipe in CI)
//! and in the browser (WebGPU).
//!
//! Everything that touches the device is `async`: WebGPU maps buffers asynchronously and a browser
//! cannot block. Native callers use the `*_blocking` wrappers (pollster). The synchronous wasm
//! pipeline of the app does not use this module (see `backend`): the browser path is proven by the
//! async wasm-bindgen tests.
//!
//! Failures never panic: no adapter, a lost device, an out-of-memory or validation error on the
//! device come back as `GpuError`, and the callers fall back to the CPU with its message.

#[cfg(not(target_arch = "wasm32"))]
pub mod backend;
pub mod closest;
pub mod pcg;

use std::fmt;
use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll, Waker};

use wgpu::util::DeviceExt;

/// Why the GPU path could not run.
#[derive(Debug, Clone, PartialEq)]
pub enum GpuError {
    /// No adapter (no GPU driver, WebGPU missing, or the backends were restricted to none).
    NoAdapter(String),
    /// The device could not be opened with the limits the kernels need.
    Device(String),
    /// The device reported an out-of-memory error or a buffer exceeds its limits.
    OutOfMemory(String),
    /// The device was lost or reported a validation or internal error.
    Lost(String),
    /// The f32 solve failed to reach the tolerance (refinement stalled, iteration cap).
    NotConverged(String),
    /// The input is not what the kernels take (sizes, non-finite values).
    Input(String),
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GpuError::NoAdapter(m) => write!(f, "no GPU adapter: {m}"),
            GpuError::Device(m) => write!(f, "the GPU device could not be opened: {m}"),
            GpuError::OutOfMemory(m) => write!(f, "out of GPU memory: {m}"),
            GpuError::Lost(m) => write!(f, "the GPU device failed: {m}"),
            GpuError::NotConverged(m) => write!(f, "the GPU solve did not converge: {m}"),
            GpuError::Input(m) => write!(f, "GPU input: {m}"),
        }
    }
}

impl std::error::Error for GpuError {}

impl From<GpuError> for crate::Error {
    fn from(e: GpuError) -> Self {
        match e {
            GpuError::Input(m) => crate::Error::input(m),
            other => crate::Error::internal(other.to_string()),
        }
    }
}

pub type GpuResult<T> = std::result::Result<T, GpuError>;

/// How to find an adapter.
#[derive(Debug, Clone)]
pub struct GpuOptions {
    /// Backends to try; default: `WGPU_BACKEND` from the environment, else every backend.
    pub backends: wgpu::Backends,
}

impl Default for GpuOptions {
    fn default() -> Self {
        Self { backends: wgpu::Backends::all().with_env() }
    }
}

/// An open device with the kernels compiled.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// "name (backend, device type)".
    pub adapter_name: String,
    /// True for a software adapter (lavapipe, SwiftShader, WARP): timings are not a GPU's.
    pub software: bool,
    errors: Arc<Mutex<Vec<String>>>,
    pub(crate) linear: wgpu::ShaderModule,
    pub(crate) closest: wgpu::ShaderModule,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext").field("adapter", &self.adapter_name).field("software", &self.software).finish()
    }
}

impl GpuContext {
    /// Opens the first adapter of `options.backends` (high performance preferred) with the default
    /// limits raised to the adapter's buffer sizes (big meshes need > 128 MiB bindings).
    ///
    /// # Errors
    /// `GpuError::NoAdapter` or `GpuError::Device`.
    pub async fn new(options: &GpuOptions) -> GpuResult<GpuContext> {
        if options.backends.is_empty() {
            return Err(GpuError::NoAdapter("no backend allowed (WGPU_BACKEND or the options name none)".into()));
        }
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        descriptor.backends = options.backends;
        let instance = wgpu::Instance::new(descriptor);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions { power_preference: wgpu::PowerPreference::HighPerformance, ..Default::default() })
            .await
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let available = adapter.limits();
        // the default limits (8 storage buffers a stage), with buffers as large as the adapter binds
        let limits =
            wgpu::Limits { max_storage_buffer_binding_size: available.max_storage_buffer_binding_size, max_buffer_size: available.max_buffer_size, ..wgpu::Limits::default() };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor { label: Some("garment-solver"), required_limits: limits, ..Default::default() })
            .await
            .map_err(|e| GpuError::Device(e.to_string()))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut list) = sink.lock() {
                list.push(e.to_string());
            }
        }));
        let lost = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut list) = lost.lock() {
                list.push(format!("device lost ({reason:?}): {message}"));
            }
        });
        let linear = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("linear.wgsl"), source: wgpu::ShaderSource::Wgsl(include_str!("linear.wgsl").into()) });
        let closest =
            device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("closest.wgsl"), source: wgpu::ShaderSource::Wgsl(include_str!("closest.wgsl").into()) });
        let software =
            info.device_type == wgpu::DeviceType::Cpu || ["llvmpipe", "lavapipe", "swiftshader", "warp", "software"].iter().any(|s| info.name.to_lowercase().contains(s));
        let context = GpuContext { adapter_name: format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type), software, device, queue, errors, linear, closest };
        context.check("compiling the kernels")?;
        Ok(context)
    }

    /// `new` for native callers.
    ///
    /// # Errors
    /// As `new`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn new_blocking(options: &GpuOptions) -> GpuResult<GpuContext> {
        pollster::block_on(Self::new(options))
    }

    /// Fails with the first error the device reported since the last check (validation, OOM, loss).
    pub(crate) fn check(&self, during: &str) -> GpuResult<()> {
        let mut list = self.errors.lock().map_err(|_| GpuError::Lost("error list poisoned".into()))?;
        if list.is_empty() {
            return Ok(());
        }
        let message = format!("{during}: {}", list.join("; "));
        list.clear();
        if message.to_lowercase().contains("out of memory") || message.to_lowercase().contains("outofmemory") {
            Err(GpuError::OutOfMemory(message))
        } else {
            Err(GpuError::Lost(message))
        }
    }

    /// Fails early when a buffer of `bytes` exceeds what the device binds.
    pub(crate) fn check_size(&self, bytes: u64, what: &str) -> GpuResult<()> {
        let limits = self.device.limits();
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if bytes > max {
            return Err(GpuError::OutOfMemory(format!("{what} needs a {:.0} MiB buffer; the device binds at most {:.0} MiB", bytes as f64 / 1048576.0, max as f64 / 1048576.0)));
        }
        Ok(())
    }

    /// A storage buffer holding `data` (at least 16 bytes: an empty array binds one zero vec4, the
    /// smallest binding of the kernels' arrays).
    pub(crate) fn storage<T: bytemuck::Pod>(&self, label: &str, data: &[T]) -> GpuResult<wgpu::Buffer> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        self.check_size(bytes.len() as u64, label)?;
        let zero = [0u8; 16];
        Ok(self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: if bytes.is_empty() { &zero } else { bytes },
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        }))
    }

    /// A zeroed storage buffer of `count` f32 (or u32) words.
    pub(crate) fn storage_zeroed(&self, label: &str, count: usize) -> GpuResult<wgpu::Buffer> {
        let bytes = 4 * count.max(4) as u64;
        self.check_size(bytes, label)?;
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }))
    }

    pub(crate) fn uniform<T: bytemuck::Pod>(&self, label: &str, value: &T) -> wgpu::Buffer {
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::bytes_of(value),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        })
    }

    pub(crate) fn pipeline(&self, module: &wgpu::ShaderModule, entry: &str) -> wgpu::ComputePipeline {
        self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    }

    /// A bind group for `pipeline`'s group 0 with `buffers` at bindings 0, 1, ...
    pub(crate) fn bind(&self, pipeline: &wgpu::ComputePipeline, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &pipeline.get_bind_group_layout(0), entries: &entries })
    }

    /// Reads `count` 32-bit words of `buffer` from word `offset` (copy to a staging buffer, map).
    pub(crate) async fn read_words<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, offset: usize, count: usize) -> GpuResult<Vec<T>> {
        let bytes = 4 * count as u64;
        if bytes == 0 {
            return Ok(Vec::new());
        }
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.copy_buffer_to_buffer(buffer, 4 * offset as u64, &staging, 0, bytes);
        self.queue.submit([encoder.finish()]);
        let mapped = MapFuture::default();
        let state = mapped.state.clone();
        staging.map_async(wgpu::MapMode::Read, .., move |result| {
            if let Ok(mut s) = state.lock() {
                s.result = Some(result.map_err(|e| e.to_string()));
                if let Some(w) = s.waker.take() {
                    w.wake();
                }
            }
        });
        #[cfg(not(target_arch = "wasm32"))]
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Lost(format!("waiting for the device: {e}")))?;
        mapped.await.map_err(|e| GpuError::Lost(format!("mapping a read-back buffer: {e}")))?;
        self.check("reading results back")?;
        let data = {
            let view = staging.get_mapped_range(..).map_err(|e| GpuError::Lost(format!("read-back view: {e:?}")))?;
            bytemuck::cast_slice::<u8, T>(&view).to_vec()
        };
        staging.unmap();
        Ok(data)
    }

    /// The dispatch grid for `count` invocations in workgroups of `width` (2D past 65,535 groups).
    pub(crate) fn grid(&self, count: usize, width: usize) -> (u32, u32) {
        let groups = count.div_ceil(width).max(1);
        let max = self.device.limits().max_compute_workgroups_per_dimension as usize;
        if groups <= max {
            (groups as u32, 1)
        } else {
            let y = groups.div_ceil(max);
            (groups.div_ceil(y) as u32, y as u32)
        }
    }
}

#[derive(Default)]
struct MapState {
    result: Option<std::result::Result<(), String>>,
    waker: Option<Waker>,
}

/// Resolves when the `map_async` callback has run (immediately after a native poll; on the next
/// turn of the event loop in a browser).
#[derive(Default)]
struct MapFuture {
    state: Arc<Mutex<MapState>>,
}

impl Future for MapFuture {
    type Output = std::result::Result<(), String>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let Ok(mut state) = self.state.lock() else {
            return Poll::Ready(Err("map state poisoned".into()));
        };
        match state.result.take() {
            Some(result) => Poll::Ready(result),
            None => {
                state.waker = Some(cx.waker().clone());
                Poll::Pending
            }
        }
    }
}
