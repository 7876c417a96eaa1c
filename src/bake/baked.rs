//! What a core bake gives back: its results and where its time went.

use crate::error::{Error, Result};
use crate::vocab::{Derivatives, NormalMap};
use std::time::Duration;

/// Where the time of one bake went.
#[derive(Debug, Clone, Copy, Default)]
pub struct BakeStats {
    /// Host time gathering tiles (with their halos) into the upload buffer.
    pub upload: Duration,
    /// GPU time of the dispatches, from timestamp queries; `None` without timestamp support.
    pub dispatch_gpu: Option<Duration>,
    /// Host time from submit to fence, dispatches included.
    pub dispatch_wall: Duration,
    /// Host time copying results out of the readback buffers.
    pub readback: Duration,
    /// Host time creating pipelines and buffers for this bake.
    pub setup: Duration,
    /// Dispatches run.
    pub tiles: usize,
    /// Host time reading the map once before the bake (float maps: the largest |h| and the
    /// finiteness check), zero for integer maps.
    pub scan: Duration,
    /// Time the bake waited for the decoder (decoding that did not overlap the GPU work).
    pub decode_wait: Duration,
    /// Time the bake waited for a full encoder queue.
    pub encode_wait: Duration,
    /// Time from the last band to the encoders' end (encoding that did not overlap).
    pub encode_tail: Duration,
    /// The mip chain's last submission (the levels made after every band), wall time.
    pub chain_top: Duration,
}

/// The results of one bake: what was asked for, and nothing else. A map the request did not
/// ask for is an error to ask for ([`Baked::normals`], [`Baked::derivatives`]), not a `None`
/// to unwrap.
#[derive(Debug, Clone)]
pub struct Baked {
    pub(crate) normals: Option<NormalMap>,
    pub(crate) derivatives: Option<Derivatives>,
    /// The texture outputs' bytes, for a plan with a mip chain.
    pub mips: Vec<crate::bake::mips::run::MipPiece>,
    /// Stage times.
    pub stats: BakeStats,
}

impl Baked {
    /// The normal map.
    pub fn normals(&self) -> Result<&NormalMap> {
        self.normals.as_ref().ok_or_else(|| not_asked("normals"))
    }

    /// B_u and B_v.
    pub fn derivatives(&self) -> Result<&Derivatives> {
        self.derivatives.as_ref().ok_or_else(|| not_asked("derivatives"))
    }

    /// The normal map, taken.
    pub fn into_normals(self) -> Result<NormalMap> {
        self.normals.ok_or_else(|| not_asked("normals"))
    }

    /// B_u and B_v, taken.
    pub fn into_derivatives(self) -> Result<Derivatives> {
        self.derivatives.ok_or_else(|| not_asked("derivatives"))
    }
}

fn not_asked(what: &str) -> Error {
    Error::Usage(format!("the bake's request did not ask for the {what} (Outputs)"))
}
