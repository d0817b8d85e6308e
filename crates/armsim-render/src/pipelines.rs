//! The renderer's GPU objects, one concept a function: bind-group layouts, uniform buffers, the
//! shadow map, the lit and shadow pipelines, the mesh buffers and the edge-smoothing pass. Built once
//! by [`crate::renderer::Renderer::new`].

use wgpu::util::DeviceExt;

use crate::geometry::{TriMesh, Vertex};
use crate::renderer::{DrawUniform, Globals, MeshRange, COLOR_FORMAT, DEPTH_FORMAT};
use crate::scene::RobotScene;

/// The bind-group layouts: per-frame globals, per-draw uniforms (dynamic offset), the shadow map.
pub(crate) struct Layouts {
    pub globals: wgpu::BindGroupLayout,
    pub draw: wgpu::BindGroupLayout,
    pub shadow: wgpu::BindGroupLayout,
}

pub(crate) fn layouts(device: &wgpu::Device) -> Layouts {
    let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("globals"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Globals>() as u64),
            },
            count: None,
        }],
    });
    let draw_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("draw"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: true,
                min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<DrawUniform>() as u64),
            },
            count: None,
        }],
    });
    let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shadow map"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                count: None,
            },
        ],
    });
    Layouts {
        globals: globals_layout,
        draw: draw_layout,
        shadow: shadow_layout,
    }
}

/// The globals buffer and the per-draw uniform buffer (one slot of `draw_stride` bytes a drawable).
pub(crate) struct Uniforms {
    pub globals_buffer: wgpu::Buffer,
    pub globals_group: wgpu::BindGroup,
    pub draw_buffer: wgpu::Buffer,
    pub draw_group: wgpu::BindGroup,
    pub draw_stride: u64,
    pub n_draws: u64,
}

pub(crate) fn uniforms(device: &wgpu::Device, layouts: &Layouts, scene: &RobotScene) -> Uniforms {
    let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("globals"),
        size: std::mem::size_of::<Globals>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("globals"),
        layout: &layouts.globals,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: globals_buffer.as_entire_binding(),
        }],
    });
    let align = device.limits().min_uniform_buffer_offset_alignment as u64;
    let draw_stride = (std::mem::size_of::<DrawUniform>() as u64).div_ceil(align) * align;
    // Each drawable twice: the arm, and the reference ("ghost") arm at offset `drawables.len()`.
    let n_draws = (2 * scene.drawables.len()).max(1) as u64;
    let draw_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("draws"),
        size: draw_stride * n_draws,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let draw_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("draws"),
        layout: &layouts.draw,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &draw_buffer,
                offset: 0,
                size: wgpu::BufferSize::new(std::mem::size_of::<DrawUniform>() as u64),
            }),
        }],
    });
    Uniforms {
        globals_buffer,
        globals_group,
        draw_buffer,
        draw_group,
        draw_stride,
        n_draws,
    }
}

/// The shadow map (`shadow_size`² depth texels, 1 when shadows are off) and its bind group.
pub(crate) fn shadow_map(
    device: &wgpu::Device,
    layouts: &Layouts,
    shadow_size: u32,
) -> (wgpu::TextureView, wgpu::BindGroup) {
    let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("shadow map"),
        size: wgpu::Extent3d {
            width: shadow_size,
            height: shadow_size,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let shadow_view = shadow_texture.create_view(&wgpu::TextureViewDescriptor::default());
    let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("shadow"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        compare: Some(wgpu::CompareFunction::LessEqual),
        ..Default::default()
    });
    let shadow_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow map"),
        layout: &layouts.shadow,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&shadow_view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&shadow_sampler),
            },
        ],
    });
    (shadow_view, shadow_group)
}

/// The colour target every pipeline writes.
pub(crate) fn color_target() -> [Option<wgpu::ColorTargetState>; 1] {
    [Some(wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })]
}

/// The robot, grid, shadow and ghost pipelines.
pub(crate) struct Pipelines {
    pub main: wgpu::RenderPipeline,
    /// The robot's solids ([`crate::solid`]): the main pipeline with back faces culled.
    pub main_solid: wgpu::RenderPipeline,
    /// The reference arm: blended by its alpha over what is drawn, depth tested but not written.
    pub ghost: wgpu::RenderPipeline,
    pub grid: wgpu::RenderPipeline,
    pub shadow: wgpu::RenderPipeline,
    /// The shadow pipeline with back faces (seen from the light) culled, for solids.
    pub shadow_solid: wgpu::RenderPipeline,
    /// Resets the shadow map's depth to 1 under a scissor ([`crate::dirty`]).
    pub depth_reset: wgpu::RenderPipeline,
}

