//! Command recording and submission: [`SLOTS`] command buffers, each with its fence and a
//! timestamp pair that brackets its work, so the host can fill one tile while the device runs
//! the one before.

use super::device::{Context, Shared};
use super::pipeline::{ComputePipeline, SLOTS};
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;
use std::time::Duration;

/// How long a submission may run before bumpbake gives up on the device.
pub const GPU_TIMEOUT: Duration = Duration::from_secs(300);

/// One command buffer with its pool, fence and timestamps.
struct Slot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: vk::QueryPool,
    in_flight: bool,
}

/// Records and submits command buffers on the context's compute queue: slot `i` binds
/// descriptor set `i` of a pipeline, and at most one submission per slot is in flight.
pub struct Submitter {
    shared: Arc<Shared>,
    queue: vk::Queue,
    slots: Vec<Slot>,
    timestamps: bool,
    timestamp_period_ns: f64,
}

/// A command buffer being recorded for [`Submitter::submit`] or [`Submitter::start`].
pub struct Recording<'a> {
    device: &'a ash::Device,
    cmd: vk::CommandBuffer,
    set: usize,
}

/// Records a barrier making the compute shaders' writes so far visible to `stage`'s `access`.
///
/// # Safety
/// `cmd` is a command buffer of `device` in the recording state.
unsafe fn after_shader_writes(device: &ash::Device, cmd: vk::CommandBuffer, stage: vk::PipelineStageFlags, access: vk::AccessFlags) {
    let barrier = vk::MemoryBarrier::default().src_access_mask(vk::AccessFlags::SHADER_WRITE).dst_access_mask(access);
    // SAFETY: the caller's contract.
    unsafe {
        device.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::COMPUTE_SHADER,
            stage,
            vk::DependencyFlags::empty(),
            std::slice::from_ref(&barrier),
            &[],
            &[],
        )
    }
}

impl Recording<'_> {
    /// Makes every shader write recorded so far visible to the dispatches recorded after it.
    pub fn barrier(&self) {
        let access = vk::AccessFlags::SHADER_READ | vk::AccessFlags::SHADER_WRITE;
        // SAFETY: the command buffer is recording.
        unsafe { after_shader_writes(self.device, self.cmd, vk::PipelineStageFlags::COMPUTE_SHADER, access) }
    }

    /// Binds `pipeline` with the slot's descriptor set, pushes the 32-bit words `push` (every
    /// shader's push constants are uints and floats' bits) and dispatches `groups`.
    pub fn dispatch(&self, pipeline: &ComputePipeline, push: &[u32], groups: [u32; 3]) {
        // SAFETY: u32 has no padding; the bytes are the words' own, in native order, as
        // vkCmdPushConstants expects them.
        let push = unsafe { std::slice::from_raw_parts(push.as_ptr() as *const u8, std::mem::size_of_val(push)) };
        // SAFETY: the command buffer is recording; the pipeline outlives the submission (its
        // owner waits for the slot before dropping it).
        unsafe {
            self.device.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.pipeline);
            self.device.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout,
                0,
                std::slice::from_ref(&pipeline.sets[self.set]),
                &[],
            );
            self.device.cmd_push_constants(self.cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            self.device.cmd_dispatch(self.cmd, groups[0], groups[1], groups[2]);
        }
    }
}

