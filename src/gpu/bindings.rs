//! Bind-group layouts read from the program itself, so binding numbers are
//! written once, in `shaders/layout.wgsl` (and the files that declare their
//! own resources, such as `shaders/ray_batch.wgsl`).
//!
//! The host names the buffers it binds by their WGSL variable names; the
//! numbers and types come from naga's reflection of the entry point, which
//! also leaves out the resources the entry point never touches (a program
//! specialised to a scene without meshes does not use the mesh buffers).

use crate::error::Error;

/// One buffer resource an entry point uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BufferBinding {
    /// The WGSL variable's name (`frame`, `primitives`, ...).
    pub name: String,
    /// Its `@binding` number in group 0.
    pub binding: u32,
    /// Uniform or storage, and whether the program writes it.
    pub ty: wgpu::BufferBindingType,
}

/// The group-0 buffers that `entry_point` of `module` uses, in binding
/// order. Anything else bound (a texture, another group) is an error: the
/// render programs bind buffers in group 0 only.
pub fn entry_point_bindings(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    entry_point: &str,
) -> Result<Vec<BufferBinding>, Error> {
    let index = module
        .entry_points
        .iter()
        .position(|e| e.name == entry_point)
        .ok_or_else(|| Error::gpu(format!("the program has no entry point `{entry_point}`")))?;
    let uses = info.get_entry_point(index);
    let mut bindings = Vec::new();
    for (handle, var) in module.global_variables.iter() {
        let Some(rb) = &var.binding else { continue };
        if uses[handle].is_empty() {
            continue;
        }
        let name = var.name.clone().unwrap_or_default();
        let ty = match var.space {
            naga::AddressSpace::Uniform => wgpu::BufferBindingType::Uniform,
            naga::AddressSpace::Storage { access } => {
                wgpu::BufferBindingType::Storage { read_only: !access.contains(naga::StorageAccess::STORE) }
            }
            other => return Err(Error::gpu(format!("binding `{name}` is in address space {other:?}, not a buffer"))),
        };
        if rb.group != 0 {
            return Err(Error::gpu(format!("binding `{name}` is in group {}, not 0", rb.group)));
        }
        bindings.push(BufferBinding { name, binding: rb.binding, ty });
    }
    bindings.sort_by_key(|b| b.binding);
    Ok(bindings)
}

/// The compute-stage layout entries of `bindings`.
pub fn layout_entries(bindings: &[BufferBinding]) -> Vec<wgpu::BindGroupLayoutEntry> {
    stage_layout_entries(bindings, wgpu::ShaderStages::COMPUTE)
}

/// The layout entries of `bindings`, visible to `stages`.
pub fn stage_layout_entries(bindings: &[BufferBinding], stages: wgpu::ShaderStages) -> Vec<wgpu::BindGroupLayoutEntry> {
    bindings
        .iter()
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b.binding,
            visibility: stages,
            ty: wgpu::BindingType::Buffer { ty: b.ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        })
        .collect()
}

/// The bindings of `entry_point` in the WGSL `source`, for a program
/// built into the binary (the viewer's passes): such a program is valid by
/// the tests, so a failure here is a bug and panics with naga's report.
pub fn fixed_program_bindings(source: &str, entry_point: &str) -> Vec<BufferBinding> {
    let (module, info) = parse_program(source).unwrap_or_else(|e| panic!("a built-in program is invalid: {e}"));
    entry_point_bindings(&module, &info, entry_point).unwrap_or_else(|e| panic!("a built-in program: {e}"))
}

/// The bind group of `bindings`, each bound to the buffer given under its
/// name in `buffers` (buffers the program does not use are ignored). A
/// binding without a buffer is an error naming it.
pub fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    bindings: &[BufferBinding],
    buffers: &[(&str, &wgpu::Buffer)],
) -> Result<wgpu::BindGroup, Error> {
    let mut entries = Vec::with_capacity(bindings.len());
    for b in bindings {
        let Some((_, buffer)) = buffers.iter().find(|(name, _)| *name == b.name) else {
            return Err(Error::gpu(format!("{label}: the program binds `{}`, which has no buffer", b.name)));
        };
        entries.push(wgpu::BindGroupEntry { binding: b.binding, resource: buffer.as_entire_binding() });
    }
    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries }))
}

/// Parses and validates the WGSL `source` with naga, returning the module
/// and its analysis, or naga's report with the offending line.
pub fn parse_program(source: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok((module, info))
}