// Long: wgpu's pipeline descriptors are struct literals, one per pass (scene, ghost, grid,
// shadow, depth reset); the shared parts are bound once at the top.
pub(crate) fn pipelines(device: &wgpu::Device, layouts: &Layouts, samples: u32) -> Pipelines {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("armsim scene"),
        source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
    });

    let lit_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("lit"),
        bind_group_layouts: &[
            Some(&layouts.globals),
            Some(&layouts.draw),
            Some(&layouts.shadow),
        ],
        immediate_size: 0,
    });
    let vertex_layout = wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
    };
    let ms = wgpu::MultisampleState {
        count: samples,
        mask: !0,
        alpha_to_coverage_enabled: false,
    };
    let depth_state = |compare| wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(compare),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    };
    let target = color_target();
    // The robot and the ground grid: the same lit layout, multisampling and colour target; they differ
    // in their entry points, vertex buffers (the grid draws none) and depth test.
    let lit = |label, vs, fs, buffers: &[Option<wgpu::VertexBufferLayout>], compare, cull_mode| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&lit_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive: wgpu::PrimitiveState {
                cull_mode,
                ..Default::default()
            },
            depth_stencil: Some(depth_state(compare)),
            multisample: ms,
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets: &target,
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let ghost_target = [Some(wgpu::ColorTargetState {
        format: COLOR_FORMAT,
        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
        write_mask: wgpu::ColorWrites::ALL,
    })];
    let ghost_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("ghost"),
        layout: Some(&lit_layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(vertex_layout.clone())],
        },
        // Only the faces towards the camera: a translucent solid is one layer over what is behind
        // it, not its front and back faces blended twice in whichever order they come.
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            depth_write_enabled: Some(false),
            ..depth_state(wgpu::CompareFunction::Less)
        }),
        multisample: ms,
        fragment: Some(wgpu::FragmentState {
            module: &shader,
            entry_point: Some("fs_ghost"),
            compilation_options: Default::default(),
            targets: &ghost_target,
        }),
        multiview_mask: None,
        cache: None,
    });
    let robot = |cull_mode| {
        lit(
            "robot",
            "vs_main",
            "fs_main",
            &[Some(vertex_layout.clone())],
            wgpu::CompareFunction::Less,
            cull_mode,
        )
    };
    let main_pipeline = robot(None);
    let main_solid = robot(Some(wgpu::Face::Back));
    let grid_pipeline = lit(
        "grid",
        "vs_grid",
        "fs_grid",
        &[],
        wgpu::CompareFunction::LessEqual,
        None,
    );
    let depth_reset = depth_reset_pipeline(device, &shader);
    Pipelines {
        main: main_pipeline,
        main_solid,
        ghost: ghost_pipeline,
        grid: grid_pipeline,
        shadow: shadow_pipeline(device, layouts, &shader, &vertex_layout, None),
        shadow_solid: shadow_pipeline(
            device,
            layouts,
            &shader,
            &vertex_layout,
            Some(wgpu::Face::Back),
        ),
        depth_reset,
    }
}

/// The shadow pass's pipeline: depth only, from the light, biased against acne; back faces culled
/// with `cull_mode` `Some(Back)` (for solids, [`crate::solid`]).
fn shadow_pipeline(
    device: &wgpu::Device,
    layouts: &Layouts,
    shader: &wgpu::ShaderModule,
    vertex_layout: &wgpu::VertexBufferLayout<'_>,
    cull_mode: Option<wgpu::Face>,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow"),
        bind_group_layouts: &[Some(&layouts.globals), Some(&layouts.draw)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &[Some(vertex_layout.clone())],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState {
                constant: 2,
                slope_scale: 2.0,
                clamp: 0.0,
            },
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

/// The pipeline that resets the shadow map's depth to 1 under a scissor: a full-screen triangle at
/// depth 1 with the depth test always passing, as a clear of that region would.
fn depth_reset_pipeline(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    let empty_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("depth reset"),
        bind_group_layouts: &[],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("depth reset"),
        layout: Some(&empty_layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_depth_far"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

/// One vertex and one index buffer for every mesh (indices absolute, no base vertex), and each
/// mesh's index range.
pub(crate) fn upload_meshes(
    device: &wgpu::Device,
    scene_meshes: &[TriMesh],
) -> (wgpu::Buffer, wgpu::Buffer, Vec<MeshRange>) {
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut indices: Vec<u32> = Vec::new();
    let mut meshes = Vec::new();
    for m in scene_meshes {
        let base = vertices.len() as u32;
        meshes.push(MeshRange {
            first_index: indices.len() as u32,
            index_count: m.indices.len() as u32,
            solid: crate::solid::bounds_solid(m),
        });
        vertices.extend_from_slice(&m.vertices);
        indices.extend(m.indices.iter().map(|i| i + base));
    }
    if vertices.is_empty() {
        vertices.push(Vertex {
            position: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        });
        indices.extend_from_slice(&[0, 0, 0]);
    }
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("vertices"),
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    (vertex_buffer, index_buffer, meshes)
}
