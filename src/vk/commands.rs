//! Command recording and submission: one command buffer, one fence, and a timestamp pair that
//! brackets the recorded work.

use super::device::{Context, Shared};
use super::pipeline::ComputePipeline;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;
use std::time::Duration;

/// How long a submission may run before bumpbake gives up on the device.
pub const GPU_TIMEOUT: Duration = Duration::from_secs(300);

/// Records and submits command buffers on the context's compute queue, one at a time.
pub struct Submitter {
    shared: Arc<Shared>,
    queue: vk::Queue,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
    timestamp_period_ns: f64,
}

/// A command buffer being recorded for [`Submitter::submit`].
pub struct Recording<'a> {
    device: &'a ash::Device,
    cmd: vk::CommandBuffer,
}

impl Recording<'_> {
    /// Binds `pipeline` with its descriptor set, pushes `push` and dispatches `groups`.
    pub fn dispatch(&self, pipeline: &ComputePipeline, push: &[u8], groups: [u32; 3]) {
        // SAFETY: the command buffer is recording; the pipeline outlives the submission
        // (submit waits for it).
        unsafe {
            self.device.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.pipeline);
            self.device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout,
                0,
                std::slice::from_ref(&pipeline.set),
                &[],
            );
            self.device.cmd_push_constants(self.cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            self.device.cmd_dispatch(self.cmd, groups[0], groups[1], groups[2]);
        }
    }
}

impl Submitter {
    /// Creates the command pool, buffer, fence and (where the queue supports them) timestamps.
    pub fn new(ctx: &Context) -> Result<Self> {
        let device = ctx.device();
        let mut this = Self {
            shared: ctx.shared.clone(),
            queue: ctx.queue,
            pool: vk::CommandPool::null(),
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            queries: vk::QueryPool::null(),
            timestamp_period_ns: ctx.info().timestamp_period_ns as f64,
        };
        // SAFETY: valid device; handles are stored at once so Drop frees them on failure.
        unsafe {
            this.pool = device
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .queue_family_index(ctx.queue_family)
                        .flags(vk::CommandPoolCreateFlags::TRANSIENT),
                    None,
                )
                .map_err(super::check("vkCreateCommandPool"))?;
            this.cmd = device
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(this.pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1),
                )
                .map_err(super::check("vkAllocateCommandBuffers"))?[0];
            this.fence = device
                .create_fence(&vk::FenceCreateInfo::default(), None)
                .map_err(super::check("vkCreateFence"))?;
            if ctx.info().timestamps {
                this.queries = device
                    .create_query_pool(
                        &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2),
                        None,
                    )
                    .map_err(super::check("vkCreateQueryPool"))?;
            }
        }
        let s = &ctx.shared;
        s.name(this.pool, "bumpbake command pool");
        s.name(this.cmd, "bumpbake bake commands");
        s.name(this.fence, "bumpbake bake fence");
        if this.queries != vk::QueryPool::null() {
            s.name(this.queries, "bumpbake dispatch timestamps");
        }
        Ok(this)
    }

    /// Records what `record` adds, then a barrier that makes shader writes visible to the host,
    /// submits, and waits. Returns the GPU time between the two timestamps, when the device has
    /// them.
    pub fn submit(&mut self, record: impl FnOnce(&Recording<'_>)) -> Result<Option<Duration>> {
        let device = &self.shared.device;
        let timed = self.queries != vk::QueryPool::null();
        // SAFETY: the previous submission finished (we waited on the fence), so the pool (and
        // with it the command buffer) and the query pool may be reset and re-recorded.
        unsafe {
            device
                .reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty())
                .map_err(super::check("vkResetCommandPool"))?;
            device
                .begin_command_buffer(
                    self.cmd,
                    &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .map_err(super::check("vkBeginCommandBuffer"))?;
            if timed {
                device.cmd_reset_query_pool(self.cmd, self.queries, 0, 2);
                device.cmd_write_timestamp(self.cmd, vk::PipelineStageFlags::TOP_OF_PIPE, self.queries, 0);
            }
            record(&Recording { device, cmd: self.cmd });
            if timed {
                device.cmd_write_timestamp(self.cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, self.queries, 1);
            }
            // Host writes before the submit are visible to the device by queue-submit's own
            // guarantee; the other direction needs this barrier.
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            device.cmd_pipeline_barrier(
                self.cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                std::slice::from_ref(&barrier),
                &[],
                &[],
            );
            device.end_command_buffer(self.cmd).map_err(super::check("vkEndCommandBuffer"))?;

            let submit = vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&self.cmd));
            device
                .queue_submit(self.queue, std::slice::from_ref(&submit), self.fence)
                .map_err(super::check("vkQueueSubmit"))?;
            let waited = device.wait_for_fences(std::slice::from_ref(&self.fence), true, GPU_TIMEOUT.as_nanos() as u64);
            match waited {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => return Err(Error::GpuTimeout { seconds: GPU_TIMEOUT.as_secs() }),
                Err(e) => return Err(super::check("vkWaitForFences")(e)),
            }
            device.reset_fences(std::slice::from_ref(&self.fence)).map_err(super::check("vkResetFences"))?;

            if !timed {
                return Ok(None);
            }
            let mut ticks = [0u64; 2];
            device
                .get_query_pool_results(self.queries, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
                .map_err(super::check("vkGetQueryPoolResults"))?;
            let ns = ticks[1].saturating_sub(ticks[0]) as f64 * self.timestamp_period_ns;
            Ok(Some(Duration::from_nanos(ns as u64)))
        }
    }
}

impl Drop for Submitter {
    fn drop(&mut self) {
        // SAFETY: submit always waits, so nothing is in flight; null handles are ignored.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            d.destroy_query_pool(self.queries, None);
            d.destroy_fence(self.fence, None);
            d.destroy_command_pool(self.pool, None);
        }
    }
}