impl Submitter {
    /// Creates the command pools, buffers, fences and (where the queue supports them) timestamps.
    pub fn new(ctx: &Context) -> Result<Self> {
        let mut this = Self {
            shared: ctx.shared.clone(),
            queue: ctx.queue,
            slots: Vec::new(),
            timestamps: ctx.info().timestamps,
            timestamp_period_ns: ctx.info().timestamp_period_ns as f64,
        };
        let device = ctx.device();
        for i in 0..SLOTS {
            this.slots.push(Slot {
                pool: vk::CommandPool::null(),
                cmd: vk::CommandBuffer::null(),
                fence: vk::Fence::null(),
                queries: vk::QueryPool::null(),
                in_flight: false,
            });
            let slot = this.slots.last_mut().expect("just pushed");
            // SAFETY: valid device; handles are stored at once so Drop frees them on failure.
            unsafe {
                slot.pool = device
                    .create_command_pool(
                        &vk::CommandPoolCreateInfo::default()
                            .queue_family_index(ctx.queue_family)
                            .flags(vk::CommandPoolCreateFlags::TRANSIENT),
                        None,
                    )
                    .map_err(super::check("vkCreateCommandPool"))?;
                slot.cmd = device
                    .allocate_command_buffers(
                        &vk::CommandBufferAllocateInfo::default()
                            .command_pool(slot.pool)
                            .level(vk::CommandBufferLevel::PRIMARY)
                            .command_buffer_count(1),
                    )
                    .map_err(super::check("vkAllocateCommandBuffers"))?[0];
                slot.fence = device.create_fence(&vk::FenceCreateInfo::default(), None).map_err(super::check("vkCreateFence"))?;
                if this.timestamps {
                    slot.queries = device
                        .create_query_pool(&vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2), None)
                        .map_err(super::check("vkCreateQueryPool"))?;
                }
            }
            let s = &ctx.shared;
            s.name(slot.pool, &format!("bumpbake command pool {i}"));
            s.name(slot.cmd, &format!("bumpbake bake commands {i}"));
            s.name(slot.fence, &format!("bumpbake bake fence {i}"));
            if slot.queries != vk::QueryPool::null() {
                s.name(slot.queries, &format!("bumpbake dispatch timestamps {i}"));
            }
        }
        Ok(this)
    }

    /// Records what `record` adds in slot 0, submits, and waits. Returns the GPU time between
    /// the two timestamps, when the device has them.
    pub fn submit(&mut self, record: impl FnOnce(&Recording<'_>)) -> Result<Option<Duration>> {
        self.start(0, record)?;
        self.wait(0)
    }

    /// Whether slot `slot` has a submission in flight.
    pub fn in_flight(&self, slot: usize) -> bool {
        self.slots[slot].in_flight
    }

    /// Records what `record` adds in slot `slot`, then a barrier that makes shader writes
    /// visible to the host, and submits without waiting. The slot must be idle; every buffer and
    /// pipeline the recording uses must stay alive and untouched by the host until
    /// [`Submitter::wait`] returns for this slot.
    pub fn start(&mut self, slot: usize, record: impl FnOnce(&Recording<'_>)) -> Result<()> {
        let device = &self.shared.device;
        let s = &mut self.slots[slot];
        assert!(!s.in_flight, "slot {slot} is busy: wait for it first");
        let timed = s.queries != vk::QueryPool::null();
        // SAFETY: the slot's previous submission finished (waited on its fence), so its pool
        // (and with it the command buffer) and query pool may be reset and re-recorded.
        unsafe {
            device.reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty()).map_err(super::check("vkResetCommandPool"))?;
            device
                .begin_command_buffer(s.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
                .map_err(super::check("vkBeginCommandBuffer"))?;
            if timed {
                device.cmd_reset_query_pool(s.cmd, s.queries, 0, 2);
                device.cmd_write_timestamp(s.cmd, vk::PipelineStageFlags::TOP_OF_PIPE, s.queries, 0);
            }
            record(&Recording { device, cmd: s.cmd, set: slot });
            if timed {
                device.cmd_write_timestamp(s.cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, s.queries, 1);
            }
            // Host writes before the submit are visible to the device by queue-submit's own
            // guarantee; the other direction needs this barrier.
            after_shader_writes(device, s.cmd, vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
            device.end_command_buffer(s.cmd).map_err(super::check("vkEndCommandBuffer"))?;
            let submit = vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&s.cmd));
            device.queue_submit(self.queue, std::slice::from_ref(&submit), s.fence).map_err(super::check("vkQueueSubmit"))?;
        }
        s.in_flight = true;
        Ok(())
    }

    /// Waits for slot `slot`'s submission; returns its GPU time where the device has
    /// timestamps. A slot with nothing in flight returns at once.
    pub fn wait(&mut self, slot: usize) -> Result<Option<Duration>> {
        let device = &self.shared.device;
        let s = &mut self.slots[slot];
        if !s.in_flight {
            return Ok(None);
        }
        // SAFETY: the fence belongs to a submitted, not yet waited submission.
        unsafe {
            let waited = device.wait_for_fences(std::slice::from_ref(&s.fence), true, GPU_TIMEOUT.as_nanos() as u64);
            match waited {
                Ok(()) => {}
                Err(vk::Result::TIMEOUT) => return Err(Error::GpuTimeout { seconds: GPU_TIMEOUT.as_secs() }),
                Err(e) => return Err(super::check("vkWaitForFences")(e)),
            }
            s.in_flight = false;
            device.reset_fences(std::slice::from_ref(&s.fence)).map_err(super::check("vkResetFences"))?;
            if s.queries == vk::QueryPool::null() {
                return Ok(None);
            }
            let mut ticks = [0u64; 2];
            device
                .get_query_pool_results(s.queries, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
                .map_err(super::check("vkGetQueryPoolResults"))?;
            let ns = ticks[1].saturating_sub(ticks[0]) as f64 * self.timestamp_period_ns;
            Ok(Some(Duration::from_nanos(ns as u64)))
        }
    }

    /// Waits for every slot (after an error, so buffers may be dropped safely).
    pub fn wait_all(&mut self) {
        for slot in 0..SLOTS {
            let _ = self.wait(slot);
        }
    }
}

impl Drop for Submitter {
    fn drop(&mut self) {
        // SAFETY: after queue_wait_idle nothing is in flight; null handles are ignored.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            for s in &self.slots {
                d.destroy_query_pool(s.queries, None);
                d.destroy_fence(s.fence, None);
                d.destroy_command_pool(s.pool, None);
            }
        }
    }
}
