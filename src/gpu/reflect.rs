//! A pass's interface read from its composed, validated `naga::Module` instead of being written a
//! second time in Rust: the bind group layouts (each binding's group, index, kind and the
//! WGSL name a caller binds it by), the entry point's workgroup size and the module's named
//! `u32` constants. A resource is bound by the name of its WGSL variable
//! ([`ShaderInterface::bind_groups`]), so no binding index lives in Rust.
//!
//! What naga cannot know is said by the caller: the stages a layout is visible to, and which
//! uniforms take a dynamic offset. A float texture the entry point samples through a sampler is
//! filterable, one it only loads is not; a sampler is filtering when it samples a filterable
//! texture ([`naga::valid::FunctionInfo::sampling_set`]).

use super::GpuError;
use std::collections::BTreeMap;

/// A texture sampled through a sampler: (texture, sampler), as globals of the module.
type Sampling = (
    naga::Handle<naga::GlobalVariable>,
    naga::Handle<naga::GlobalVariable>,
);

/// One binding of a pass: its WGSL name and layout entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    /// The WGSL variable's name, by which a resource is bound.
    pub name: String,
    /// Its layout entry (group-relative binding index, kind, visibility).
    pub entry: wgpu::BindGroupLayoutEntry,
}

/// An entry point's interface: the bindings it uses by group, its workgroup size, and the
/// named `u32` constants of its module.
#[derive(Clone, Debug)]
pub struct ShaderInterface {
    /// The entry point.
    pub entry_point: String,
    /// `@workgroup_size` (1, 1, 1 for a vertex or fragment stage).
    pub workgroup_size: [u32; 3],
    /// The bindings the entry point uses, by group, in binding order.
    pub groups: BTreeMap<u32, Vec<Binding>>,
    constants: Vec<(String, u32)>,
}

/// A resource bound by name ([`ShaderInterface::bind_groups`]).
#[derive(Clone, Copy, Debug)]
pub enum Resource<'a> {
    /// A texture view (sampled or storage).
    Texture(&'a wgpu::TextureView),
    /// A whole buffer.
    Buffer(&'a wgpu::Buffer),
    /// The first `size` bytes of a buffer (a uniform bound at a dynamic offset).
    BufferWindow {
        /// The buffer.
        buffer: &'a wgpu::Buffer,
        /// Bytes the binding sees.
        size: u64,
    },
    /// A sampler.
    Sampler(&'a wgpu::Sampler),
}

impl<'a> Resource<'a> {
    fn binding(self) -> wgpu::BindingResource<'a> {
        match self {
            Resource::Texture(view) => wgpu::BindingResource::TextureView(view),
            Resource::Buffer(buffer) => buffer.as_entire_binding(),
            Resource::BufferWindow { buffer, size } => {
                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(size),
                })
            }
            Resource::Sampler(sampler) => wgpu::BindingResource::Sampler(sampler),
        }
    }
}

fn interface_error(pass: &str, message: String) -> GpuError {
    GpuError::Interface {
        pass: pass.to_owned(),
        message,
    }
}

/// The texture format of a WGSL storage format (those the passes use).
fn storage_format(format: naga::StorageFormat) -> Option<wgpu::TextureFormat> {
    use naga::StorageFormat as Naga;
    use wgpu::TextureFormat as Wgpu;
    Some(match format {
        Naga::Rgba32Float => Wgpu::Rgba32Float,
        Naga::Rgba16Float => Wgpu::Rgba16Float,
        Naga::R32Float => Wgpu::R32Float,
        Naga::Rg32Float => Wgpu::Rg32Float,
        Naga::R32Uint => Wgpu::R32Uint,
        Naga::Rgba8Unorm => Wgpu::Rgba8Unorm,
        Naga::Bgra8Unorm => Wgpu::Bgra8Unorm,
        _ => return None,
    })
}

fn view_dimension(dim: naga::ImageDimension, arrayed: bool) -> wgpu::TextureViewDimension {
    use wgpu::TextureViewDimension as View;
    match (dim, arrayed) {
        (naga::ImageDimension::D1, _) => View::D1,
        (naga::ImageDimension::D2, false) => View::D2,
        (naga::ImageDimension::D2, true) => View::D2Array,
        (naga::ImageDimension::D3, _) => View::D3,
        (naga::ImageDimension::Cube, false) => View::Cube,
        (naga::ImageDimension::Cube, true) => View::CubeArray,
    }
}

