//! Compute pipelines: a shader module specialized by constants, its layout, and a few descriptor
//! sets of storage buffers (one per submission that may be in flight at once).

use super::buffer::Buffer;
use super::device::{Context, Shared};
use crate::error::Result;
use crate::shaders::SpecId;
use ash::vk;
use std::sync::Arc;

/// Submissions that may be in flight at once: double buffering.
pub const SLOTS: usize = 2;

/// Descriptor sets per pipeline: one per submission in flight.
pub const SETS: usize = SLOTS;

/// A specialized compute pipeline with [`SETS`] descriptor sets of `bindings` storage buffers
/// (binding numbers as given) and `push_bytes` of push constants. Set `i` is what submission
/// slot `i` of a [`super::Submitter`] binds, so two tiles can be in flight with their own buffers.
pub struct ComputePipeline {
    shared: Arc<Shared>,
    module: vk::ShaderModule,
    set_layout: vk::DescriptorSetLayout,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    pub(crate) sets: Vec<vk::DescriptorSet>,
    bindings: Vec<u32>,
}

impl ComputePipeline {
    /// Builds a pipeline from embedded SPIR-V. `spec` lists (constant, value) pairs.
    pub fn new(ctx: &Context, name: &str, spirv: &[u8], bindings: &[u32], spec: &[(SpecId, u32)], push_bytes: u32) -> Result<Self> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|e| crate::error::Error::Shader(format!("embedded SPIR-V of {name} is malformed: {e}")))?;
        let mut this = Self {
            shared: ctx.shared.clone(),
            module: vk::ShaderModule::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
            pipeline: vk::Pipeline::null(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
            bindings: bindings.to_vec(),
        };
        // Each step stores its handle in `this` at once, so Drop frees whatever was made if a
        // later step fails.
        let device = ctx.device();
        // SAFETY: valid device; every pointer in the create infos outlives its call.
        unsafe {
            this.module = device
                .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
                .map_err(super::check("vkCreateShaderModule"))?;
            let layout_bindings: Vec<_> = bindings
                .iter()
                .map(|&b| {
                    vk::DescriptorSetLayoutBinding::default()
                        .binding(b)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .descriptor_count(1)
                        .stage_flags(vk::ShaderStageFlags::COMPUTE)
                })
                .collect();
            this.set_layout = device
                .create_descriptor_set_layout(&vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings), None)
                .map_err(super::check("vkCreateDescriptorSetLayout"))?;
            let push = vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::COMPUTE).offset(0).size(push_bytes);
            this.layout = device
                .create_pipeline_layout(
                    &vk::PipelineLayoutCreateInfo::default()
                        .set_layouts(std::slice::from_ref(&this.set_layout))
                        .push_constant_ranges(std::slice::from_ref(&push)),
                    None,
                )
                .map_err(super::check("vkCreatePipelineLayout"))?;

            let entries: Vec<_> = spec
                .iter()
                .enumerate()
                .map(|(i, &(id, _))| vk::SpecializationMapEntry::default().constant_id(id.0).offset(4 * i as u32).size(4))
                .collect();
            let data: Vec<u8> = spec.iter().flat_map(|&(_, v)| v.to_ne_bytes()).collect();
            let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(this.module)
                .name(c"main")
                .specialization_info(&spec_info);
            let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(this.layout);
            this.pipeline = device
                .create_compute_pipelines(ctx.shared.pipeline_cache, std::slice::from_ref(&info), None)
                .map_err(|(_, e)| super::check("vkCreateComputePipelines")(e))?[0];

            let size = vk::DescriptorPoolSize::default()
                .ty(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(bindings.len() as u32 * SETS as u32);
            this.pool = device
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default().max_sets(SETS as u32).pool_sizes(std::slice::from_ref(&size)),
                    None,
                )
                .map_err(super::check("vkCreateDescriptorPool"))?;
            let layouts = [this.set_layout; SETS];
            this.sets = device
                .allocate_descriptor_sets(&vk::DescriptorSetAllocateInfo::default().descriptor_pool(this.pool).set_layouts(&layouts))
                .map_err(super::check("vkAllocateDescriptorSets"))?;
        }
        let s = &ctx.shared;
        s.name(this.module, name);
        s.name(this.set_layout, name);
        s.name(this.layout, name);
        s.name(this.pipeline, name);
        s.name(this.pool, name);
        for &set in &this.sets {
            s.name(set, name);
        }
        Ok(this)
    }

    /// `count` descriptor sets of this pipeline's layout, owned apart from it: for passes that
    /// run one pipeline several times in one submission, each time over other buffers (the
    /// layers of a bake). Drop them before the pipeline.
    pub fn sets(&self, count: usize, name: &str) -> Result<DescriptorSets> {
        let device = &self.shared.device;
        let mut sets = DescriptorSets {
            shared: self.shared.clone(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
            bindings: self.bindings.clone(),
        };
        let size =
            vk::DescriptorPoolSize::default().ty(vk::DescriptorType::STORAGE_BUFFER).descriptor_count((self.bindings.len() * count) as u32);
        // SAFETY: valid device and set layout; the create infos outlive their calls.
        unsafe {
            sets.pool = device
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default().max_sets(count as u32).pool_sizes(std::slice::from_ref(&size)),
                    None,
                )
                .map_err(super::check("vkCreateDescriptorPool"))?;
            let layouts = vec![self.set_layout; count];
            sets.sets = device
                .allocate_descriptor_sets(&vk::DescriptorSetAllocateInfo::default().descriptor_pool(sets.pool).set_layouts(&layouts))
                .map_err(super::check("vkAllocateDescriptorSets"))?;
        }
        self.shared.name(sets.pool, name);
        for &set in &sets.sets {
            self.shared.name(set, name);
        }
        Ok(sets)
    }

    /// Points descriptor set 0 at `buffers` (see [`ComputePipeline::bind_set`]).
    pub fn bind(&self, buffers: &[&Buffer]) {
        self.bind_set(0, buffers);
    }

    /// Points descriptor set `set` at `buffers`, one per binding in the order given at creation.
    /// Call only while no submission using that set is in flight.
    pub fn bind_set(&self, set: usize, buffers: &[&Buffer]) {
        write_set(&self.shared, self.sets[set], &self.bindings, buffers);
    }
}

