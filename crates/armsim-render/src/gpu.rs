//! Picks a wgpu adapter with no window and no surface, on a real GPU when there is one and on
//! Mesa's software rasterisers (llvmpipe through GL, lavapipe through Vulkan) when there is not.

use crate::error::RenderError;

/// An open device and what it runs on.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's description (name, backend, type, driver).
    pub info: wgpu::AdapterInfo,
    pub(crate) adapter: wgpu::Adapter,
    /// The first uncaptured device error (validation, out of memory), taken by the renderers.
    pub(crate) errors: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Gpu({})", describe(&self.info))
    }
}

/// `name (backend, type, driver)`.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    let driver = if info.driver.is_empty() {
        String::new()
    } else {
        format!(", {} {}", info.driver, info.driver_info)
    };
    format!(
        "{} ({:?}, {:?}{})",
        info.name, info.backend, info.device_type, driver
    )
    .trim_end()
    .to_string()
}

/// The backends `WGPU_BACKEND` names (a comma list of vulkan, gl, metal, dx12), or every native
/// backend when it is unset.
pub fn backends_from_env() -> Result<wgpu::Backends, RenderError> {
    match std::env::var("WGPU_BACKEND") {
        Err(_) => Ok(wgpu::Backends::VULKAN
            | wgpu::Backends::GL
            | wgpu::Backends::METAL
            | wgpu::Backends::DX12),
        Ok(list) => {
            let mut b = wgpu::Backends::empty();
            for name in list.split(',').map(|s| s.trim().to_ascii_lowercase()) {
                b |= match name.as_str() {
                    "vulkan" | "vk" => wgpu::Backends::VULKAN,
                    "gl" | "gles" | "opengl" => wgpu::Backends::GL,
                    "metal" | "mtl" => wgpu::Backends::METAL,
                    "dx12" | "d3d12" => wgpu::Backends::DX12,
                    other => {
                        return Err(RenderError::invalid(
                            "WGPU_BACKEND",
                            format!("unknown backend `{other}` in `{list}`: expected a comma list of vulkan, gl, metal, dx12"),
                        ))
                    }
                };
            }
            Ok(b)
        }
    }
}

/// Rank of an adapter: real GPUs first, then virtual ones, then CPU rasterisers, then anything
/// else; within a kind Vulkan/Metal/DX12 before GL (lavapipe before GL's llvmpipe: wgpu's GL
/// backend gives no 4× MSAA here).
fn rank(info: &wgpu::AdapterInfo) -> u32 {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    kind * 2 + backend
}

/// Opens the best adapter among `WGPU_BACKEND`'s backends (`WGPU_ADAPTER_NAME`, a substring of the
/// adapter's name, narrows the choice). The error lists every adapter seen and why none served.
pub fn open() -> Result<Gpu, RenderError> {
    open_with(backends_from_env()?)
}

/// Opens the best adapter among `backends` (ignoring `WGPU_BACKEND`; `WGPU_ADAPTER_NAME` still
/// narrows the choice).
pub fn open_with(backends: wgpu::Backends) -> Result<Gpu, RenderError> {
    let wanted_name = std::env::var("WGPU_ADAPTER_NAME")
        .ok()
        .map(|s| s.to_ascii_lowercase());
    let mut tried = Vec::new();
    // Vulkan/Metal/DX12 first; GL only when they give nothing (probing GL's EGL drags in
    // display-server checks and messages on headless machines).
    let primary = backends & !wgpu::Backends::GL;
    for group in [primary, backends & wgpu::Backends::GL] {
        if group.is_empty() {
            continue;
        }
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = group;
        desc.flags = wgpu::InstanceFlags::empty().with_env();
        desc.backend_options = wgpu::BackendOptions::default().with_env();
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(group));
        adapters.sort_by_key(|a| rank(&a.get_info()));
        for adapter in adapters {
            let info = adapter.get_info();
            if let Some(w) = &wanted_name {
                if !info.name.to_ascii_lowercase().contains(w.as_str()) {
                    tried.push(format!(
                        "{} (skipped: WGPU_ADAPTER_NAME={w})",
                        describe(&info)
                    ));
                    continue;
                }
            }
            let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
            let request = wgpu::DeviceDescriptor {
                label: Some("armsim"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            };
            match pollster::block_on(adapter.request_device(&request)) {
                Ok((device, queue)) => {
                    let errors = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
                    let slot = errors.clone();
                    device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
                        let mut slot = slot.lock().unwrap_or_else(|p| p.into_inner());
                        if slot.is_none() {
                            *slot = Some(e.to_string());
                        }
                    }));
                    return Ok(Gpu {
                        device,
                        queue,
                        info,
                        adapter,
                        errors,
                    });
                }
                Err(e) => tried.push(format!("{} (refused a device: {e})", describe(&info))),
            }
        }
    }
    let names: Vec<&str> = [
        (wgpu::Backends::VULKAN, "Vulkan"),
        (wgpu::Backends::GL, "GL"),
        (wgpu::Backends::METAL, "Metal"),
        (wgpu::Backends::DX12, "DX12"),
    ]
    .iter()
    .filter(|(b, _)| backends.contains(*b))
    .map(|(_, n)| *n)
    .collect();
    let mut msg = format!(
        "backends {}{}",
        names.join(", "),
        if std::env::var("WGPU_BACKEND").is_ok() && backends_from_env().ok() == Some(backends) {
            " (from WGPU_BACKEND)"
        } else {
            ""
        }
    );
    if tried.is_empty() {
        msg.push_str(": no adapter on any of them");
    } else {
        msg.push_str(": ");
        msg.push_str(&tried.join("; "));
    }
    Err(RenderError::NoAdapter { tried: msg })
}
