//! Command recording and submission: [`SLOTS`] command buffers, each with its fence and a
//! timestamp pair that brackets its work, so the host can fill one tile while the device runs
//! the one before.
//!
//! On the staging path ([`Submitter::start_staged`]) a slot's work is three submissions: the
//! upload copies (on the transfer queue where the device has one), the compute work, and the
//! readback copies, chained by two semaphores. A slot's readback is submitted after the next
//! slot's upload, so on a transfer queue the upload of band k+1 and the readback of band k−1
//! both run while band k's dispatch does. Between two queue families every buffer whose
//! contents cross is released by one family and acquired by the other.

pub use super::copies::Copy;
use super::copies::{ownership, Copies, CopyQueue};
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
    /// The staging path's copies, where the submitter has them.
    copies: Option<Copies>,
}

/// Records and submits command buffers on the context's compute queue: slot `i` binds
/// descriptor set `i` of a pipeline, and at most one submission per slot is in flight.
pub struct Submitter {
    shared: Arc<Shared>,
    queue: vk::Queue,
    family: u32,
    /// Where staging copies go: the transfer queue, or the compute queue itself.
    copy_queue: Option<CopyQueue>,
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
        self.dispatch_set(pipeline, pipeline.sets[self.set], push, groups);
    }

    /// [`Recording::dispatch`] with the slot's set of `sets` instead of the pipeline's own.
    pub fn dispatch_with(&self, pipeline: &ComputePipeline, sets: &super::pipeline::DescriptorSets, push: &[u32], groups: [u32; 3]) {
        self.dispatch_set(pipeline, sets.sets[self.set], push, groups);
    }

    /// [`Recording::dispatch`] with set `index` of `sets`, whatever the slot: for a pass that
    /// runs one pipeline over many bindings in one submission (the levels of a multigrid cycle).
    pub fn dispatch_at(
        &self,
        pipeline: &ComputePipeline,
        sets: &super::pipeline::DescriptorSets,
        index: usize,
        push: &[u32],
        groups: [u32; 3],
    ) {
        self.dispatch_set(pipeline, sets.sets[index], push, groups);
    }

    fn dispatch_set(&self, pipeline: &ComputePipeline, set: vk::DescriptorSet, push: &[u32], groups: [u32; 3]) {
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
                std::slice::from_ref(&set),
                &[],
            );
            self.device.cmd_push_constants(self.cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            self.device.cmd_dispatch(self.cmd, groups[0], groups[1], groups[2]);
        }
    }
}

