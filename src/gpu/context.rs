//! Acquiring a wgpu adapter and device. Only the binary and test set-up call
//! this; library code takes `&wgpu::Device` and `&wgpu::Queue`.
//!
//! Adapter choice: the Vulkan backend (or those named by `WGPU_BACKEND`);
//! among its adapters, the first whose name contains `WGPU_ADAPTER_NAME`
//! (case-insensitive) when that is set, otherwise the best by device type:
//! discrete, integrated, virtual, CPU (lavapipe), other.

use crate::error::Error;

/// A device ready to render, with the adapter it came from.
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's description.
    pub info: wgpu::AdapterInfo,
}

/// The backends glint looks at: `WGPU_BACKEND` when set, else Vulkan.
fn backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN)
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends();
    wgpu::Instance::new(desc)
}

/// Preference rank of a device type (lower is better).
fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// Every adapter the instance sees, and the index of the one glint would
/// choose (if any).
pub fn list_adapters() -> (Vec<wgpu::AdapterInfo>, Option<usize>) {
    let adapters = pollster::block_on(instance().enumerate_adapters(backends()));
    let infos: Vec<_> = adapters.iter().map(|a| a.get_info()).collect();
    let chosen = choose(&infos).ok();
    (infos, chosen)
}

fn choose(infos: &[wgpu::AdapterInfo]) -> Result<usize, Error> {
    if infos.is_empty() {
        return Err(Error::NoAdapter(
            "no Vulkan adapter found (install a Vulkan driver; on a machine without a GPU: apt-get install mesa-vulkan-drivers)".into(),
        ));
    }
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let wanted = wanted.to_lowercase();
        return infos
            .iter()
            .position(|i| i.name.to_lowercase().contains(&wanted))
            .ok_or_else(|| Error::NoAdapter(format!("no adapter name contains WGPU_ADAPTER_NAME={wanted:?}")));
    }
    Ok((0..infos.len()).min_by_key(|&i| rank(infos[i].device_type)).unwrap_or(0))
}

/// Acquires the chosen adapter's device, with the adapter's own limits (not
/// wgpu's lower defaults), so large scenes get the largest buffers the
/// hardware allows.
pub fn acquire() -> Result<GpuContext, Error> {
    let instance = instance();
    let adapters = pollster::block_on(instance.enumerate_adapters(backends()));
    let infos: Vec<_> = adapters.iter().map(|a| a.get_info()).collect();
    let index = choose(&infos)?;
    let adapter = &adapters[index];
    let desc = wgpu::DeviceDescriptor {
        label: Some("glint"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc))
        .map_err(|e| Error::gpu_caused(format!("cannot open device on {}: {e}", infos[index].name), e))?;
    watch(&device);
    Ok(GpuContext { device, queue, info: infos[index].clone() })
}

/// The first failure the device reported outside an error scope (an
/// uncaptured error, or the device lost), as one line: wgpu's default
/// handler would panic; glint keeps it here and the next readback ends
/// the render with it (see `renderer::map_read`).
static DEVICE_FAULT: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// The failure the device reported, if any (see [`DEVICE_FAULT`]).
pub fn device_fault() -> Option<String> {
    DEVICE_FAULT.lock().ok().and_then(|f| f.clone())
}

/// Records the first failure of the device.
fn record_fault(message: String) {
    if let Ok(mut fault) = DEVICE_FAULT.lock() {
        fault.get_or_insert(message.replace('\n', " ").trim().to_string());
    }
}

/// Routes `device`'s uncaptured errors and its loss to [`device_fault`]
/// rather than to a panic.
fn watch(device: &wgpu::Device) {
    device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| record_fault(e.to_string())));
    device.set_device_lost_callback(|reason, message| {
        // Dropping the device at exit is not a failure
        if reason != wgpu::DeviceLostReason::Destroyed {
            record_fault(format!("the device was lost ({reason:?}): {message}"));
        }
    });
}

/// A mapping failure injected by `GLINT_FAULT=map:N` (the N-th readback of
/// the process fails), for the tests of what a failing device does.
pub(crate) fn injected_map_failure() -> Option<String> {
    static COUNT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let fault = std::env::var("GLINT_FAULT").ok()?;
    let n: u32 = fault.strip_prefix("map:")?.parse().ok()?;
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
    (k == n).then(|| format!("injected failure (GLINT_FAULT={fault})"))
}

/// A one-line description of an adapter: name, backend, type, driver.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    let driver = match (info.driver.is_empty(), info.driver_info.is_empty()) {
        (false, false) => format!("{} {}", info.driver, info.driver_info),
        (false, true) => info.driver.clone(),
        (true, false) => info.driver_info.clone(),
        (true, true) => "unknown driver".into(),
    };
    format!("{} ({:?}, {:?}, {})", info.name, info.backend, info.device_type, driver)
}

/// A device that can present to a window, with the surface it presents to.
pub struct WindowContext {
    /// The device, its queue and the adapter's description.
    pub gpu: GpuContext,
    /// The window's surface, created on the same instance as the device.
    pub surface: wgpu::Surface<'static>,
    /// The adapter, for the surface's capabilities.
    pub adapter: wgpu::Adapter,
}

/// Acquires a device for a window: an instance that knows the window
/// system's display (wgpu 29+ needs it for presentation), the window's
/// surface, and the adapter chosen as [`acquire`] chooses among those that
/// can present to that surface, with the adapter's own limits.
pub fn acquire_for_window(
    display: Box<dyn wgpu::wgt::WgpuHasDisplayHandle>,
    window: impl Into<wgpu::SurfaceTarget<'static>>,
) -> Result<WindowContext, Error> {
    let mut desc = wgpu::InstanceDescriptor::new_with_display_handle_from_env(display);
    desc.backends = backends();
    let instance = wgpu::Instance::new(desc);
    let surface = instance
        .create_surface(window)
        .map_err(|e| Error::gpu_caused(format!("cannot create the window's surface: {e}"), e))?;
    let adapters: Vec<_> = pollster::block_on(instance.enumerate_adapters(backends()))
        .into_iter()
        .filter(|a| a.is_surface_supported(&surface))
        .collect();
    let infos: Vec<_> = adapters.iter().map(|a| a.get_info()).collect();
    let index = choose(&infos)?;
    let adapter = adapters[index].clone();
    let desc = wgpu::DeviceDescriptor {
        label: Some("glint view"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc))
        .map_err(|e| Error::gpu_caused(format!("cannot open device on {}: {e}", infos[index].name), e))?;
    watch(&device);
    Ok(WindowContext { gpu: GpuContext { device, queue, info: infos[index].clone() }, surface, adapter })
}

/// A device for GPU tests, or `None` (after printing why) when there is no
/// adapter and the GPU is not [required](crate::testing::gpu_required): the test then
/// says that it skips.
///
/// # Panics
/// When the GPU is required and there is none.
#[doc(hidden)]
pub fn acquire_for_tests() -> Option<GpuContext> {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // Silence Mesa's loader warning (see src/main.rs)
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    match acquire() {
        Ok(ctx) => {
            eprintln!("GPU tests run on {}", describe(&ctx.info));
            Some(ctx)
        }
        Err(e) => {
            assert!(!crate::testing::gpu_required(), "GLINT_REQUIRE_GPU=1 but no GPU: {e}");
            eprintln!("no GPU for the GPU tests: {e}");
            None
        }
    }
}