impl ShaderInterface {
    /// The interface of `entry_point` in `module` (validated into `info`): every global it uses
    /// with a `@group`/`@binding`, visible to `stages`; the uniforms named in `dynamic` take a
    /// dynamic offset (with the size of their type as the least binding size).
    pub fn of(
        module: &naga::Module,
        info: &naga::valid::ModuleInfo,
        entry_point: &str,
        stages: wgpu::ShaderStages,
        dynamic: &[&str],
    ) -> Result<ShaderInterface, GpuError> {
        let index = module
            .entry_points
            .iter()
            .position(|entry| entry.name == entry_point)
            .ok_or_else(|| {
                interface_error(entry_point, "no such entry point in its module".into())
            })?;
        let entry = &module.entry_points[index];
        let function_info = info.get_entry_point(index);
        // Textures sampled through a sampler, and the samplers that sample them.
        let sampled: Vec<Sampling> = function_info
            .sampling_set
            .iter()
            .map(|key| (key.image, key.sampler))
            .collect();
        Self::build(
            module,
            &|handle| !function_info[handle].is_empty(),
            &sampled,
            entry_point,
            entry.workgroup_size,
            stages,
            dynamic,
        )
    }

    /// The interface a whole module declares, entry point or not (a host's module): every
    /// global with a `@group`/`@binding`, visible to `stages`, a texture filterable where some
    /// function samples it through a sampler. Named `label` in errors.
    pub fn of_module(
        module: &naga::Module,
        info: &naga::valid::ModuleInfo,
        label: &str,
        stages: wgpu::ShaderStages,
    ) -> Result<ShaderInterface, GpuError> {
        let mut sampled: Vec<Sampling> = Vec::new();
        let functions = module
            .functions
            .iter()
            .map(|(handle, _)| &info[handle])
            .chain((0..module.entry_points.len()).map(|index| info.get_entry_point(index)));
        for function in functions {
            sampled.extend(
                function
                    .sampling_set
                    .iter()
                    .map(|key| (key.image, key.sampler)),
            );
        }
        Self::build(module, &|_| true, &sampled, label, [1, 1, 1], stages, &[])
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        module: &naga::Module,
        used: &dyn Fn(naga::Handle<naga::GlobalVariable>) -> bool,
        sampled: &[Sampling],
        entry_point: &str,
        workgroup_size: [u32; 3],
        stages: wgpu::ShaderStages,
        dynamic: &[&str],
    ) -> Result<ShaderInterface, GpuError> {
        let mut groups: BTreeMap<u32, Vec<Binding>> = BTreeMap::new();
        for (handle, global) in module.global_variables.iter() {
            let Some(resource_binding) = &global.binding else {
                continue;
            };
            if !used(handle) {
                continue;
            }
            let name = global.name.clone().unwrap_or_default();
            let ty = &module.types[global.ty].inner;
            let unsupported =
                |what: &str| interface_error(entry_point, format!("binding `{name}`: {what}"));
            let binding_type = match (global.space, ty) {
                (naga::AddressSpace::Uniform, _) => {
                    let has_dynamic_offset = dynamic.contains(&name.as_str());
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset,
                        min_binding_size: if has_dynamic_offset {
                            wgpu::BufferSize::new(u64::from(ty.size(module.to_ctx())))
                        } else {
                            None
                        },
                    }
                }
                (naga::AddressSpace::Storage { access }, _) => wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage {
                        read_only: !access.contains(naga::StorageAccess::STORE),
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                (
                    naga::AddressSpace::Handle,
                    naga::TypeInner::Image {
                        dim,
                        arrayed,
                        class,
                    },
                ) => {
                    let view_dimension = view_dimension(*dim, *arrayed);
                    match class {
                        naga::ImageClass::Sampled { kind, multi } => {
                            let sample_type = match kind {
                                naga::ScalarKind::Float => wgpu::TextureSampleType::Float {
                                    filterable: sampled.iter().any(|(image, _)| *image == handle),
                                },
                                naga::ScalarKind::Uint => wgpu::TextureSampleType::Uint,
                                naga::ScalarKind::Sint => wgpu::TextureSampleType::Sint,
                                _ => return Err(unsupported("a texture of that kind")),
                            };
                            wgpu::BindingType::Texture {
                                sample_type,
                                view_dimension,
                                multisampled: *multi,
                            }
                        }
                        naga::ImageClass::Storage { format, access } => {
                            let format = storage_format(*format)
                                .ok_or_else(|| unsupported("a storage format skylut maps"))?;
                            let access = match (
                                access.contains(naga::StorageAccess::LOAD),
                                access.contains(naga::StorageAccess::STORE),
                            ) {
                                (true, true) => wgpu::StorageTextureAccess::ReadWrite,
                                (true, false) => wgpu::StorageTextureAccess::ReadOnly,
                                _ => wgpu::StorageTextureAccess::WriteOnly,
                            };
                            wgpu::BindingType::StorageTexture {
                                access,
                                format,
                                view_dimension,
                            }
                        }
                        _ => return Err(unsupported("a depth or external texture")),
                    }
                }
                (naga::AddressSpace::Handle, naga::TypeInner::Sampler { comparison }) => {
                    if *comparison {
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison)
                    } else if sampled.iter().any(|(_, sampler)| *sampler == handle) {
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)
                    } else {
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering)
                    }
                }
                _ => return Err(unsupported("a kind of binding skylut does not map")),
            };
            groups
                .entry(resource_binding.group)
                .or_default()
                .push(Binding {
                    name,
                    entry: wgpu::BindGroupLayoutEntry {
                        binding: resource_binding.binding,
                        visibility: stages,
                        ty: binding_type,
                        count: None,
                    },
                });
        }
        for bindings in groups.values_mut() {
            bindings.sort_by_key(|binding| binding.entry.binding);
        }
        let constants = module
            .constants
            .iter()
            .filter_map(|(_, constant)| {
                let name = constant.name.clone()?;
                match module.global_expressions[constant.init] {
                    naga::Expression::Literal(naga::Literal::U32(value)) => Some((name, value)),
                    _ => None,
                }
            })
            .collect();
        Ok(ShaderInterface {
            entry_point: entry_point.to_owned(),
            workgroup_size,
            groups,
            constants,
        })
    }

    /// The value of the module's `const NAME: u32`.
    pub fn constant(&self, name: &str) -> Result<u32, GpuError> {
        self.constants
            .iter()
            .find(|(candidate, _)| candidate == name)
            .map(|(_, value)| *value)
            .ok_or_else(|| {
                interface_error(
                    &self.entry_point,
                    format!("its module declares no `const {name}: u32`"),
                )
            })
    }

    /// The workgroups that cover `invocations` (one invocation per element, on each axis).
    pub fn workgroups_for(&self, invocations: [u32; 3]) -> [u32; 3] {
        std::array::from_fn(|axis| invocations[axis].div_ceil(self.workgroup_size[axis].max(1)))
    }

    /// The highest group the entry point uses, plus one (0 when it binds nothing).
    pub fn group_count(&self) -> u32 {
        self.groups.keys().last().map_or(0, |last| last + 1)
    }

    /// The bind group layouts, one per group from 0 to [`ShaderInterface::group_count`] (a group
    /// the entry point does not use is an empty layout).
    pub fn create_layouts(&self, device: &wgpu::Device, label: &str) -> Vec<wgpu::BindGroupLayout> {
        (0..self.group_count())
            .map(|group| {
                let entries: Vec<wgpu::BindGroupLayoutEntry> = self
                    .groups
                    .get(&group)
                    .map(|bindings| bindings.iter().map(|binding| binding.entry).collect())
                    .unwrap_or_default();
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some(label),
                    entries: &entries,
                })
            })
            .collect()
    }

    /// Bind group `group` of `layout` (made from this interface) with each binding taking the
    /// resource of its WGSL name from `resources`; a binding without one is an error that names
    /// it. Resources the interface does not use are ignored.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        label: &str,
        group: u32,
        layout: &wgpu::BindGroupLayout,
        resources: &[(&str, Resource)],
    ) -> Result<wgpu::BindGroup, GpuError> {
        let bindings = self.groups.get(&group).map_or(&[][..], Vec::as_slice);
        let entries = bindings
            .iter()
            .map(|binding| {
                let resource = resources
                    .iter()
                    .find(|(name, _)| *name == binding.name)
                    .map(|(_, resource)| *resource)
                    .ok_or_else(|| {
                        interface_error(
                            label,
                            format!(
                                "no resource given for `{}` (group {group}, binding {})",
                                binding.name, binding.entry.binding
                            ),
                        )
                    })?;
                Ok(wgpu::BindGroupEntry {
                    binding: binding.entry.binding,
                    resource: resource.binding(),
                })
            })
            .collect::<Result<Vec<_>, GpuError>>()?;
        Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout,
            entries: &entries,
        }))
    }

    /// Every bind group of `layouts` (from [`ShaderInterface::create_layouts`]), each as
    /// [`ShaderInterface::bind_group`] makes it.
    pub fn bind_groups(
        &self,
        device: &wgpu::Device,
        label: &str,
        layouts: &[wgpu::BindGroupLayout],
        resources: &[(&str, Resource)],
    ) -> Result<Vec<wgpu::BindGroup>, GpuError> {
        (0..self.group_count())
            .map(|group| self.bind_group(device, label, group, &layouts[group as usize], resources))
            .collect()
    }
}