impl Submitter {
    /// Creates the command pools, buffers, fences and (where the queue supports them) timestamps;
    /// with `staging`, also each slot's copy command buffers and semaphores.
    pub fn new(ctx: &Context, staging: bool) -> Result<Self> {
        let copy_queue = staging.then_some(match ctx.transfer {
            Some((queue, family)) => CopyQueue { queue, family },
            None => CopyQueue { queue: ctx.queue, family: ctx.queue_family },
        });
        let mut this = Self {
            shared: ctx.shared.clone(),
            queue: ctx.queue,
            family: ctx.queue_family,
            copy_queue,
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
                copies: None,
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
            if let Some(cq) = copy_queue {
                slot.copies = Some(Copies::new(ctx, cq.family, i)?);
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
        self.start_staged(slot, &[], &[], record)
    }

    /// As [`Submitter::start`], with the staging path's copies: `upload` runs before the compute
    /// work and `readback` after it (see the module's text). Without copies it is `start`. A
    /// submitter made without `staging` refuses copies.
    pub fn start_staged(
        &mut self,
        slot: usize,
        upload: &[Copy<'_>],
        readback: &[Copy<'_>],
        record: impl FnOnce(&Recording<'_>),
    ) -> Result<()> {
        let staged = !upload.is_empty() || !readback.is_empty();
        let cq = match (staged, self.copy_queue) {
            (false, _) => None,
            (true, Some(cq)) => Some(cq),
            (true, None) => return Err(Error::Internal("staging copies on a submitter made for mapped memory".into())),
        };
        let shared = self.shared.clone();
        let device = &shared.device;
        let compute_family = self.family;
        assert!(!self.slots[slot].in_flight, "slot {slot} is busy: wait for it first");
        // Ownership moves only between two families.
        let cross = cq.is_some_and(|cq| cq.family != compute_family);
        let copy_family = cq.map_or(compute_family, |q| q.family);
        let ownership = |copies: &[Copy<'_>], upload: bool, acquire: bool| ownership(copies, upload, acquire, copy_family, compute_family);
        // SAFETY: for every command buffer below: its slot's previous submission finished
        // (waited on its fence), so its pool may be reset and the buffer re-recorded; every
        // handle belongs to this device.
        unsafe {
            let barrier =
                |cmd: vk::CommandBuffer, src: vk::PipelineStageFlags, dst: vk::PipelineStageFlags, b: &[vk::BufferMemoryBarrier<'_>]| {
                    if !b.is_empty() {
                        device.cmd_pipeline_barrier(cmd, src, dst, vk::DependencyFlags::empty(), &[], b, &[]);
                    }
                };
            let copy = |cmd: vk::CommandBuffer, copies: &[Copy<'_>]| {
                for c in copies {
                    let region = vk::BufferCopy::default().size(c.src.size().min(c.dst.size()));
                    device.cmd_copy_buffer(cmd, c.src.handle(), c.dst.handle(), std::slice::from_ref(&region));
                }
            };
            let begin = |cmd: vk::CommandBuffer| {
                device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
            };
            let s = &mut self.slots[slot];
            if let (Some(cq), Some(c)) = (cq, s.copies.as_mut()) {
                device.reset_command_pool(c.pool, vk::CommandPoolResetFlags::empty()).map_err(super::check("vkResetCommandPool"))?;
                // The upload: copies in, then (between families) their release.
                begin(c.up).map_err(super::check("vkBeginCommandBuffer"))?;
                copy(c.up, upload);
                if cross {
                    barrier(
                        c.up,
                        vk::PipelineStageFlags::TRANSFER,
                        vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                        &ownership(upload, true, false),
                    );
                }
                device.end_command_buffer(c.up).map_err(super::check("vkEndCommandBuffer"))?;
                let signal = [c.uploaded];
                let submit = vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&c.up)).signal_semaphores(&signal);
                device.queue_submit(cq.queue, std::slice::from_ref(&submit), vk::Fence::null()).map_err(super::check("vkQueueSubmit"))?;
                // The readback: (the acquire, then) copies out, then visible to the host. It is
                // submitted after the next slot's upload, or when this slot is waited for.
                begin(c.down).map_err(super::check("vkBeginCommandBuffer"))?;
                if cross {
                    barrier(
                        c.down,
                        vk::PipelineStageFlags::TOP_OF_PIPE,
                        vk::PipelineStageFlags::TRANSFER,
                        &ownership(readback, false, true),
                    );
                }
                copy(c.down, readback);
                let host = vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ);
                device.cmd_pipeline_barrier(
                    c.down,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::HOST,
                    vk::DependencyFlags::empty(),
                    std::slice::from_ref(&host),
                    &[],
                    &[],
                );
                device.end_command_buffer(c.down).map_err(super::check("vkEndCommandBuffer"))?;
            }
            // Readbacks of the other slots, recorded earlier, go now: after this upload.
            for other in 0..self.slots.len() {
                if other != slot {
                    self.submit_readback(other)?;
                }
            }
            let s = &mut self.slots[slot];
            let timed = s.queries != vk::QueryPool::null();
            device.reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty()).map_err(super::check("vkResetCommandPool"))?;
            begin(s.cmd).map_err(super::check("vkBeginCommandBuffer"))?;
            if cross {
                barrier(s.cmd, vk::PipelineStageFlags::TOP_OF_PIPE, vk::PipelineStageFlags::COMPUTE_SHADER, &ownership(upload, true, true));
            }
            if timed {
                device.cmd_reset_query_pool(s.cmd, s.queries, 0, 2);
                // At the compute stage, not the top of the pipe: on the staging path the
                // semaphore wait for the upload holds that stage, so the time is the work's own.
                device.cmd_write_timestamp(s.cmd, vk::PipelineStageFlags::COMPUTE_SHADER, s.queries, 0);
            }
            record(&Recording { device, cmd: s.cmd, set: slot });
            if timed {
                device.cmd_write_timestamp(s.cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, s.queries, 1);
            }
            if cross {
                barrier(
                    s.cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    &ownership(readback, false, false),
                );
            }
            // Host writes before the submit are visible to the device by queue-submit's own
            // guarantee; the other direction needs this barrier (the passes that read their
            // results from mapped buffers).
            after_shader_writes(device, s.cmd, vk::PipelineStageFlags::HOST, vk::AccessFlags::HOST_READ);
            device.end_command_buffer(s.cmd).map_err(super::check("vkEndCommandBuffer"))?;
            match (cq, s.copies.as_mut()) {
                (Some(_), Some(c)) => {
                    let wait = [c.uploaded];
                    let stages = [vk::PipelineStageFlags::COMPUTE_SHADER];
                    let signal = [c.computed];
                    let submit = vk::SubmitInfo::default()
                        .wait_semaphores(&wait)
                        .wait_dst_stage_mask(&stages)
                        .command_buffers(std::slice::from_ref(&s.cmd))
                        .signal_semaphores(&signal);
                    device
                        .queue_submit(self.queue, std::slice::from_ref(&submit), vk::Fence::null())
                        .map_err(super::check("vkQueueSubmit"))?;
                    c.down_pending = true;
                }
                _ => {
                    let submit = vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&s.cmd));
                    device.queue_submit(self.queue, std::slice::from_ref(&submit), s.fence).map_err(super::check("vkQueueSubmit"))?;
                }
            }
        }
        self.slots[slot].in_flight = true;
        Ok(())
    }

