//! The bake's inner loop: bands of rows stream from a decoder thread through the device to one
//! encoder thread per output, so decoding band k+1, gathering, dispatching and reading back
//! band k, and encoding band k−1 overlap, and only a few bands are ever in memory.
//!
//! ```text
//! decoder thread ──rows──▶ window ──gather──▶ slot 0 │ slot 1 ──readback──▶ band ──▶ encoder threads
//!  (HeightRows)            (+ head/tail       (two buffer sets, two command buffers,     (one per
//!                           rows for wrap)     fences: one fills while one runs)          output)
//! ```

pub mod band;
pub(crate) mod priority;
pub(crate) mod slots;
pub(crate) mod window;

use crate::bake::baked::{BakeStats, Baked};
use crate::bake::bands::band::{Band, BandDerivatives, BandNormals, BandSink};
use crate::bake::bands::slots::SlotBuffers;
use crate::bake::bands::window::{edge_rows, gather, rows_needed, scatter, Window};
use crate::bake::device::Gpu;
use crate::bake::layers::pass::LayerInput;
use crate::bake::layers::run::LayerRun;
use crate::bake::mips::run::MipRun;
use crate::bake::shader::pipelines::PipelineKey;
use crate::bake::plan::{BakePlan, BufferRole, Packing, Tile, WORKGROUP};
use crate::bake::shader::push::{FramePush, Push, ShaderScales};
use crate::error::{Error, Result};
use crate::io::FieldRows;
use crate::io::HeightRows;
use crate::vk::{MemoryPath, SLOTS};
use crate::vocab::{Derivatives, HeightField, NormalMap, MAX_TEXELS};
use std::borrow::Cow;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Why the host's loop stopped early.
enum Halt {
    /// An encoder closed its queue: it failed, and its own error says why.
    EncoderClosed,
    /// The bake failed.
    Failed(Error),
}

impl From<Error> for Halt {
    fn from(e: Error) -> Self {
        Halt::Failed(e)
    }
}

/// Bands queued per encoder (and row chunks queued from the decoder) before the bake waits.
const QUEUE: usize = 2;

