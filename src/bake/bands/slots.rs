//! One submission slot's buffers on either memory path (`vk::MemoryPath`): what the host fills
//! and reads, and on the staging path the device-local buffers the shader binds instead, with
//! the copies between them.

use crate::bake::plan::{BakePlan, BufferPlan, BufferRole};
use crate::error::Result;
use crate::vk::commands::Copy as BufferCopy;
use crate::vk::{Buffer, BufferSpec, Context, MemoryUse};

/// One submission slot's buffers: those the host fills and reads (heights first, in the plan's
/// order) and, on the staging path, the device-local ones the shader binds instead.
pub(in crate::bake) struct SlotBuffers {
    pub(in crate::bake) host: Vec<(BufferRole, Buffer)>,
    /// Empty on the mapped path.
    device: Vec<(BufferRole, Buffer)>,
}

impl SlotBuffers {
    pub(in crate::bake) fn new(ctx: &Context, plan: &BakePlan, staging: bool, min_block: u64) -> Result<Self> {
        let spec = |b: &BufferPlan, usage| BufferSpec { size: b.bytes, usage, name: b.role.name() };
        let host_use = |role| if is_input(role) { MemoryUse::Upload } else { MemoryUse::Readback };
        // On the staging path, what the host never reads gets no staging buffer.
        let read = |b: &&BufferPlan| match b.role {
            BufferRole::Normals => plan.read_normals,
            BufferRole::Slopes => false,
            _ => true,
        };
        let host_roles: Vec<_> = plan.buffers.iter().filter(|b| !staging || read(b)).collect();
        let host_specs: Vec<_> = host_roles.iter().map(|b| spec(b, host_use(b.role))).collect();
        let host = host_roles.iter().map(|b| b.role).zip(Buffer::group(ctx, &host_specs, min_block)?).collect();
        let device = match staging {
            false => Vec::new(),
            true => {
                let specs: Vec<_> = plan.buffers.iter().map(|b| spec(b, MemoryUse::Device)).collect();
                plan.buffers.iter().map(|b| b.role).zip(Buffer::group(ctx, &specs, min_block)?).collect()
            }
        };
        Ok(Self { host, device })
    }

    /// What the shader binds.
    pub(in crate::bake) fn bound(&self) -> &[(BufferRole, Buffer)] {
        if self.device.is_empty() {
            &self.host
        } else {
            &self.device
        }
    }

    /// The buffer of `role` the shader binds.
    pub(in crate::bake) fn bound_role(&self, role: BufferRole) -> Option<&Buffer> {
        self.bound().iter().find(|(r, _)| *r == role).map(|(_, b)| b)
    }

    /// The buffer of `role` the host fills or reads.
    pub(in crate::bake) fn host_role(&mut self, role: BufferRole) -> Option<&mut Buffer> {
        self.host.iter_mut().find(|(r, _)| *r == role).map(|(_, b)| b)
    }

    /// The staging path's copies: the heights in, every result the host reads out (none on the
    /// mapped path).
    pub(in crate::bake) fn copies(&self) -> (Vec<BufferCopy<'_>>, Vec<BufferCopy<'_>>) {
        let (mut upload, mut readback) = (Vec::new(), Vec::new());
        for (role, host) in self.host.iter().filter(|_| !self.device.is_empty()) {
            let Some((_, device)) = self.device.iter().find(|(r, _)| r == role) else { continue };
            match is_input(*role) {
                true => upload.push(BufferCopy { src: host, dst: device }),
                false => readback.push(BufferCopy { src: device, dst: host }),
            }
        }
        (upload, readback)
    }
}

/// Whether the host fills a buffer of `role` (else the device writes it).
fn is_input(role: BufferRole) -> bool {
    matches!(role, BufferRole::Heights | BufferRole::Mask(_))
}