/// Descriptor sets allocated from a pipeline's layout ([`ComputePipeline::sets`]), each bound
/// and dispatched on its own ([`super::Recording::dispatch_with`]).
pub struct DescriptorSets {
    shared: Arc<Shared>,
    pool: vk::DescriptorPool,
    pub(crate) sets: Vec<vk::DescriptorSet>,
    bindings: Vec<u32>,
}

impl DescriptorSets {
    /// Points set `set` at `buffers`, one per binding in the pipeline's order. Call only while
    /// no submission using that set is in flight.
    pub fn bind(&self, set: usize, buffers: &[&Buffer]) {
        write_set(&self.shared, self.sets[set], &self.bindings, buffers);
    }
}

impl Drop for DescriptorSets {
    fn drop(&mut self) {
        // SAFETY: no submission using the sets is in flight (the submitter waits); freeing the
        // pool frees its sets.
        unsafe { self.shared.device.destroy_descriptor_pool(self.pool, None) };
    }
}

fn write_set(shared: &Shared, set: vk::DescriptorSet, bindings: &[u32], buffers: &[&Buffer]) {
    assert_eq!(buffers.len(), bindings.len(), "one buffer per binding");
    let infos: Vec<_> =
        buffers.iter().map(|b| vk::DescriptorBufferInfo::default().buffer(b.handle()).offset(0).range(vk::WHOLE_SIZE)).collect();
    let writes: Vec<_> = bindings
        .iter()
        .zip(&infos)
        .map(|(&binding, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(binding)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(std::slice::from_ref(info))
        })
        .collect();
    // SAFETY: the set is not in use (caller's contract); the buffers are alive.
    unsafe { shared.device.update_descriptor_sets(&writes, &[]) };
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: no submission is in flight (the submitter waits); null handles are ignored.
        unsafe {
            let d = &self.shared.device;
            d.destroy_descriptor_pool(self.pool, None);
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
            d.destroy_shader_module(self.module, None);
        }
    }
}