/// The band loop of every core bake.
pub(in crate::bake) struct BandPipeline<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl BandPipeline<'_> {
    /// Bakes `source` by `plan`, band by band, handing every band of results to each sink.
    /// Returns the stage times; the sinks' own results stay with them.
    /// `rough_in` is the artist's roughness map a chained plan reads beside the heights.
    pub(in crate::bake) fn run(
        &mut self,
        source: &mut dyn HeightRows,
        plan: &BakePlan,
        sinks: Vec<BandSink<'_>>,
        rough_in: Option<Box<dyn HeightRows + '_>>,
        layers: &[LayerInput],
    ) -> Result<BakeStats> {
        if (source.width(), source.height()) != (plan.width, plan.height) {
            return Err(Error::Usage(format!(
                "the plan is for {}x{} but the map is {}x{}",
                plan.width,
                plan.height,
                source.width(),
                source.height()
            )));
        }
        let t = Instant::now();
        let max_abs = source.max_abs()?;
        let scan = t.elapsed();
        let s = &plan.settings;
        let factors = ShaderScales::new(s, plan.width, plan.height, max_abs);
        let frame = FramePush::new(s, plan.width, plan.height);
        let mut stats = BakeStats { tiles: plan.tiles.len(), scan, ..BakeStats::default() };

        let setup = Instant::now();
        let staging = self.gpu.memory == MemoryPath::Staging;
        let min_block = self.gpu.min_block();
        let layer_run = match plan.layers.is_empty() {
            true => None,
            false => Some(LayerRun::new(self.gpu, plan, layers)?),
        };
        let keys = plan.pipelines;
        self.gpu.pipelines.get_key(&self.gpu.ctx, keys.0)?;
        if let Some(last) = keys.1 {
            self.gpu.pipelines.get_key(&self.gpu.ctx, last)?;
        }
        let mut slots: Vec<SlotBuffers> = Vec::new();
        for slot in 0..SLOTS {
            let buffers = SlotBuffers::new(&self.gpu.ctx, plan, staging, min_block)?;
            self.bind(slot, &buffers, keys, layer_run.as_ref())?;
            slots.push(buffers);
        }
        let mut chain = match &plan.mips {
            Some(bands) => {
                let run = MipRun::new(self.gpu, bands, rough_in)?;
                for (slot, buffers) in slots.iter().enumerate() {
                    let normals = buffers
                        .bound()
                        .iter()
                        .find(|(role, _)| *role == BufferRole::Normals)
                        .ok_or_else(|| Error::Internal("a mip chain without the bake's normals".into()))?;
                    run.bind(&self.gpu.passes, slot, &normals.1)?;
                }
                Some(run)
            }
            None => None,
        };
        stats.setup = setup.elapsed();

        let (w, h) = (plan.width as usize, plan.height as usize);
        let halo = plan.tiles.first().map_or(0, |t| t.halo);
        let (keep, far) = edge_rows(s, halo, plan.height);
        let tail = if far { source.tail(keep as u32)? } else { Vec::new() };
        let band_rows = plan.tiles.first().map_or(1, |t| t.height);
        let mut window = Window { width: w, first: 0, rows: Vec::new(), head: Vec::new(), tail, height: h };

        let yield_cores = self.gpu.info().device_type == crate::vk::DeviceType::Cpu;
        let result = std::thread::scope(|scope| -> Result<BakeStats> {
            // The decoder: chunks of rows, in order, until the map ends or the bake stops.
            let (rows_tx, rows_rx) = sync_channel::<Result<Vec<f32>>>(QUEUE);
            let decoder = scope.spawn(move || {
                crate::bake::bands::priority::codec_thread(yield_cores);
                let mut read = 0u32;
                while read < plan.height {
                    let mut chunk = Vec::with_capacity(band_rows as usize * w);
                    let got = source.read_rows(band_rows, &mut chunk);
                    let failed = got.is_err();
                    if rows_tx.send(got.map(|()| chunk)).is_err() || failed {
                        return;
                    }
                    read = (read + band_rows).min(plan.height);
                }
            });
            let mut encoders = Vec::new();
            let mut senders: Vec<SyncSender<Arc<Band>>> = Vec::new();
            for sink in sinks {
                let (tx, rx): (SyncSender<Arc<Band>>, Receiver<Arc<Band>>) = sync_channel(QUEUE);
                senders.push(tx);
                encoders.push(scope.spawn(move || {
                    crate::bake::bands::priority::codec_thread(yield_cores);
                    sink(&mut rx.into_iter())
                }));
            }
            let baked = self.run_bands(
                plan,
                &factors,
                frame,
                &mut slots,
                &mut window,
                rows_rx,
                &senders,
                keep,
                &mut stats,
                &mut chain,
                (keys, layer_run.as_ref()),
            );
            // A chained bake's last band waits for the levels made after every band.
            let baked = match (baked, chain.as_mut()) {
                (Ok(Some(mut last)), Some(chain)) => {
                    let t = Instant::now();
                    let sent = chain.finish(self.gpu).map_err(Halt::Failed).and_then(|pieces| {
                        last.mips.extend(pieces);
                        let last = Arc::new(last);
                        match senders.iter().all(|tx| tx.send(last.clone()).is_ok()) {
                            true => Ok(()),
                            false => Err(Halt::EncoderClosed),
                        }
                    });
                    stats.chain_top = t.elapsed();
                    sent
                }
                (baked, _) => baked.map(|_| ()),
            };
            // Closing the channels ends the encoders (early, after a failure).
            drop(senders);
            self.gpu.submitter.wait_all();
            let t = Instant::now();
            // The bake's own error first; where it stopped because an encoder did, that
            // encoder's error (a full disk, say).
            let encoder_closed = matches!(baked, Err(Halt::EncoderClosed));
            let mut first_error = match baked {
                Ok(()) | Err(Halt::EncoderClosed) => None,
                Err(Halt::Failed(e)) => Some(e),
            };
            for e in encoders {
                let r = e.join().unwrap_or_else(|_| Err(Error::Internal("an encoder thread panicked".into())));
                if let Err(err) = r {
                    first_error.get_or_insert(err);
                }
            }
            if encoder_closed && first_error.is_none() {
                first_error = Some(Error::Internal("an encoder stopped without an error".into()));
            }
            stats.encode_tail = t.elapsed();
            let _ = decoder.join();
            match first_error {
                Some(e) => Err(e),
                None => Ok(stats),
            }
        });
        drop(slots);
        result
    }

    /// Binds slot `slot`'s buffers to the pipelines of `keys` (the bake, or a layered bake's
    /// base and last pass) and to the layers' pipelines.
    fn bind(
        &self,
        slot: usize,
        buffers: &SlotBuffers,
        keys: (PipelineKey, Option<PipelineKey>),
        layers: Option<&LayerRun<'_>>,
    ) -> Result<()> {
        let pipelines = &self.gpu.pipelines;
        let (Some(last), Some(layers)) = (keys.1, layers) else {
            pipelines.made(&keys.0)?.bind_set(slot, &buffers.bound().iter().map(|(_, b)| b).collect::<Vec<_>>());
            return Ok(());
        };
        let role = |r: BufferRole| buffers.bound_role(r).ok_or_else(|| Error::Internal(format!("no {} buffer", r.name())));
        let slopes = role(BufferRole::Slopes)?;
        pipelines.made(&keys.0)?.bind_set(slot, &[role(BufferRole::Heights)?, slopes]);
        let mut bound = vec![slopes];
        bound.extend([BufferRole::Normals, BufferRole::Derivatives].into_iter().filter_map(|r| buffers.bound_role(r)));
        pipelines.made(&last)?.bind_set(slot, &bound);
        layers.bind(slot, buffers)
    }

    /// Runs `plan` on `field`, keeping the whole result in memory (the band loop with sinks
    /// that collect the bands).
    pub(in crate::bake) fn collect(
        &mut self,
        field: &HeightField,
        plan: &BakePlan,
        rough_in: Option<Box<dyn HeightRows + '_>>,
        layers: &[LayerInput],
    ) -> Result<Baked> {
        if field.width() as u64 * field.height() as u64 > MAX_TEXELS {
            return Err(Error::TooLarge {
                width: field.width() as u64,
                height: field.height() as u64,
                limit: format!("bumpbake's limit of {MAX_TEXELS} texels (16384x16384) held in memory"),
            });
        }
        let texels = plan.width as usize * plan.height as usize;
        // Collected straight into texels: the whole map exists once, not as floats and again.
        let mut normals: Option<Vec<[f32; 3]>> = (plan.variant.normals() && plan.read_normals).then(|| Vec::with_capacity(texels));
        let mut derivatives: Option<Vec<[f32; 2]>> = plan.variant.derivatives().then(|| Vec::with_capacity(texels));
        let mut chain: Vec<crate::bake::mips::run::MipPiece> = Vec::new();
        let mut sinks: Vec<BandSink<'_>> = Vec::new();
        if let Some(out) = normals.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandNormals(b).as_ref().chunks_exact(3).map(|c| [c[0], c[1], c[2]])));
                Ok(())
            }));
        }
        if let Some(out) = derivatives.as_mut() {
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(BandDerivatives(b).as_ref().chunks_exact(2).map(|c| [c[0], c[1]])));
                Ok(())
            }));
        }
        if plan.mips.is_some() {
            let out = &mut chain;
            sinks.push(Box::new(move |bands: &mut dyn Iterator<Item = Arc<Band>>| {
                bands.for_each(|b| out.extend(b.mips.iter().cloned()));
                Ok(())
            }));
        }
        let stats = self.run(&mut FieldRows::new(Cow::Borrowed(field)), plan, sinks, rough_in, layers)?;
        let (width, height) = (plan.width, plan.height);
        Ok(Baked {
            normals: normals.map(|texels| NormalMap { width, height, texels }),
            derivatives: derivatives.map(|texels| Derivatives { width, height, texels }),
            mips: chain,
            stats,
        })
    }

    /// The host's part of [`BandPipeline::run`]: fill a slot, start it, and finish the slot before
    /// it in tile order, so one tile runs on the device while the next is gathered.
    #[allow(clippy::too_many_arguments)]
    fn run_bands(
        &mut self,
        plan: &BakePlan,
        factors: &ShaderScales,
        frame: FramePush,
        slots: &mut [SlotBuffers],
        window: &mut Window,
        rows_rx: Receiver<Result<Vec<f32>>>,
        senders: &[SyncSender<Arc<Band>>],
        keep: usize,
        stats: &mut BakeStats,
        chain: &mut Option<MipRun<'_>>,
        ((key, last_key), layers): ((PipelineKey, Option<PipelineKey>), Option<&LayerRun<'_>>),
    ) -> std::result::Result<Option<Band>, Halt> {
        let s = &plan.settings;
        // A chained bake's last band, held back for the levels made after every band.
        let mut held: Option<Band> = None;
        let Gpu { pipelines, passes, submitter, progress, .. } = &mut *self.gpu;
        let pipeline = pipelines.made(&key)?;
        let last = last_key.map(|k| pipelines.made(&k)).transpose()?;
        // The layers' own setup (a height layer's gradients) counts as the bake's GPU time.
        let mut gpu = layers.map_or(Some(Duration::ZERO), |l| l.gpu);
        let mut read_rows = 0usize;
        // Tiles started and not yet finished, oldest first: (slot, tile index).
        let mut in_flight: std::collections::VecDeque<(usize, usize)> = Default::default();
        let mut band: Option<Band> = None;
        let mut finish = |submitter: &mut crate::vk::Submitter,
                          slots: &mut [SlotBuffers],
                          slot: usize,
                          tile: &Tile,
                          band: &mut Option<Band>,
                          stats: &mut BakeStats,
                          chain: &mut Option<MipRun<'_>>,
                          held: &mut Option<Band>|
         -> std::result::Result<(), Halt> {
            let t0 = Instant::now();
            let took = submitter.wait(slot)?;
            gpu = gpu.zip(took).map(|(a, b)| a + b);
            let t1 = Instant::now();
            stats.dispatch_wall += t1 - t0;
            let b = band.get_or_insert_with(|| {
                let rows = tile.height;
                let n = plan.width as usize * rows as usize;
                let packed = plan.packing != Packing::F32;
                let normals = plan.variant.normals() && plan.read_normals;
                Band {
                    y: tile.y,
                    rows,
                    width: plan.width,
                    normals: (normals && !packed).then(|| vec![0.0; 3 * n]),
                    packed: (normals && packed).then(|| vec![0; plan.packing.words() as usize * n]),
                    packing: plan.packing,
                    derivatives: plan.variant.derivatives().then(|| vec![0.0; 2 * n]),
                    mips: Vec::new(),
                }
            });
            if let Some(chain) = chain.as_mut() {
                b.mips.extend(chain.collect(slot, tile.y, tile.height)?);
            }
            for (role, buf) in slots[slot].host.iter_mut() {
                match role {
                    BufferRole::Normals if !plan.read_normals => {}
                    BufferRole::Normals if plan.packing == Packing::F32 => {
                        scatter(3, plan.width, b.y, tile, buf.read_f32()?, b.normals.as_mut().expect("normals band"))
                    }
                    BufferRole::Normals => {
                        let words = plan.packing.words() as usize;
                        scatter(words, plan.width, b.y, tile, buf.read_words()?, b.packed.as_mut().expect("packed band"))
                    }
                    BufferRole::Derivatives => {
                        scatter(2, plan.width, b.y, tile, buf.read_f32()?, b.derivatives.as_mut().expect("derivatives band"))
                    }
                    BufferRole::Heights | BufferRole::Slopes | BufferRole::Mask(_) => {}
                }
            }
            stats.readback += t1.elapsed();
            if tile.x + tile.width == plan.width && chain.is_some() && tile.y + tile.height == plan.height {
                *held = band.take();
            } else if tile.x + tile.width == plan.width {
                let done = Arc::new(band.take().expect("a band is being assembled"));
                let t = Instant::now();
                for tx in senders {
                    // A closed channel means that encoder failed; its error is reported.
                    if tx.send(done.clone()).is_err() {
                        return Err(Halt::EncoderClosed);
                    }
                }
                stats.encode_wait += t.elapsed();
            }
            Ok(())
        };

        let mut i = 0;
        while i < plan.tiles.len() {
            // One band: the tiles that share a row range.
            let y = plan.tiles[i].y;
            let end = plan.tiles[i..].iter().position(|t| t.y != y).map_or(plan.tiles.len(), |n| i + n);
            let (need_first, need_end) = rows_needed(&plan.tiles[i..end], plan.height);
            let t = Instant::now();
            while read_rows < need_end {
                let chunk = rows_rx.recv().map_err(|_| Error::Internal("the decoder thread stopped".into()))??;
                let head_missing = (keep * window.width).saturating_sub(window.head.len());
                window.head.extend_from_slice(&chunk[..head_missing.min(chunk.len())]);
                read_rows += chunk.len() / window.width;
                window.rows.extend_from_slice(&chunk);
            }
            stats.decode_wait += t.elapsed();
            if need_first > window.first {
                let drop_rows = need_first - window.first;
                window.rows.drain(..drop_rows * window.width);
                window.first = need_first;
            }
            for (index, tile) in plan.tiles.iter().enumerate().take(end).skip(i) {
                let slot = index % SLOTS;
                if submitter.in_flight(slot) {
                    let (done_slot, done_tile) = in_flight.pop_front().expect("a busy slot is in flight");
                    debug_assert_eq!(done_slot, slot);
                    finish(submitter, slots, done_slot, &plan.tiles[done_tile], &mut band, stats, chain, &mut held)?;
                }
                let t0 = Instant::now();
                let heights = &mut slots[slot].host[0].1;
                gather(window, s, tile, factors.prescale, heights.as_f32_mut())?;
                heights.flush()?;
                if let Some(chain) = chain.as_mut() {
                    chain.upload(slot, tile.height)?;
                }
                if let Some(layers) = layers {
                    layers.upload(&mut slots[slot], tile, plan.width)?;
                }
                stats.upload += t0.elapsed();
                let base = Push {
                    width: tile.width,
                    height: tile.height,
                    in_stride: tile.input_width(),
                    c: factors.c,
                    tau: factors.tau,
                    d: factors.d,
                    origin: [tile.x, tile.y],
                    frame,
                };
                let push = base.words();
                let groups = [tile.width.div_ceil(WORKGROUP[0] * key.texels), tile.height.div_ceil(WORKGROUP[1] * key.rows), 1];
                let mut recorded = Ok(());
                let (upload, readback) = slots[slot].copies();
                submitter.start_staged(slot, &upload, &readback, |rec| {
                    rec.dispatch(pipeline, &push, groups);
                    if let (Some(layers), Some(last)) = (layers, last) {
                        // The layers add to the base's slopes; the last pass makes the results.
                        recorded = layers.record(passes, rec, tile);
                        let push = Push { in_stride: tile.width, c: [1.0; 2], tau: 1.0, d: [1.0; 2], ..base }.words();
                        rec.barrier();
                        rec.dispatch(last, &push, [tile.width.div_ceil(WORKGROUP[0]), tile.height.div_ceil(WORKGROUP[1]), 1]);
                    }
                    if let Some(chain) = chain.as_ref().filter(|_| recorded.is_ok()) {
                        recorded = chain.record(passes, rec, tile.y, tile.height);
                    }
                })?;
                recorded?;
                in_flight.push_back((slot, index));
                crate::bake::progress::report(progress, "bake", index as u64 + 1, plan.tiles.len() as u64)?;
            }
            i = end;
        }
        while let Some((slot, tile)) = in_flight.pop_front() {
            finish(submitter, slots, slot, &plan.tiles[tile], &mut band, stats, chain, &mut held)?;
        }
        stats.dispatch_gpu = gpu;
        Ok(held)
    }
}
