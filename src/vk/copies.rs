//! The staging path's pieces of a submission slot: its copy command buffers and semaphores, the
//! copies themselves, and the queue-family ownership barriers of what crosses between the
//! transfer and the compute family (see `commands.rs` for how a slot's three submissions go).

use super::buffer::Buffer;
use super::device::Context;
use crate::error::Result;
use ash::vk;

/// A slot's staging copies: the command buffers before and after its compute work, in a pool
/// of the transfer family, and the semaphores that chain the three.
pub(super) struct Copies {
    pub(super) pool: vk::CommandPool,
    pub(super) up: vk::CommandBuffer,
    pub(super) down: vk::CommandBuffer,
    pub(super) uploaded: vk::Semaphore,
    pub(super) computed: vk::Semaphore,
    /// The readback is recorded and waits to be submitted (after the next slot's upload).
    pub(super) down_pending: bool,
}

/// One copy of a whole buffer into another (as many bytes as the smaller holds).
#[derive(Clone, Copy)]
pub struct Copy<'a> {
    /// From.
    pub src: &'a Buffer,
    /// To.
    pub dst: &'a Buffer,
}

/// The queues the staging copies go on.
#[derive(Clone, Copy)]
pub(super) struct CopyQueue {
    pub(super) queue: vk::Queue,
    pub(super) family: u32,
}

impl Copies {
    /// Slot `i`'s copy pool (of `family`), its two command buffers and two semaphores.
    pub(super) fn new(ctx: &Context, family: u32, i: usize) -> Result<Self> {
        let device = ctx.device();
        let mut c = Copies {
            pool: vk::CommandPool::null(),
            up: vk::CommandBuffer::null(),
            down: vk::CommandBuffer::null(),
            uploaded: vk::Semaphore::null(),
            computed: vk::Semaphore::null(),
            down_pending: false,
        };
        // SAFETY: valid device; on failure whatever was made is destroyed below.
        let made = unsafe {
            (|| -> Result<()> {
                c.pool = device
                    .create_command_pool(
                        &vk::CommandPoolCreateInfo::default().queue_family_index(family).flags(vk::CommandPoolCreateFlags::TRANSIENT),
                        None,
                    )
                    .map_err(super::check("vkCreateCommandPool"))?;
                let cmds = device
                    .allocate_command_buffers(
                        &vk::CommandBufferAllocateInfo::default()
                            .command_pool(c.pool)
                            .level(vk::CommandBufferLevel::PRIMARY)
                            .command_buffer_count(2),
                    )
                    .map_err(super::check("vkAllocateCommandBuffers"))?;
                (c.up, c.down) = (cmds[0], cmds[1]);
                c.uploaded =
                    device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None).map_err(super::check("vkCreateSemaphore"))?;
                c.computed =
                    device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None).map_err(super::check("vkCreateSemaphore"))?;
                Ok(())
            })()
        };
        if let Err(e) = made {
            c.destroy(device);
            return Err(e);
        }
        let s = &ctx.shared;
        s.name(c.pool, &format!("bumpbake copy pool {i}"));
        s.name(c.up, &format!("bumpbake upload copies {i}"));
        s.name(c.down, &format!("bumpbake readback copies {i}"));
        s.name(c.uploaded, &format!("bumpbake uploaded {i}"));
        s.name(c.computed, &format!("bumpbake computed {i}"));
        Ok(c)
    }

    /// Destroys the slot's copy objects (null handles are ignored).
    pub(super) fn destroy(&self, device: &ash::Device) {
        // SAFETY: the caller waited for every submission that used them.
        unsafe {
            device.destroy_semaphore(self.uploaded, None);
            device.destroy_semaphore(self.computed, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// The barriers that move `copies`' buffers between the copy family and the compute family:
/// for an `upload` each destination goes from copies to compute, else each source from compute
/// to copies; `acquire` is the receiving family's half, the other the sending one's.
pub(super) fn ownership(
    copies: &[Copy<'_>],
    upload: bool,
    acquire: bool,
    copy_family: u32,
    compute_family: u32,
) -> Vec<vk::BufferMemoryBarrier<'static>> {
    copies
        .iter()
        .map(|c| {
            let (buffer, from, to) = match upload {
                true => (c.dst, copy_family, compute_family),
                false => (c.src, compute_family, copy_family),
            };
            let (src_access, dst_access) = match (upload, acquire) {
                (true, false) => (vk::AccessFlags::TRANSFER_WRITE, vk::AccessFlags::empty()),
                (true, true) => (vk::AccessFlags::empty(), vk::AccessFlags::SHADER_READ),
                (false, false) => (vk::AccessFlags::SHADER_WRITE, vk::AccessFlags::empty()),
                (false, true) => (vk::AccessFlags::empty(), vk::AccessFlags::TRANSFER_READ),
            };
            vk::BufferMemoryBarrier::default()
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)
                .src_queue_family_index(from)
                .dst_queue_family_index(to)
                .buffer(buffer.handle())
                .offset(0)
                .size(vk::WHOLE_SIZE)
        })
        .collect()
}