    /// Submits slot `slot`'s recorded readback (with the slot's fence), if it waits to be.
    fn submit_readback(&mut self, slot: usize) -> Result<()> {
        let (Some(cq), s) = (self.copy_queue, &mut self.slots[slot]) else { return Ok(()) };
        let Some(c) = s.copies.as_mut().filter(|c| c.down_pending) else { return Ok(()) };
        let wait = [c.computed];
        let stages = [vk::PipelineStageFlags::TRANSFER];
        let submit =
            vk::SubmitInfo::default().wait_semaphores(&wait).wait_dst_stage_mask(&stages).command_buffers(std::slice::from_ref(&c.down));
        // SAFETY: the command buffer was recorded for this submission; the semaphore is signalled
        // by the slot's compute submission, made before.
        unsafe { self.shared.device.queue_submit(cq.queue, std::slice::from_ref(&submit), s.fence) }
            .map_err(super::check("vkQueueSubmit"))?;
        c.down_pending = false;
        Ok(())
    }

    /// Waits for slot `slot`'s submission; returns its GPU time where the device has
    /// timestamps. A slot with nothing in flight returns at once.
    pub fn wait(&mut self, slot: usize) -> Result<Option<Duration>> {
        if !self.slots[slot].in_flight {
            return Ok(None);
        }
        self.submit_readback(slot)?;
        let device = &self.shared.device;
        let s = &mut self.slots[slot];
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
        // A readback still waiting to be submitted goes now, so its semaphore is waited on.
        self.wait_all();
        // SAFETY: after queue_wait_idle nothing is in flight; null handles are ignored.
        unsafe {
            let d = &self.shared.device;
            let _ = d.queue_wait_idle(self.queue);
            if let Some(cq) = self.copy_queue {
                let _ = d.queue_wait_idle(cq.queue);
            }
            for s in &self.slots {
                if let Some(c) = &s.copies {
                    c.destroy(d);
                }
                d.destroy_query_pool(s.queries, None);
                d.destroy_fence(s.fence, None);
                d.destroy_command_pool(s.pool, None);
            }
        }
    }
}
